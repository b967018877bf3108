//! Bad input against the real server: a table of cases (numbers, types, shapes, counts,
//! options, sizes, encodings, names, headers, routes), each with the status and the
//! problem `type` it must get; and a property test that throws arbitrary JSON at
//! `POST /plan` and accepts only a 2xx or a 4xx problem, never a 5xx.

use proptest::prelude::*;
use reqwest::StatusCode;
use serde_json::{json, Value};

use crate::api::{nominal, spawn_app_with, TestApp};

/// One bad request and what it must get.
struct Case {
    name: String,
    method: &'static str,
    path: String,
    headers: Vec<(&'static str, String)>,
    body: Vec<u8>,
    status: u16,
    /// The problem type's slug (`urn:sead-planner:problem:<slug>`).
    slug: &'static str,
}

fn post(name: impl Into<String>, body: Vec<u8>, status: u16, slug: &'static str) -> Case {
    Case {
        name: name.into(),
        method: "POST",
        path: "/plan".into(),
        headers: vec![("content-type", "application/json".into())],
        body,
        status,
        slug,
    }
}

fn json_case(name: impl Into<String>, body: Value, status: u16, slug: &'static str) -> Case {
    post(name, body.to_string().into_bytes(), status, slug)
}

/// The nominal fighter-jammer request with `f` applied.
fn with(f: impl FnOnce(&mut Value)) -> Value {
    let mut v = nominal("fighter-jammer");
    f(&mut v);
    v
}

/// A named change to a request.
type Edit = (&'static str, fn(&mut Value));

/// A 4v2 strike request (fighter, fighter, jammer, decoy against two SAMs) with `f`
/// applied.
fn strike_with(f: impl FnOnce(&mut Value)) -> Value {
    let mut v = json!({"scenario": "strike", "situation": {
        "uavs": [
            {"role": "fighter", "x_km": 40, "y_km": 50},
            {"role": "fighter", "x_km": 40, "y_km": 150},
            {"role": "jammer", "x_km": 30, "y_km": 100},
            {"role": "decoy", "x_km": 35, "y_km": 100}
        ],
        "sams": [{"x_km": 140, "y_km": 50}, {"x_km": 140, "y_km": 150}]
    }});
    f(&mut v);
    v
}

/// The nominal request with its first UAV's `x_km` spelt `raw` (any JSON text).
fn x_raw(raw: &str) -> Vec<u8> {
    format!(
        r#"{{"scenario":"fighter-jammer","situation":{{"uavs":[{{"x_km":{raw},"y_km":40}},{{"x_km":30,"y_km":30}}],"sams":[{{"x_km":80,"y_km":80}}]}}}}"#
    )
    .into_bytes()
}

fn cases() -> Vec<Case> {
    let mut c = Vec::new();
    // Numbers in a position.
    for raw in [
        "NaN",
        "Infinity",
        "-Infinity",
        "1e309",
        "-1e309",
        "0x10",
        "01",
        "+1",
        ".5",
        "1.",
        "1e",
        "--1",
    ] {
        c.push(post(
            format!("x_km = {raw}"),
            x_raw(raw),
            400,
            "malformed-json",
        ));
    }
    for raw in [r#""40""#, "null", "true", "[]", "{}", r#""""#] {
        c.push(post(
            format!("x_km = {raw}"),
            x_raw(raw),
            422,
            "invalid-request",
        ));
    }
    for raw in ["-1", "-0.0001", "100.0001", "1e300", "-1e300", "1000000"] {
        c.push(post(
            format!("x_km = {raw} (off the map)"),
            x_raw(raw),
            422,
            "invalid-situation",
        ));
    }
    for (x, y) in [(70.0, 70.0), (80.0, 41.0), (80.0, 80.0)] {
        c.push(json_case(
            format!("a UAV at ({x}, {y}), inside the SAM's range"),
            with(|v| v["situation"]["uavs"][0] = json!({"x_km": x, "y_km": y})),
            422,
            "invalid-situation",
        ));
    }
    // Counts of units.
    for n in [0usize, 1, 3, 10, 1000] {
        c.push(json_case(
            format!("{n} UAVs"),
            with(|v| v["situation"]["uavs"] = json!(vec![json!({"x_km": 5.0, "y_km": 5.0}); n])),
            422,
            "invalid-situation",
        ));
    }
    for n in [0usize, 2, 5] {
        c.push(json_case(
            format!("{n} SAMs"),
            with(|v| v["situation"]["sams"] = json!(vec![json!({"x_km": 90.0, "y_km": 90.0}); n])),
            422,
            "invalid-situation",
        ));
    }
    // Shapes.
    let shapes: Vec<(&str, Value)> = vec![
        (
            "situation is an array",
            with(|v| v["situation"] = json!([])),
        ),
        (
            "situation is a string",
            with(|v| v["situation"] = json!("here")),
        ),
        (
            "uavs is an object",
            with(|v| v["situation"]["uavs"] = json!({"x_km": 1})),
        ),
        (
            "uavs is a number",
            with(|v| v["situation"]["uavs"] = json!(2)),
        ),
        (
            "no uavs",
            with(|v| {
                v["situation"]
                    .as_object_mut()
                    .unwrap()
                    .retain(|k, _| k != "uavs")
            }),
        ),
        (
            "no sams",
            with(|v| {
                v["situation"]
                    .as_object_mut()
                    .unwrap()
                    .retain(|k, _| k != "sams")
            }),
        ),
        (
            "a position without y_km",
            with(|v| v["situation"]["uavs"][0] = json!({"x_km": 40})),
        ),
        (
            "a position with z_km",
            with(|v| v["situation"]["uavs"][0]["z_km"] = json!(1)),
        ),
        (
            "a position mixing km and degrees",
            with(|v| v["situation"]["uavs"][0] = json!({"x_km": 40.0, "lat_deg": 54.0})),
        ),
        (
            "a position with only a latitude",
            with(|v| v["situation"]["sams"][0] = json!({"lat_deg": 54.0})),
        ),
        (
            "a position as an array",
            with(|v| v["situation"]["uavs"][0] = json!([40, 40])),
        ),
        (
            "an unknown top-level field",
            with(|v| v["speed"] = json!(300)),
        ),
        (
            "an unknown situation field",
            with(|v| v["situation"]["zones"] = json!([])),
        ),
        ("the body is null", Value::Null),
        ("the body is an array", json!([])),
        ("the body is a number", json!(7)),
        ("the body is a string", json!("plan")),
        ("scenario is a number", with(|v| v["scenario"] = json!(1))),
        (
            "scenario is an array",
            with(|v| v["scenario"] = json!(["fighter-jammer"])),
        ),
        ("model is an object", with(|v| v["model"] = json!({}))),
    ];
    for (name, body) in shapes {
        c.push(json_case(name, body, 422, "invalid-request"));
    }
    // Neither a start nor a mission under way, or both: the request's check names it.
    let state = json!({"t_s": 8.0,
        "uavs": [{"position": {"x_km": 40.0, "y_km": 40.0}}, {"position": {"x_km": 30.0, "y_km": 30.0}}],
        "sams": [{"position": {"x_km": 80.0, "y_km": 80.0}}]});
    let with_state = |f: &dyn Fn(&mut Value)| {
        let mut v = json!({"scenario": "fighter-jammer", "state": state.clone()});
        f(&mut v);
        v
    };
    for (name, body, slug) in [
        (
            "no situation",
            json!({"scenario": "fighter-jammer"}),
            "invalid-situation",
        ),
        (
            "situation is null",
            with(|v| v["situation"] = Value::Null),
            "invalid-situation",
        ),
        ("the body is empty JSON", json!({}), "invalid-situation"),
        (
            "a situation and a state",
            with(|v| v["state"] = state.clone()),
            "invalid-situation",
        ),
        (
            "state is an array",
            with_state(&|v| v["state"] = json!([])),
            "invalid-request",
        ),
        (
            "state without t_s",
            with_state(&|v| {
                v["state"].as_object_mut().unwrap().remove("t_s");
            }),
            "invalid-request",
        ),
        (
            "state t_s negative",
            with_state(&|v| v["state"]["t_s"] = json!(-4.0)),
            "invalid-situation",
        ),
        (
            "state t_s off the step grid",
            with_state(&|v| v["state"]["t_s"] = json!(5.0)),
            "invalid-situation",
        ),
        (
            "state t_s huge",
            with_state(&|v| v["state"]["t_s"] = json!(1e300)),
            "invalid-situation",
        ),
        (
            "state at the step cap",
            with_state(&|v| v["state"]["t_s"] = json!(4000.0)),
            "invalid-situation",
        ),
        (
            "state with 1 UAV",
            with_state(&|v| {
                v["state"]["uavs"].as_array_mut().unwrap().pop();
            }),
            "invalid-situation",
        ),
        (
            "state UAV without position",
            with_state(&|v| v["state"]["uavs"][0] = json!({"alive": true})),
            "invalid-request",
        ),
        (
            "state UAV unknown field",
            with_state(&|v| v["state"]["uavs"][0]["fuel"] = json!(1)),
            "invalid-request",
        ),
        (
            "state UAV off the map",
            with_state(&|v| v["state"]["uavs"][0]["position"]["x_km"] = json!(-3.0)),
            "invalid-situation",
        ),
        (
            "state UAV alive a string",
            with_state(&|v| v["state"]["uavs"][0]["alive"] = json!("yes")),
            "invalid-request",
        ),
        (
            "state UAV speed negative",
            with_state(&|v| v["state"]["uavs"][0]["speed_mps"] = json!(-1.0)),
            "invalid-situation",
        ),
        (
            "state UAV two headings",
            with_state(&|v| {
                v["state"]["uavs"][0]["heading_compass_deg"] = json!(10.0);
                v["state"]["uavs"][0]["heading_math_rad"] = json!(1.0);
            }),
            "invalid-situation",
        ),
        (
            "state fighter lost",
            with_state(&|v| v["state"]["uavs"][0]["alive"] = json!(false)),
            "invalid-situation",
        ),
        (
            "state fighter in its own range",
            with_state(&|v| {
                v["state"]["uavs"][0]["position"] = json!({"x_km": 70.0, "y_km": 70.0})
            }),
            "invalid-situation",
        ),
        (
            "state SAM destroyed",
            with_state(&|v| v["state"]["sams"][0]["alive"] = json!(false)),
            "invalid-situation",
        ),
        (
            "state SAM timer too long",
            with_state(&|v| v["state"]["sams"][0]["cooldown_s"] = json!(44.0)),
            "invalid-situation",
        ),
        (
            "state SAM timer off the grid",
            with_state(&|v| v["state"]["sams"][0]["cooldown_s"] = json!(2.0)),
            "invalid-situation",
        ),
        (
            "state SAM in degrees far away",
            with_state(&|v| {
                v["state"]["sams"][0]["position"] = json!({"lat_deg": 10.0, "lon_deg": 10.0})
            }),
            "invalid-situation",
        ),
    ] {
        c.push(json_case(name, body, 422, slug));
    }
    // Options.
    for (name, body, status, slug) in [
        (
            "max_steps 0",
            with(|v| v["max_steps"] = json!(0)),
            422,
            "invalid-situation",
        ),
        (
            "max_steps above the cap",
            with(|v| v["max_steps"] = json!(5001)),
            422,
            "invalid-situation",
        ),
        (
            "max_steps u32 max",
            with(|v| v["max_steps"] = json!(u32::MAX)),
            422,
            "invalid-situation",
        ),
        (
            "max_steps -1",
            with(|v| v["max_steps"] = json!(-1)),
            422,
            "invalid-request",
        ),
        (
            "max_steps 1.5",
            with(|v| v["max_steps"] = json!(1.5)),
            422,
            "invalid-request",
        ),
        (
            "max_steps 2^40",
            with(|v| v["max_steps"] = json!(1u64 << 40)),
            422,
            "invalid-request",
        ),
        (
            "max_steps a string",
            with(|v| v["max_steps"] = json!("10")),
            422,
            "invalid-request",
        ),
        (
            "deterministic a string",
            with(|v| v["deterministic"] = json!("yes")),
            422,
            "invalid-request",
        ),
        (
            "deterministic 1",
            with(|v| v["deterministic"] = json!(1)),
            422,
            "invalid-request",
        ),
        (
            "seed -1",
            with(|v| v["seed"] = json!(-1)),
            422,
            "invalid-request",
        ),
        (
            "seed 2^63",
            with(|v| v["seed"] = json!(1u64 << 63)),
            422,
            "invalid-situation",
        ),
        (
            "seed 1.5",
            with(|v| v["seed"] = json!(1.5)),
            422,
            "invalid-request",
        ),
        (
            "seed a string",
            with(|v| v["seed"] = json!("7")),
            422,
            "invalid-request",
        ),
        (
            "origin latitude 91",
            with(|v| v["origin"] = json!({"lat_deg": 91.0, "lon_deg": 0.0})),
            422,
            "invalid-situation",
        ),
        (
            "origin latitude 80.5",
            with(|v| v["origin"] = json!({"lat_deg": 80.5, "lon_deg": 0.0})),
            422,
            "invalid-situation",
        ),
        (
            "origin longitude 181",
            with(|v| v["origin"] = json!({"lat_deg": 0.0, "lon_deg": 181.0})),
            422,
            "invalid-situation",
        ),
        (
            "origin without longitude",
            with(|v| v["origin"] = json!({"lat_deg": 0.0})),
            422,
            "invalid-request",
        ),
        (
            "origin a string",
            with(|v| v["origin"] = json!("54N 10E")),
            422,
            "invalid-request",
        ),
        (
            "origin with altitude",
            with(|v| v["origin"] = json!({"lat_deg": 0.0, "lon_deg": 0.0, "alt_m": 5})),
            422,
            "invalid-request",
        ),
    ] {
        c.push(json_case(name, body, status, slug));
    }
    // Names.
    let long = "s".repeat(4000);
    for (name, body, status, slug) in [
        (
            "unknown scenario",
            with(|v| v["scenario"] = json!("two-sams")),
            404,
            "not-found",
        ),
        (
            "empty scenario",
            with(|v| v["scenario"] = json!("")),
            404,
            "not-found",
        ),
        (
            "long scenario",
            with(|v| v["scenario"] = json!(long)),
            404,
            "not-found",
        ),
        (
            "traversal scenario",
            with(|v| v["scenario"] = json!("../../etc/passwd")),
            404,
            "not-found",
        ),
        (
            "NUL in scenario",
            with(|v| v["scenario"] = json!("fighter\u{0}jammer")),
            404,
            "not-found",
        ),
        (
            "unicode scenario",
            with(|v| v["scenario"] = json!("истребитель")),
            404,
            "not-found",
        ),
        (
            "scenario in capitals",
            with(|v| v["scenario"] = json!("FIGHTER-JAMMER")),
            404,
            "not-found",
        ),
        (
            "unknown model",
            with(|v| v["model"] = json!("nope")),
            404,
            "not-found",
        ),
        (
            "traversal model",
            with(|v| v["model"] = json!("../models/fighter-jammer")),
            404,
            "not-found",
        ),
        (
            "model of another scenario",
            with(|v| v["model"] = json!("fighter-decoy")),
            422,
            "invalid-situation",
        ),
        (
            "no scenario and no model",
            with(|v| {
                v.as_object_mut().unwrap().remove("scenario");
            }),
            422,
            "invalid-situation",
        ),
        (
            "sampling a model is fine, sampling nothing is not",
            with(|v| {
                v.as_object_mut().unwrap().remove("scenario");
                v["deterministic"] = json!(null);
            }),
            422,
            "invalid-situation",
        ),
    ] {
        c.push(json_case(name, body, status, slug));
    }
    // Encodings and syntax.
    let nominal_text = nominal("fighter-jammer").to_string();
    let mut deep = "[".repeat(30_000);
    deep += &"]".repeat(30_000);
    for (name, body) in [
        ("empty body", Vec::new()),
        ("truncated JSON", nominal_text.as_bytes()[..20].to_vec()),
        ("trailing garbage", format!("{nominal_text} x").into_bytes()),
        (
            "two objects",
            format!("{nominal_text}{nominal_text}").into_bytes(),
        ),
        ("invalid UTF-8", b"{\"scenario\": \"\xff\xfe\"}".to_vec()),
        (
            "UTF-16 text",
            nominal_text
                .encode_utf16()
                .flat_map(|u| u.to_le_bytes())
                .collect(),
        ),
        ("single quotes", nominal_text.replace('"', "'").into_bytes()),
        ("a comment", format!("// plan\n{nominal_text}").into_bytes()),
        (
            "a lone surrogate escape",
            br#"{"scenario": "\ud800"}"#.to_vec(),
        ),
        ("unquoted keys", b"{scenario: 1}".to_vec()),
    ] {
        c.push(post(name, body, 400, "malformed-json"));
    }
    // A position is an object with either pair; an array is the wrong shape.
    c.push(json_case(
        "a position is a triple",
        with(|v| v["situation"]["uavs"][0] = json!([40, 40, 1])),
        422,
        "invalid-request",
    ));
    // A strike package's units: roles, overrides, SAM figures, the map's side, limits.
    let unknown_role = strike_with(|v| v["situation"]["uavs"][0]["role"] = json!("bomber"));
    c.push(json_case(
        "a role that is none",
        unknown_role,
        422,
        "invalid-request",
    ));
    let overrides: [Edit; 20] = [
        ("a package UAV without its role", |v| {
            v["situation"]["uavs"][1]
                .as_object_mut()
                .unwrap()
                .remove("role");
        }),
        ("a package without a fighter", |v| {
            v["situation"]["uavs"][0]["role"] = json!("decoy");
            v["situation"]["uavs"][1]["role"] = json!("decoy");
        }),
        ("eleven fighters", |v| {
            v["situation"]["uavs"] = json!((0..11)
                .map(|i| json!({"role": "fighter", "x_km": 10, "y_km": 10 + i}))
                .collect::<Vec<_>>());
        }),
        ("eleven SAMs", |v| {
            v["situation"]["sams"] = json!((0..11)
                .map(|j| json!({"x_km": 150, "y_km": 5 + 17 * j}))
                .collect::<Vec<_>>());
        }),
        ("a map of 20 km", |v| {
            v["situation"]["map_size_km"] = json!(20)
        }),
        ("a map of 5000 km", |v| {
            v["situation"]["map_size_km"] = json!(5000)
        }),
        ("a decoy with a range", |v| {
            v["situation"]["uavs"][3]["range_km"] = json!(10)
        }),
        ("an attack range of 0", |v| {
            v["situation"]["uavs"][0]["range_km"] = json!(0)
        }),
        ("a jam range of 1000 km", |v| {
            v["situation"]["uavs"][2]["range_km"] = json!(1000)
        }),
        ("a top speed of 20 m/s", |v| {
            v["situation"]["uavs"][0]["max_speed_mps"] = json!(20)
        }),
        ("weapons on a jammer", |v| {
            v["situation"]["uavs"][2]["weapons"] = json!(2)
        }),
        ("99 weapons", |v| {
            v["situation"]["uavs"][0]["weapons"] = json!(99)
        }),
        ("fewer weapons than SAMs", |v| {
            v["situation"]["uavs"][0]["weapons"] = json!(1);
            v["situation"]["uavs"][1]["weapons"] = json!(0);
        }),
        ("a SAM range of -5", |v| {
            v["situation"]["sams"][0]["range_km"] = json!(-5)
        }),
        ("a jammed range past the range", |v| {
            v["situation"]["sams"][0]["jammed_range_km"] = json!(60)
        }),
        ("a jammed range of 0", |v| {
            v["situation"]["sams"][0]["jammed_range_km"] = json!(0)
        }),
        ("an empty package", |v| {
            v["situation"]["uavs"] = json!([]);
            v["situation"]["sams"] = json!([]);
        }),
        ("altitudes for the nominal 4v2, not this 3v2", |v| {
            v["situation"]["uavs"].as_array_mut().unwrap().pop();
            v["altitude_m"] = json!([1000, 1000, 1000, 1000]);
        }),
        ("a re-engagement of 5 s", |v| {
            v["situation"]["sams"][1]["reengage_s"] = json!(5)
        }),
        ("a re-engagement of an hour", |v| {
            v["situation"]["sams"][1]["reengage_s"] = json!(3600)
        }),
    ];
    for (name, f) in overrides {
        c.push(json_case(name, strike_with(f), 422, "invalid-situation"));
    }
    let paper: [Edit; 4] = [
        ("a paper scenario's slot given another role", |v| {
            v["situation"]["uavs"][0]["role"] = json!("jammer");
        }),
        ("weapons in a paper scenario", |v| {
            v["situation"]["uavs"][0]["weapons"] = json!(1)
        }),
        ("a SAM range in a paper scenario", |v| {
            v["situation"]["sams"][0]["range_km"] = json!(30)
        }),
        ("a map side in a paper scenario", |v| {
            v["situation"]["map_size_km"] = json!(200)
        }),
    ];
    for (name, f) in paper {
        c.push(json_case(name, with(f), 422, "invalid-situation"));
    }
    c.push(json_case(
        "weapons as a fraction",
        strike_with(|v| v["situation"]["uavs"][0]["weapons"] = json!(1.5)),
        422,
        "invalid-request",
    ));
    // Deep nesting is refused by the first value of the wrong type, not a stack overflow.
    c.push(post(
        "30,000-deep nesting",
        deep.into_bytes(),
        422,
        "invalid-request",
    ));
    // Headers.
    let body = nominal("fighter-jammer").to_string().into_bytes();
    for (name, ct) in [
        ("text/plain", "text/plain"),
        ("form", "application/x-www-form-urlencoded"),
        ("multipart", "multipart/form-data; boundary=x"),
        ("xml", "application/xml"),
        ("an empty content type", ""),
        ("a made-up content type", "application/jsonx"),
    ] {
        let mut k = post(
            format!("content type {name}"),
            body.clone(),
            415,
            "unsupported-media-type",
        );
        k.headers = vec![("content-type", ct.to_string())];
        c.push(k);
    }
    let mut k = post(
        "no content type",
        body.clone(),
        415,
        "unsupported-media-type",
    );
    k.headers.clear();
    c.push(k);
    for (path, accept) in [
        ("/plan", "text/csv"),
        ("/plan", "application/json;q=0"),
        ("/plan", "image/png"),
        ("/plan/render", "text/html"),
        ("/plan/render", "image/*;q=0"),
        ("/plan/render", "application/json"),
    ] {
        let mut k = post(
            format!("{path} with Accept {accept}"),
            body.clone(),
            406,
            "not-acceptable",
        );
        k.path = path.into();
        k.headers.push(("accept", accept.into()));
        c.push(k);
    }
    for q in [
        "format=kml",
        "format=",
        "format=GEOJSON",
        "format=json&format=geojson",
        "format=%ff",
    ] {
        let mut k = post(format!("query {q}"), body.clone(), 400, "invalid-query");
        k.path = format!("/plan?{q}");
        c.push(k);
    }
    // Sizes.
    let pad = with(|v| v["pad"] = json!("x".repeat(70_000)));
    c.push(json_case(
        "a body over the limit",
        pad,
        413,
        "body-too-large",
    ));
    let mut k = post(
        "a declared length over the limit",
        b"{}".to_vec(),
        413,
        "body-too-large",
    );
    k.headers.push(("content-length", "1000000".into()));
    k.body = vec![b' '; 0];
    c.push(k);
    // Routes and methods.
    for (method, path, status, slug) in [
        ("GET", "/plan", 405, "method-not-allowed"),
        ("PUT", "/plan", 405, "method-not-allowed"),
        ("DELETE", "/models", 405, "method-not-allowed"),
        ("POST", "/healthz", 405, "method-not-allowed"),
        ("GET", "/models/nope", 404, "not-found"),
        ("GET", "/models/..%2F..%2Fetc%2Fpasswd", 404, "not-found"),
        ("GET", "/assets/..%2F..%2FCargo.toml", 404, "not-found"),
        ("GET", "/assets/planner.js.map", 404, "not-found"),
        ("GET", "/nowhere", 404, "not-found"),
        ("GET", "/plan/render/extra", 404, "not-found"),
    ] {
        c.push(Case {
            name: format!("{method} {path}"),
            method,
            path: path.into(),
            headers: Vec::new(),
            body: Vec::new(),
            status,
            slug,
        });
    }
    c
}

async fn send(app: &TestApp, case: &Case) -> reqwest::Response {
    let method = reqwest::Method::from_bytes(case.method.as_bytes()).unwrap();
    let mut r = app
        .client
        .request(method, format!("{}{}", app.base, case.path))
        .body(case.body.clone());
    for (k, v) in &case.headers {
        r = r.header(*k, v);
    }
    r.send().await.unwrap()
}

#[tokio::test]
async fn every_bad_input_gets_its_status_and_problem_type() {
    let app = spawn_app_with(|c| c.max_body_bytes = 64 * 1024).await;
    let cases = cases();
    assert!(cases.len() >= 100, "{} cases", cases.len());
    let mut wrong = Vec::new();
    for case in &cases {
        let r = send(&app, case).await;
        let status = r.status().as_u16();
        let ct = crate::api::content_type(&r);
        let v: Value = r.json().await.unwrap_or(Value::Null);
        let slug = v["type"]
            .as_str()
            .and_then(|t| t.strip_prefix("urn:sead-planner:problem:"))
            .unwrap_or("-")
            .to_string();
        if status != case.status || slug != case.slug || !ct.starts_with("application/problem+json")
        {
            wrong.push(format!(
                "{}: got {status} {slug} ({ct}), want {} {}: {}",
                case.name, case.status, case.slug, v["detail"]
            ));
        }
    }
    assert!(
        wrong.is_empty(),
        "{} of {} cases:\n{}",
        wrong.len(),
        cases.len(),
        wrong.join("\n")
    );
    // And the server still plans.
    assert_eq!(
        app.post_plan(&nominal("fighter-decoy")).await.status(),
        StatusCode::OK
    );
}

/// Arbitrary JSON, biased toward the request's own field names.
fn arb_json() -> impl Strategy<Value = Value> {
    let key = prop_oneof![
        Just("scenario".to_string()),
        Just("model".to_string()),
        Just("situation".to_string()),
        Just("uavs".to_string()),
        Just("sams".to_string()),
        Just("x_km".to_string()),
        Just("y_km".to_string()),
        Just("max_steps".to_string()),
        Just("deterministic".to_string()),
        Just("seed".to_string()),
        Just("origin".to_string()),
        Just("lat_deg".to_string()),
        Just("lon_deg".to_string()),
        "[a-z_]{0,8}",
    ];
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<i64>().prop_map(|n| json!(n)),
        any::<u64>().prop_map(|n| json!(n)),
        (-1e6f64..1e6).prop_map(|f| json!(f)),
        (0.0f64..100.0).prop_map(|f| json!(f)),
        prop_oneof![
            Just("fighter-jammer".to_string()),
            Just("fighter-decoy".to_string()),
            ".{0,12}"
        ]
        .prop_map(Value::String),
    ];
    leaf.prop_recursive(4, 48, 6, move |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map(key.clone(), inner, 0..6)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

#[test]
fn arbitrary_json_never_gets_a_5xx() {
    let rt = tokio::runtime::Runtime::new().unwrap();
    let app = rt.block_on(spawn_app_with(|_| {}));
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: 256,
        ..ProptestConfig::default()
    });
    runner
        .run(&arb_json(), |body| {
            let r = rt
                .block_on(
                    app.client
                        .post(format!("{}/plan", app.base))
                        .json(&body)
                        .send(),
                )
                .unwrap();
            let status = r.status();
            prop_assert!(!status.is_server_error(), "{status} for {body}");
            if status.is_client_error() {
                let ct = crate::api::content_type(&r);
                prop_assert!(
                    ct.starts_with("application/problem+json"),
                    "{ct} for {body}"
                );
            } else {
                prop_assert!(status.is_success(), "{status} for {body}");
            }
            Ok(())
        })
        .unwrap();
}
