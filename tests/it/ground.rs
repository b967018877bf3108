//! Plans on the Earth: WGS 84 geodesy against Karney's own Python implementation,
//! situations given in degrees, absolute times, and the ground-station files read back
//! by the libraries ground stations use (pymavlink, MAVSDK).

use reqwest::StatusCode;
use sead_planner::evaluation::{eval_sets, TRAINING_EVAL_SEED};
use sead_planner::geo::GeoOrigin;
use sead_planner::planner::geometry::{
    segment_distance, waypoints, ACCEPTANCE_RADIUS_M, ROUTE_FIDELITY_M, ROUTE_TOLERANCE_KM,
};
use sead_planner::planner::{plan_mission, Controller, Scripted};
use sead_planner::policy::OnnxPolicy;
use sead_planner::sim::Mission;
use serde_json::{json, Value};

use crate::api::{content_type, error_fields, nominal, post_with, problem, spawn_app};
use crate::helpers::{ort_env, python};

/// Metres between two nearby points given as (lat, lon) degrees.
fn metres(a: [f64; 2], b: [f64; 2]) -> f64 {
    let dlat = (a[0] - b[0]) * 111_320.0;
    let dlon = (a[1] - b[1] + 540.0).rem_euclid(360.0) - 180.0;
    let dlon = dlon * 111_320.0 * a[0].to_radians().cos();
    (dlat * dlat + dlon * dlon).sqrt()
}

#[test]
fn geodesy_matches_the_reference_within_a_metre() {
    let out = std::process::Command::new(python())
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/tools/geodesy_reference.py"
        ))
        .output()
        .expect("python with geographiclib (scripts/setup-python.sh)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cases: Vec<Value> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(cases.len(), 100);
    let f = |v: &Value, i: usize| v[i].as_f64().unwrap();
    let mut worst: f64 = 0.0;
    for c in &cases {
        let o = GeoOrigin::new(f(&c["origin"], 0), f(&c["origin"], 1)).unwrap();
        // Forward: map km to degrees.
        let [lon, lat] = o.to_lon_lat([f(&c["map_km"], 0), f(&c["map_km"], 1)]);
        let e = metres([lat, lon], [f(&c["lat_lon"], 0), f(&c["lat_lon"], 1)]);
        // Inverse: degrees to map km.
        let m = o.to_map(f(&c["inverse_lat_lon"], 0), f(&c["inverse_lat_lon"], 1));
        let want = [f(&c["inverse_map_km"], 0), f(&c["inverse_map_km"], 1)];
        let ei = ((m[0] - want[0]).powi(2) + (m[1] - want[1]).powi(2)).sqrt() * 1e3;
        assert!(
            e < 1.0 && ei < 1.0,
            "band {}: forward {e} m, inverse {ei} m",
            c["band"]
        );
        worst = worst.max(e).max(ei);
    }
    // Both sides are Karney's algorithm: far below the metre the issue asks for.
    assert!(worst < 1e-3, "worst {worst} m");
}

/// The nominal situation of `scenario` given in degrees: each unit's km position
/// converted by `origin` (what a front end in degrees would send).
fn in_degrees(scenario: &str, origin: GeoOrigin) -> Value {
    let mut body = nominal(scenario);
    for side in ["uavs", "sams"] {
        for p in body["situation"][side].as_array_mut().unwrap() {
            let [lon, lat] =
                origin.to_lon_lat([p["x_km"].as_f64().unwrap(), p["y_km"].as_f64().unwrap()]);
            *p = json!({"lat_deg": lat, "lon_deg": lon});
        }
    }
    body
}

#[tokio::test]
async fn a_plan_in_degrees_is_the_plan_in_the_km_they_convert_to() {
    let app = spawn_app().await;
    let origin = GeoOrigin::new(54.3, 10.1).unwrap();
    for scenario in ["fighter-jammer", "fighter-decoy"] {
        let mut deg = in_degrees(scenario, origin);
        deg["origin"] = json!({"lat_deg": 54.3, "lon_deg": 10.1});
        // The km positions the server computes for those degrees.
        let mut km = deg.clone();
        for side in ["uavs", "sams"] {
            for p in km["situation"][side].as_array_mut().unwrap() {
                let m = origin.to_map(
                    p["lat_deg"].as_f64().unwrap(),
                    p["lon_deg"].as_f64().unwrap(),
                );
                *p = json!({"x_km": m[0], "y_km": m[1]});
            }
        }
        let a = app.post_plan(&deg).await;
        assert_eq!(a.status(), StatusCode::OK);
        let a = a.text().await.unwrap();
        let b = app.post_plan(&km).await.text().await.unwrap();
        if a != b {
            let (va, vb): (Value, Value) = (
                serde_json::from_str(&a).unwrap(),
                serde_json::from_str(&b).unwrap(),
            );
            let differs: Vec<&String> = va
                .as_object()
                .unwrap()
                .iter()
                .filter(|(k, v)| vb.get(k.as_str()) != Some(v))
                .map(|(k, _)| k)
                .collect();
            panic!("{scenario}: the answers differ in {differs:?}");
        }
        let v: Value = serde_json::from_str(&a).unwrap();
        assert_eq!(v["outcome"]["status"], "success");
        assert_eq!(v["origin"], json!({"lat_deg": 54.3, "lon_deg": 10.1}));
        // Every part carries degrees: decisions, trajectory, events, waypoints.
        assert!(v["decisions"][0]["commands"][0]["lat_deg"].is_f64());
        assert!(v["trajectory"][0]["points"][1]["lon_deg"].is_f64());
        assert!(v["events"][0]["lat_deg"].is_f64());
        let w0 = &v["waypoints"][0]["waypoints"][0];
        let start = deg["situation"]["uavs"][0].clone();
        assert!(
            metres(
                [
                    w0["lat_deg"].as_f64().unwrap(),
                    w0["lon_deg"].as_f64().unwrap()
                ],
                [
                    start["lat_deg"].as_f64().unwrap(),
                    start["lon_deg"].as_f64().unwrap()
                ]
            ) < 0.02,
            "the first waypoint is the start"
        );
        assert!(
            w0["speed_mps"].as_f64().unwrap() > 0.0,
            "no speed 0 at the start"
        );
    }
}

#[tokio::test]
async fn degrees_without_an_origin_get_the_documented_default() {
    let app = spawn_app().await;
    let body = in_degrees("fighter-jammer", GeoOrigin::new(-33.9, 151.2).unwrap());
    let v: Value = app.post_plan(&body).await.json().await.unwrap();
    assert_eq!(v["outcome"]["status"], "success", "{v}");
    let o = GeoOrigin::new(
        v["origin"]["lat_deg"].as_f64().unwrap(),
        v["origin"]["lon_deg"].as_f64().unwrap(),
    )
    .unwrap();
    // The units' box is centred on the map: its centre within 1 km of (50, 50).
    let pts: Vec<[f64; 2]> = ["uavs", "sams"]
        .iter()
        .flat_map(|s| body["situation"][*s].as_array().unwrap().clone())
        .map(|p| {
            [
                p["lat_deg"].as_f64().unwrap(),
                p["lon_deg"].as_f64().unwrap(),
            ]
        })
        .collect();
    let mid = |i: usize| {
        let lo = pts.iter().map(|p| p[i]).fold(f64::INFINITY, f64::min);
        let hi = pts.iter().map(|p| p[i]).fold(f64::NEG_INFINITY, f64::max);
        (lo + hi) / 2.0
    };
    let c = o.to_map(mid(0), mid(1));
    assert!(
        (c[0] - 50.0).abs() < 1.0 && (c[1] - 50.0).abs() < 1.0,
        "{c:?}"
    );
    // With that origin, GeoJSON and the ground-station files need nothing more.
    let r = post_with(&app, "/plan?format=geojson", None, &body).await;
    assert_eq!(r.status(), StatusCode::OK);
}

#[tokio::test]
async fn bad_degrees_are_named_in_the_unit_the_client_used() {
    let app = spawn_app().await;
    let mut body = in_degrees("fighter-jammer", GeoOrigin::new(54.3, 10.1).unwrap());
    body["origin"] = json!({"lat_deg": 54.3, "lon_deg": 10.1});
    body["situation"]["uavs"][0] = json!({"lat_deg": 95.0, "lon_deg": 10.2});
    body["situation"]["uavs"][1] = json!({"lat_deg": 54.2, "lon_deg": 10.2});
    body["start_time"] = json!("14/12/2026 09:30");
    body["altitude_m"] = json!([1000.0]);
    let v = problem(app.post_plan(&body).await, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_eq!(
        error_fields(&v),
        ["start_time", "altitude_m", "situation.uavs[0].lat_deg"]
    );
    // In range, but south of the map's corner: the unit is named, with its degrees.
    body["situation"]["uavs"][0] = json!({"lat_deg": 54.6, "lon_deg": 10.7});
    body["start_time"] = json!("2026-12-14T09:30:00Z");
    body["altitude_m"] = json!(800.0);
    let v = problem(app.post_plan(&body).await, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_eq!(error_fields(&v), ["situation.uavs[1]"]);
    let msg = v["errors"][0]["message"].as_str().unwrap();
    assert!(
        msg.contains("54.2°") && msg.contains("outside the map"),
        "{msg}"
    );
    // Times beyond what RFC 3339 writes once the mission runs; a bad altitude of one
    // UAV, by its index.
    body["situation"]["uavs"][1] = json!({"lat_deg": 54.65, "lon_deg": 10.6});
    // A leap second, which the clock of every output does not count (it would read as
    // 23:59:59.999999999).
    for t in [
        "9999-12-31T23:59:59Z",
        "0000-01-01T00:00:00+01:00",
        "2016-12-31T23:59:60Z",
        "2017-01-01T00:59:60+01:00",
    ] {
        body["start_time"] = json!(t);
        body["altitude_m"] = json!([1000.0, -5.0]);
        let v = problem(app.post_plan(&body).await, StatusCode::UNPROCESSABLE_ENTITY).await;
        assert_eq!(error_fields(&v), ["start_time", "altitude_m[1]"], "{t}");
    }
    body["start_time"] = json!("2026-12-14T09:30:00Z");
    body["altitude_m"] = json!(800.0);
    // Units near a pole with no origin: the default cannot be placed; `origin` is named.
    let mut polar = body.clone();
    polar.as_object_mut().unwrap().remove("origin");
    for side in ["uavs", "sams"] {
        for p in polar["situation"][side].as_array_mut().unwrap() {
            p["lat_deg"] = json!(89.5);
        }
    }
    let v = problem(
        app.post_plan(&polar).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_eq!(error_fields(&v), ["origin"]);
    // A mix of km and degrees in one unit.
    body["situation"]["uavs"][1] = json!({"lat_deg": 54.6, "x_km": 3.0});
    let v = problem(app.post_plan(&body).await, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert!(v["detail"]
        .as_str()
        .unwrap()
        .contains("give either x_km and y_km"));
}

#[tokio::test]
async fn start_times_make_every_time_absolute() {
    let app = spawn_app().await;
    let mut body = nominal("fighter-decoy");
    body["origin"] = json!({"lat_deg": 54.3, "lon_deg": 10.1});
    body["start_time"] = json!("2026-12-14T10:30:00+01:00");
    let v: Value = app.post_plan(&body).await.json().await.unwrap();
    assert_eq!(v["start_time"], "2026-12-14T09:30:00Z");
    assert_eq!(v["decisions"][1]["time"], "2026-12-14T09:30:04Z");
    assert_eq!(
        v["trajectory"][0]["points"][2]["time"],
        "2026-12-14T09:30:08Z"
    );
    let last = v["events"].as_array().unwrap().last().unwrap().clone();
    let t = last["t_s"].as_f64().unwrap() as i64;
    assert_eq!(
        last["time"],
        format!("2026-12-14T09:{:02}:{:02}Z", 30 + t / 60, t % 60)
    );
    let doc: Value = answer(&app, "/plan?format=geojson", &body).await;
    let track = doc["features"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["properties"]["feature"] == "track")
        .unwrap();
    assert_eq!(track["properties"]["start_time"], "2026-12-14T09:30:00Z");
    let times = track["properties"]["time"].as_array().unwrap();
    assert_eq!(
        times.len(),
        track["geometry"]["coordinates"].as_array().unwrap().len()
    );
    assert_eq!(track["properties"]["end_time"], *times.last().unwrap());
}

/// The `.plan`'s items checked against the JSON answer's route of the same UAV, and
/// returned in the form the readers' check takes. A file flies the plan's turn points
/// (in order, ending at the last) with no leg shorter than the acceptance radius; each
/// leg at a speed its vehicle flies (an airspeed of at least 80 m/s for a fixed wing,
/// a ground speed for a multirotor), with holds (`NAV_LOITER_TIME`, leaving toward
/// the next leg) where the plan is slower; flown so, legs and holds take the plan's
/// time to within 5 s. Then the role's default end: return to launch for a fighter or
/// a jammer, a loiter at the last point for a decoy (a fixed wing's at 60° of bank).
pub fn checked_items(doc: &Value, route: &Value, fixed_wing: bool) -> Vec<Value> {
    let radius = route["acceptance_radius_m"]
        .as_f64()
        .unwrap_or(ACCEPTANCE_RADIUS_M);
    let alt = route["altitude_m"].as_f64().unwrap();
    let points = route["waypoints"].as_array().unwrap();
    let pos = |w: &Value| {
        [
            w["lat_deg"].as_f64().unwrap(),
            w["lon_deg"].as_f64().unwrap(),
        ]
    };
    let items = doc["mission"]["items"].as_array().unwrap();
    let mut out = Vec::new();
    let (mut at, mut speed, mut t, mut next) = (pos(&points[0]), None::<f64>, 0.0, 1usize);
    let mut legs = 0;
    for it in items {
        let p = it["params"].as_array().unwrap();
        let (command, frame) = (
            it["command"].as_u64().unwrap(),
            it["frame"].as_u64().unwrap(),
        );
        let mut e = json!({"command": command, "frame": frame, "params": p[..4]});
        if frame == 3 {
            e["lat"] = p[4].clone();
            e["lon"] = p[5].clone();
            e["alt"] = p[6].clone();
            assert_eq!(p[6].as_f64().unwrap(), alt);
        }
        match command {
            178 => {
                assert_eq!(
                    p[0].as_f64().unwrap(),
                    if fixed_wing { 0.0 } else { 1.0 },
                    "airspeed for a fixed wing"
                );
                let v = p[1].as_f64().unwrap();
                assert!(v >= if fixed_wing { 80.0 } else { 1.0 } - 1e-9, "{v} m/s");
                speed = Some(v);
            }
            19 => {
                let here = [p[4].as_f64().unwrap(), p[5].as_f64().unwrap()];
                assert!(metres(here, at) < 1e-3, "a hold where the last leg ended");
                assert_eq!(p[1], json!(1.0), "leaves toward the next leg");
                t += p[0].as_f64().unwrap();
            }
            16 => {
                let to = [p[4].as_f64().unwrap(), p[5].as_f64().unwrap()];
                let d = metres(at, to);
                assert!(
                    d >= radius - 1.0 || next + 1 == points.len(),
                    "a {d:.0} m leg"
                );
                t += d / speed.expect("a speed before the first leg");
                // One of the plan's turn points, in order.
                let k = (next..points.len())
                    .find(|&k| metres(pos(&points[k]), to) < 1e-3)
                    .expect("every waypoint is one of the plan's turn points, in order");
                next = k + 1;
                at = to;
                legs += 1;
                assert_eq!(p[1].as_f64().unwrap(), radius);
            }
            17 | 20 => {}
            c => panic!("unexpected command {c}"),
        }
        out.push(e);
    }
    assert!(legs > 0);
    assert_eq!(
        next,
        points.len(),
        "the file ends at the plan's last turn point"
    );
    let planned =
        points.last().unwrap()["t_s"].as_f64().unwrap() - points[0]["t_s"].as_f64().unwrap();
    // The flat-Earth metres here differ from the planner's by well under 0.1 %.
    assert!(
        (planned - t) >= -0.002 * planned - 0.5 && planned - t < 5.0 + 0.002 * planned,
        "{t:.1} s flown, {planned} s planned"
    );
    let end = items.last().unwrap();
    if route["role"] == "decoy" {
        assert_eq!(end["command"], 17);
        let r = end["params"][2].as_f64().unwrap();
        let v = speed.unwrap().max(80.0);
        let want = if fixed_wing {
            (v * v / (9.806_65 * 60f64.to_radians().tan()))
                .max(radius)
                .round()
        } else {
            radius
        };
        assert_eq!(r, want);
    } else {
        assert_eq!(end["command"], 20);
    }
    out
}

#[tokio::test]
async fn ground_station_files_load_in_pymavlink_and_mavsdk() {
    let app = spawn_app().await;
    let dir = std::env::temp_dir().join(format!("sead-ground-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for scenario in [
        "fighter-jammer",
        "fighter-decoy",
        "fighter-decoy-fixed-wing",
    ] {
        let fixed_wing = scenario.ends_with("-fixed-wing");
        let mut body = nominal(scenario);
        body["origin"] = json!({"lat_deg": 54.3, "lon_deg": 10.1});
        body["altitude_m"] = json!([1500.0, 900.0]);
        let plan: Value = app.post_plan(&body).await.json().await.unwrap();
        let geo: Value = answer(&app, "/plan?format=geojson", &body).await;
        for (uav, which) in [
            (0usize, "0"),
            (1, plan["waypoints"][1]["role"].as_str().unwrap()),
        ] {
            let route = &plan["waypoints"][uav];
            let wpl = post_with(&app, &format!("/plan?format=wpl&uav={which}"), None, &body).await;
            assert_eq!(wpl.status(), StatusCode::OK);
            assert_eq!(content_type(&wpl), "text/plain; charset=utf-8");
            let disposition = wpl.headers()["content-disposition"]
                .to_str()
                .unwrap()
                .to_string();
            let role = route["role"].as_str().unwrap();
            assert!(
                disposition.starts_with("attachment; filename=\"sead-")
                    && disposition.ends_with(&format!("-uav{uav}-{role}.waypoints\"")),
                "{disposition}"
            );
            // The file says where it ends and why: home for a fighter or jammer, a
            // circle where the plan loses a decoy, at the route's last waypoint.
            let end = wpl.headers()["sead-mission-end"]
                .to_str()
                .unwrap()
                .to_string();
            let last = route["waypoints"].as_array().unwrap().last().unwrap();
            let lost = plan["events"]
                .as_array()
                .unwrap()
                .iter()
                .any(|e| e["kind"] == "uav_destroyed" && e["uav"] == uav && e["sam"] == 0);
            let (item, why) = match (role, lost) {
                ("decoy", true) => (
                    "loiter",
                    "circles at the last waypoint, where the plan has it lost to sam0",
                ),
                ("decoy", false) => ("loiter", "circles at the last waypoint"),
                _ => ("rtl", "returns to launch after the last waypoint"),
            };
            assert_eq!(
                end,
                format!(
                    "{item}; t_s={:.1}; lat_deg={:.7}; lon_deg={:.7}; why=\"{why}\"",
                    last["t_s"].as_f64().unwrap(),
                    last["lat_deg"].as_f64().unwrap(),
                    last["lon_deg"].as_f64().unwrap()
                )
            );
            let wpl_path = dir.join(format!("{scenario}-{uav}.waypoints"));
            std::fs::write(&wpl_path, wpl.bytes().await.unwrap()).unwrap();
            let qgc = post_with(
                &app,
                &format!("/plan?format=qgc&uav={which}&firmware=ardupilot"),
                None,
                &body,
            )
            .await;
            assert_eq!(qgc.status(), StatusCode::OK);
            // Its own media type: `application/json` is the plan's schema alone.
            assert_eq!(
                content_type(&qgc),
                "application/vnd.qgroundcontrol.plan+json"
            );
            let qgc_text = qgc.text().await.unwrap();
            let doc: Value = serde_json::from_str(&qgc_text).unwrap();
            check_qgc_format(&doc, route, fixed_wing);
            let fence = expected_fence(&geo, &doc);
            let qgc_path = dir.join(format!("{scenario}-{uav}.plan"));
            std::fs::write(&qgc_path, &qgc_text).unwrap();
            let w0 = &route["waypoints"][0];
            let expected = json!({
                "wpl": wpl_path, "qgc": qgc_path,
                "home": [w0["lat_deg"], w0["lon_deg"]],
                "items": checked_items(&doc, route, fixed_wing),
                "fence": fence,
            });
            let exp_path = dir.join(format!("{scenario}-{uav}.json"));
            std::fs::write(&exp_path, expected.to_string()).unwrap();
            let out = std::process::Command::new(python())
                .arg(concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/tests/tools/check_ground_files.py"
                ))
                .arg(&exp_path)
                .output()
                .expect("python with pymavlink and mavsdk (scripts/setup-python.sh)");
            assert!(
                out.status.success(),
                "{scenario} uav {uav}: {}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The geofence a `.plan` must carry, from the GeoJSON answer of the same plan: an
/// exclusion circle per SAM at its unjammed range (the GeoJSON's SAM point and range),
/// inside the map's square; checked against the `.plan` here, returned for the readers.
pub fn expected_fence(geo: &Value, doc: &Value) -> Value {
    let features = geo["features"].as_array().unwrap();
    let sams: Vec<&Value> = features
        .iter()
        .filter(|f| f["properties"]["feature"] == "sam")
        .collect();
    assert!(!sams.is_empty(), "the GeoJSON has the SAM");
    let circles = doc["geoFence"]["circles"].as_array().unwrap();
    assert_eq!(circles.len(), sams.len(), "a circle per live SAM");
    for (c, f) in circles.iter().zip(&sams) {
        assert_eq!(c["inclusion"], false);
        assert_eq!(c["version"], 1);
        let [lon, lat] = [0, 1].map(|k| f["geometry"]["coordinates"][k].as_f64().unwrap());
        let center = &c["circle"]["center"];
        assert!(
            (center[0].as_f64().unwrap() - lat).abs() < 1e-6,
            "{center} vs {lat}"
        );
        assert!((center[1].as_f64().unwrap() - lon).abs() < 1e-6);
        let ring = features
            .iter()
            .find(|r| {
                r["properties"]["ring"] == "sam_range"
                    && r["properties"]["sam"] == f["properties"]["sam"]
            })
            .expect("the SAM's unjammed ring");
        let range_km = ring["properties"]["radius_km"].as_f64().unwrap();
        assert_eq!(c["circle"]["radius"].as_f64().unwrap(), range_km * 1000.0);
    }
    let polygons = doc["geoFence"]["polygons"].as_array().unwrap();
    assert_eq!(polygons.len(), 1);
    assert_eq!(polygons[0]["inclusion"], true);
    assert_eq!(
        polygons[0]["polygon"].as_array().unwrap().len(),
        4,
        "the map's corners"
    );
    json!({"circles": circles, "polygon": polygons[0]["polygon"]})
}

/// The JSON (a plan, GeoJSON or a `.plan`) `POST path` answers with `body`.
pub async fn answer(app: &crate::api::TestApp, path: &str, body: &Value) -> Value {
    post_with(app, path, None, body).await.json().await.unwrap()
}

/// The fields QGroundControl's documented plan format ("Plan File Format", QGC dev
/// guide) requires, with their types.
pub fn check_qgc_format(doc: &Value, route: &Value, fixed_wing: bool) {
    assert_eq!(doc["fileType"], "Plan");
    assert_eq!(doc["version"], 1);
    assert!(doc["groundStation"].is_string());
    let m = &doc["mission"];
    assert_eq!(m["version"], 2);
    assert_eq!(m["firmwareType"], 3, "ardupilot");
    assert_eq!(
        m["vehicleType"],
        if fixed_wing { 1 } else { 2 },
        "a fixed wing under flight limits, else a multirotor"
    );
    assert!(m["cruiseSpeed"].as_f64().unwrap() > 0.0);
    assert!(m["hoverSpeed"].is_number());
    assert_eq!(m["globalPlanAltitudeMode"], 1);
    let home = m["plannedHomePosition"].as_array().unwrap();
    assert_eq!(home.len(), 3);
    assert!(home.iter().all(Value::is_number));
    let items = m["items"].as_array().unwrap();
    assert!(!items.is_empty(), "at least one mission item");
    for (k, it) in items.iter().enumerate() {
        assert_eq!(it["type"], "SimpleItem");
        assert_eq!(it["autoContinue"], true);
        assert_eq!(it["doJumpId"], k as u64 + 1);
        assert!(it["command"].is_u64() && it["frame"].is_u64());
        let p = it["params"].as_array().unwrap();
        assert_eq!(p.len(), 7);
        assert!(p.iter().all(|v| v.is_number() || v.is_null()));
        if it["command"] == 16 {
            assert_eq!(it["frame"], 3);
            assert_eq!(it["AltitudeMode"], 1);
            assert_eq!(it["Altitude"], route["altitude_m"]);
            assert!(it["AMSLAltAboveTerrain"].is_null());
            assert!(p[3].is_null(), "yaw unset");
        }
    }
    let n_wp = items.iter().filter(|i| i["command"] == 16).count();
    assert!(n_wp < route["waypoints"].as_array().unwrap().len());
    for key in ["geoFence", "rallyPoints"] {
        assert_eq!(doc[key]["version"], 2);
    }
    assert_eq!(doc["rallyPoints"]["points"], json!([]));
}

#[tokio::test]
async fn ground_station_requests_are_checked() {
    let app = spawn_app().await;
    let mut body = nominal("fighter-jammer");
    // No origin and units in km: nothing places the map on the Earth.
    let v = problem(
        post_with(&app, "/plan?format=qgc", None, &body).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_eq!(error_fields(&v), ["origin"]);
    body["origin"] = json!({"lat_deg": 54.3, "lon_deg": 10.1});
    for (q, status, field) in [
        ("format=wpl&uav=2", StatusCode::BAD_REQUEST, None::<&str>),
        ("format=wpl&uav=decoy", StatusCode::BAD_REQUEST, None),
        ("format=json&uav=0", StatusCode::BAD_REQUEST, None),
        ("format=wpl&firmware=px4", StatusCode::BAD_REQUEST, None),
        ("format=qgc&firmware=inav", StatusCode::BAD_REQUEST, None),
    ] {
        let v = problem(
            post_with(&app, &format!("/plan?{q}"), None, &body).await,
            status,
        )
        .await;
        if let Some(f) = field {
            assert_eq!(error_fields(&v), [f], "{q}");
        }
    }
    // The default UAV is 0; the default firmware PX4.
    let doc: Value = answer(&app, "/plan?format=qgc", &body).await;
    assert_eq!(doc["mission"]["firmwareType"], 12);
    // The end chosen: a loiter at the last point, or none (the last item a waypoint).
    let items = |doc: &Value| doc["mission"]["items"].as_array().unwrap().clone();
    let rtl = items(&doc);
    assert_eq!(
        rtl.last().unwrap()["command"],
        20,
        "a fighter returns to launch by default"
    );
    for (end, last) in [("loiter", 17), ("none", 16), ("rtl", 20)] {
        let doc: Value = answer(&app, &format!("/plan?format=qgc&end={end}"), &body).await;
        assert_eq!(items(&doc).last().unwrap()["command"], last, "end={end}");
    }
    // A wider acceptance radius: fewer, longer legs, none shorter than it.
    let wide: Value = answer(&app, "/plan?format=qgc&acceptance_radius_m=2000", &body).await;
    let waypoints = |doc: &Value| -> Vec<[f64; 2]> {
        items(doc)
            .iter()
            .filter(|i| i["command"] == 16)
            .map(|i| {
                [
                    i["params"][4].as_f64().unwrap(),
                    i["params"][5].as_f64().unwrap(),
                ]
            })
            .collect()
    };
    let (narrow_wps, wide_wps) = (waypoints(&doc), waypoints(&wide));
    assert!(
        wide_wps.len() < narrow_wps.len(),
        "{} vs {}",
        wide_wps.len(),
        narrow_wps.len()
    );
    let home = wide["mission"]["plannedHomePosition"].as_array().unwrap();
    let mut at = [home[0].as_f64().unwrap(), home[1].as_f64().unwrap()];
    for (k, w) in wide_wps.iter().enumerate() {
        assert!(
            metres(at, *w) >= 1999.0 || k + 1 == wide_wps.len(),
            "leg {k}"
        );
        at = *w;
    }
    assert!(items(&wide)
        .iter()
        .filter(|i| i["command"] == 16)
        .all(|i| i["params"][1] == json!(2000.0)));
    for r in ["5", "6000", "nan"] {
        problem(
            post_with(
                &app,
                &format!("/plan?format=wpl&acceptance_radius_m={r}"),
                None,
                &body,
            )
            .await,
            StatusCode::BAD_REQUEST,
        )
        .await;
    }
    // A takeoff first, at home, to the altitude asked; a multirotor's has no pitch.
    let with_takeoff: Value = answer(&app, "/plan?format=qgc&takeoff_alt_m=120", &body).await;
    let first = &items(&with_takeoff)[0];
    assert_eq!(first["command"], 22);
    assert_eq!(first["params"][6], json!(120.0));
    assert_eq!(
        first["params"][0],
        json!(0.0),
        "a multirotor's takeoff has no pitch"
    );
    let home = &with_takeoff["mission"]["plannedHomePosition"];
    assert_eq!(first["params"][4], home[0]);
    assert_eq!(first["params"][5], home[1]);
    // Then to where the plan starts, from which its legs' times count.
    let second = &items(&with_takeoff)[1];
    assert_eq!(second["command"], 16);
    assert_eq!(second["params"][4], home[0]);
    assert_eq!(items(&with_takeoff).len(), items(&doc).len() + 2);
    for h in ["5", "1e9"] {
        problem(
            post_with(
                &app,
                &format!("/plan?format=qgc&takeoff_alt_m={h}"),
                None,
                &body,
            )
            .await,
            StatusCode::BAD_REQUEST,
        )
        .await;
    }
    // Home given (a re-plan's launch point): the file's home, where a takeoff starts
    // and a return to launch goes.
    let launched: Value = answer(
        &app,
        "/plan?format=qgc&home=54.25,10.05&takeoff_alt_m=100",
        &body,
    )
    .await;
    let home = &launched["mission"]["plannedHomePosition"];
    assert_eq!(
        [home[0].clone(), home[1].clone()],
        [json!(54.25), json!(10.05)]
    );
    // A home away from the start: the file flies from it to the start first.
    let start = &doc["mission"]["plannedHomePosition"];
    let to_start = &items(&launched)[1];
    assert_eq!(to_start["command"], 16);
    assert_eq!(
        [to_start["params"][4].clone(), to_start["params"][5].clone()],
        [start[0].clone(), start[1].clone()]
    );
    let takeoff = &items(&launched)[0];
    assert_eq!(
        [takeoff["params"][4].clone(), takeoff["params"][5].clone()],
        [json!(54.25), json!(10.05)]
    );
    let wpl = post_with(&app, "/plan?format=wpl&home=54.25,10.05", None, &body)
        .await
        .text()
        .await
        .unwrap();
    let line0: Vec<&str> = wpl.lines().nth(1).unwrap().split('\t').collect();
    assert_eq!((line0[8], line0[9]), ("54.2500000", "10.0500000"), "{wpl}");
    for bad in ["abc", "95,10", "54.2", "54,x", "1e1,2", " 54,10", "054,10"] {
        let v = problem(
            post_with(&app, &format!("/plan?format=qgc&home={bad}"), None, &body).await,
            StatusCode::BAD_REQUEST,
        )
        .await;
        assert!(v["detail"].as_str().unwrap().contains("home"), "{bad}: {v}");
    }
    // An altitude no one means is refused, naming it.
    let mut low = body.clone();
    low["altitude_m"] = json!(1e-300);
    let v = problem(
        post_with(&app, "/plan?format=wpl", None, &low).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_eq!(error_fields(&v), ["altitude_m"]);
    // With the JSON answer they have no effect (their ranges still checked).
    let plain: Value = app.post_plan(&body).await.json().await.unwrap();
    for q in [
        "end=rtl",
        "allow_unsuccessful=true",
        "acceptance_radius_m=100",
        "takeoff_alt_m=100",
    ] {
        let r = post_with(&app, &format!("/plan?{q}"), None, &body).await;
        assert_eq!(r.status(), StatusCode::OK, "{q}");
        let got: Value = r.json().await.unwrap();
        assert_eq!(got["plan_id"], plain["plan_id"], "{q}");
    }
    problem(
        post_with(&app, "/plan?acceptance_radius_m=1", None, &body).await,
        StatusCode::BAD_REQUEST,
    )
    .await;
    // A plan that does not succeed is not exported by default, and says so when asked.
    body["max_steps"] = json!(10);
    for format in ["qgc", "wpl"] {
        let v = problem(
            post_with(&app, &format!("/plan?format={format}"), None, &body).await,
            StatusCode::CONFLICT,
        )
        .await;
        assert!(v["detail"].as_str().unwrap().contains("truncated"), "{v}");
        let r = post_with(
            &app,
            &format!("/plan?format={format}&allow_unsuccessful=true"),
            None,
            &body,
        )
        .await;
        assert_eq!(r.status(), StatusCode::OK);
        let name = r.headers()["content-disposition"]
            .to_str()
            .unwrap()
            .to_string();
        assert!(name.contains("-uav0-fighter.truncated."), "{name}");
        let end = r.headers()["sead-mission-end"].to_str().unwrap();
        assert!(
            end.starts_with("rtl; ") && end.ends_with("; outcome=\"truncated at the step cap\""),
            "{end}"
        );
    }
}

/// A vehicle that flies straight at the next waypoint and turns for the one after as
/// soon as it is within the acceptance radius; its largest distance from the track.
fn follower_deviation_m(track: &[[f64; 2]], route: &[[f64; 2]]) -> f64 {
    let r_km = ACCEPTANCE_RADIUS_M / 1e3;
    let mut pos = route[0];
    let mut worst: f64 = 0.0;
    let dist_to_track = |p: [f64; 2]| {
        (0..track.len().saturating_sub(1))
            .map(|k| segment_distance(p, track[k], track[k + 1]))
            .fold(f64::INFINITY, f64::min)
            .min(((p[0] - track[0][0]).powi(2) + (p[1] - track[0][1]).powi(2)).sqrt())
    };
    for target in &route[1..] {
        loop {
            let (dx, dy) = (target[0] - pos[0], target[1] - pos[1]);
            let d = (dx * dx + dy * dy).sqrt();
            if d <= r_km {
                break;
            }
            // 10 m steps (the last one may end inside the radius).
            let step = d.min(0.01);
            pos = [pos[0] + dx / d * step, pos[1] + dy / d * step];
            worst = worst.max(dist_to_track(pos));
        }
    }
    worst * 1e3
}

#[test]
fn flying_the_waypoints_reproduces_the_track_within_the_stated_distance() {
    let mut worst_track: f64 = 0.0;
    let mut worst_flight: f64 = 0.0;
    for name in ["fighter-jammer", "fighter-decoy"] {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("models/{name}.onnx"));
        let policy = OnnxPolicy::load(ort_env(), &path, 1).unwrap();
        let sc = policy.scenario().clone();
        let controllers: [&dyn Controller; 2] = [&policy, &Scripted];
        for (set, controller) in eval_sets(&sc, 60, TRAINING_EVAL_SEED)
            .iter()
            .flat_map(|set| controllers.iter().map(move |c| (set, *c)))
        {
            for s in &set.situations {
                let mission = Mission::new(sc.clone(), s.clone()).unwrap();
                let plan = plan_mission(&mission, controller).unwrap();
                for uav in 0..plan.tracks.len() {
                    let track = &plan.tracks[uav];
                    let route: Vec<[f64; 2]> =
                        waypoints(&plan, uav).iter().map(|w| w.pos_km).collect();
                    // Every track point within the tolerance of the legs.
                    for p in track {
                        let d = (0..route.len().saturating_sub(1))
                            .map(|k| segment_distance(*p, route[k], route[k + 1]))
                            .fold(f64::INFINITY, f64::min);
                        if route.len() > 1 {
                            assert!(d <= ROUTE_TOLERANCE_KM + 1e-9, "{name}: {d} km");
                            worst_track = worst_track.max(d * 1e3);
                        }
                    }
                    if route.len() > 1 {
                        let dev = follower_deviation_m(track, &route);
                        assert!(dev <= ROUTE_FIDELITY_M, "{name} uav {uav}: {dev} m");
                        worst_flight = worst_flight.max(dev);
                    }
                }
            }
        }
    }
    eprintln!("worst track-to-legs {worst_track:.1} m, worst flight-to-track {worst_flight:.1} m");
}

#[tokio::test]
async fn simulate_writes_the_files_the_service_serves() {
    let app = spawn_app().await;
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sead-planner"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("SEAD_ORT_LIB", crate::helpers::ort_lib())
        .args([
            "simulate",
            "--scenario",
            "fighter-decoy",
            "--json",
            "--origin",
            "54.3,10.1",
            "--start-time",
            "2026-12-14T09:30:00Z",
            "--altitude",
            "1500,900",
            "--firmware",
            "ardupilot",
            "--qgc",
        ])
        .arg(dir.path())
        .arg("--wpl")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut body = nominal("fighter-decoy");
    body["origin"] = json!({"lat_deg": 54.3, "lon_deg": 10.1});
    body["start_time"] = json!("2026-12-14T09:30:00Z");
    body["altitude_m"] = json!([1500.0, 900.0]);
    let served: Value = app.post_plan(&body).await.json().await.unwrap();
    let cli: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(cli, served, "the JSON answer, with degrees and times");
    for (uav, role) in [(0, "fighter"), (1, "decoy")] {
        for (format, ext, query) in [
            ("qgc", "plan", "&firmware=ardupilot"),
            ("wpl", "waypoints", ""),
        ] {
            let r = post_with(
                &app,
                &format!("/plan?format={format}&uav={uav}{query}"),
                None,
                &body,
            )
            .await;
            let name = r.headers()["content-disposition"]
                .to_str()
                .unwrap()
                .to_string();
            let served = r.bytes().await.unwrap();
            let file = format!("uav{uav}-{role}.{ext}");
            assert!(name.ends_with(&format!("{file}\"")), "{name}");
            let written = std::fs::read_dir(dir.path())
                .unwrap()
                .map(|e| e.unwrap().path())
                .find(|p| p.to_string_lossy().ends_with(&file))
                .expect("the CLI wrote it");
            assert!(name.contains(&*written.file_name().unwrap().to_string_lossy()));
            let cli = std::fs::read(&written).unwrap();
            if format == "qgc" {
                let (a, b): (Value, Value) = (
                    serde_json::from_slice(&cli).unwrap(),
                    serde_json::from_slice(&served).unwrap(),
                );
                assert_eq!(a, b, "{file}");
            } else {
                assert_eq!(cli, served.to_vec(), "{file}");
            }
        }
    }
}

#[tokio::test]
async fn geojson_is_cut_at_the_antimeridian() {
    let app = spawn_app().await;
    let mut body = nominal("fighter-jammer");
    body["origin"] = json!({"lat_deg": 54.3, "lon_deg": 179.5});
    let geo: Value = answer(&app, "/plan?format=geojson", &body).await;
    let (mut cut_lines, mut cut_rings) = (0, 0);
    let no_jump = |part: &[Value]| {
        part.windows(2)
            .all(|w| (w[1][0].as_f64().unwrap() - w[0][0].as_f64().unwrap()).abs() <= 180.0)
            && part.iter().all(|p| p[0].as_f64().unwrap().abs() <= 180.0)
    };
    for f in geo["features"].as_array().unwrap() {
        let g = &f["geometry"];
        let c = g["coordinates"].as_array().unwrap();
        match g["type"].as_str().unwrap() {
            "LineString" => assert!(no_jump(c), "{}", f["properties"]),
            "MultiLineString" => {
                cut_lines += 1;
                assert!(c.len() >= 2);
                let vertices: usize = c.iter().map(|p| p.as_array().unwrap().len()).sum();
                assert_eq!(vertices, f["properties"]["t_s"].as_array().unwrap().len());
                for part in c {
                    assert!(no_jump(part.as_array().unwrap()));
                }
                // The parts meet on the antimeridian.
                for w in c.windows(2) {
                    let (end, start) = (w[0].as_array().unwrap().last().unwrap(), &w[1][0]);
                    assert_eq!(end[0].as_f64().unwrap().abs(), 180.0);
                    assert_eq!(end[0].as_f64().unwrap(), -start[0].as_f64().unwrap());
                    assert_eq!(end[1], start[1]);
                }
            }
            "Polygon" => assert!(no_jump(c[0].as_array().unwrap())),
            "MultiPolygon" => {
                cut_rings += 1;
                for poly in c {
                    let ring = poly[0].as_array().unwrap();
                    assert!(no_jump(ring));
                    assert_eq!(ring.first(), ring.last(), "closed");
                    let area: f64 = ring
                        .windows(2)
                        .map(|w| {
                            let (a, b) = (&w[0], &w[1]);
                            a[0].as_f64().unwrap() * b[1].as_f64().unwrap()
                                - b[0].as_f64().unwrap() * a[1].as_f64().unwrap()
                        })
                        .sum();
                    assert!(area > 0.0, "counter-clockwise");
                }
            }
            "Point" => {}
            t => panic!("{t}"),
        }
    }
    assert!(
        cut_lines > 0,
        "a track crosses the antimeridian at this origin"
    );
    assert!(cut_rings > 0, "a ring crosses it");
}
