//! Strike packages through the real server and the shipped `strike` model: a request
//! listing its units with roles and overrides, the answer naming every unit, re-planning
//! from a state read off the plan, the limits `GET /scenarios` states and the 422s past
//! them, and a 12v8 plan read by the real readers of every format it is served in.

use reqwest::StatusCode;
use serde_json::{json, Value};

use sead_planner::rng::Rng;
use sead_planner::sim::randomise::sample_situation;
use sead_planner::sim::{Package, Randomisation, Scenario};

use crate::api::{error_fields, post_with, problem, scenario_info, spawn_app};
use crate::ground::{answer, check_qgc_format, checked_items, expected_fence};
use crate::helpers::python;

/// A `POST /plan` body for a `wide` start of `package` on a `map_km` map drawn from
/// `seed` (the family's randomiser), every UAV with its role.
pub fn package_request(p: Package, map_km: f64, seed: u64) -> Value {
    let sc = Scenario::strike(p, map_km);
    let s = sample_situation(&sc, Randomisation::Wide, &mut Rng::seed_from_u64(seed));
    let uavs: Vec<Value> = (s.uavs.iter().zip(&sc.uavs))
        .map(|(q, u)| json!({"role": u.role.as_str(), "x_km": q[0], "y_km": q[1]}))
        .collect();
    let sams: Vec<Value> = (s.sams.iter())
        .map(|q| json!({"x_km": q[0], "y_km": q[1]}))
        .collect();
    let mut situation = json!({"uavs": uavs, "sams": sams});
    if map_km != 200.0 {
        situation["map_size_km"] = json!(map_km);
    }
    json!({"scenario": "strike", "situation": situation})
}

fn set(fighters: usize, jammers: usize, decoys: usize, sams: usize) -> Package {
    Package {
        fighters,
        jammers,
        decoys,
        sams,
    }
}

#[tokio::test]
async fn a_package_plans_with_every_unit_named_and_its_overrides_kept() {
    let app = spawn_app().await;
    let mut body = package_request(Package::DEFAULT, 200.0, 7);
    // A whole number written as a float is that number (JSON Schema's integers).
    body["situation"]["uavs"][0]["weapons"] = json!(2.0);
    body["situation"]["uavs"][1]["range_km"] = json!(32.0);
    body["situation"]["sams"][1]["range_km"] = json!(38.0);
    body["situation"]["sams"][1]["reengage_s"] = json!(48.0);
    let r = app.post_plan(&body).await;
    assert_eq!(r.status(), StatusCode::OK);
    let plan: Value = r.json().await.unwrap();
    let package = &plan["package"];
    assert_eq!(package["map_size_km"], 200.0);
    let names: Vec<&str> = (package["uavs"].as_array().unwrap().iter())
        .map(|u| u["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["fighter 0", "fighter 1", "jammer 2", "decoy 3"]);
    assert_eq!(package["uavs"][0]["weapons"], 2);
    assert_eq!(package["uavs"][1]["range_km"], 32.0);
    assert_eq!(package["uavs"][2]["range_km"], 50.0, "the family's default");
    assert_eq!(package["sams"][1]["range_km"], 38.0);
    assert_eq!(package["sams"][1]["reengage_s"], 48.0);
    assert_eq!(package["sams"][0]["reengage_s"], 40.0);
    // Every step commands every unit; every unit has its track and its waypoints.
    // (A lost unit is commanded no more.)
    let decisions = plan["decisions"].as_array().unwrap();
    assert_eq!(decisions[0]["commands"].as_array().unwrap().len(), 4);
    for d in decisions {
        let uavs: Vec<u64> = (d["commands"].as_array().unwrap().iter())
            .map(|c| c["uav"].as_u64().unwrap())
            .collect();
        assert!(uavs.windows(2).all(|w| w[0] < w[1]) && uavs.len() <= 4);
    }
    assert_eq!(plan["trajectory"].as_array().unwrap().len(), 4);
    assert_eq!(plan["waypoints"].as_array().unwrap().len(), 4);
    // The strikes are the answer's own sam_destroyed events, and name a fighter.
    let events = plan["events"].as_array().unwrap();
    let destroyed: Vec<(u64, u64)> = (events.iter())
        .filter(|e| e["kind"] == "sam_destroyed")
        .map(|e| (e["sam"].as_u64().unwrap(), e["uav"].as_u64().unwrap()))
        .collect();
    let strikes: Vec<(u64, u64)> = (package["strikes"].as_array().unwrap().iter())
        .map(|k| (k["sam"].as_u64().unwrap(), k["uav"].as_u64().unwrap()))
        .collect();
    assert_eq!(strikes, destroyed);
    for (sam, uav) in &destroyed {
        assert_eq!(package["uavs"][*uav as usize]["role"], "fighter");
        let label = (events.iter())
            .find(|e| e["kind"] == "sam_destroyed" && e["sam"] == *sam)
            .unwrap()["label"]
            .as_str()
            .unwrap();
        assert_eq!(label, format!("SAM {sam} destroyed by the fighter {uav}"));
    }
    // The same request, the same plan (the search's wall time aside).
    let mut again: Value = app.post_plan(&body).await.json().await.unwrap();
    let mut first = plan.clone();
    first["search"]["compute_ms"] = json!(0);
    again["search"]["compute_ms"] = json!(0);
    assert!(again == first, "the same request planned twice differs");
    // The picture names the units and lists the strikes.
    let svg = post_with(&app, "/plan/render", None, &body).await;
    assert_eq!(svg.status(), StatusCode::OK);
    let svg = svg.text().await.unwrap();
    resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default()).expect("the SVG parses");
    for text in [
        "fighter 0",
        "decoy 3",
        "SAM 1",
        "strikes (the allocation flown)",
    ] {
        assert!(svg.contains(text), "{text} in the picture");
    }
}

#[tokio::test]
async fn a_package_replans_from_a_state_read_off_its_plan() {
    let app = spawn_app().await;
    let mut body = package_request(Package::DEFAULT, 200.0, 11);
    body["situation"]["uavs"][0]["weapons"] = json!(2);
    body["situation"]["uavs"][1]["weapons"] = json!(1);
    let plan: Value = app.post_plan(&body).await.json().await.unwrap();
    let k = 20usize;
    let dt = plan["dt_s"].as_f64().unwrap();
    let at = |uav: usize| plan["trajectory"][uav]["points"][k].clone();
    let uavs: Vec<Value> = (0..4)
        .map(|i| {
            let p = at(i);
            let c = &plan["decisions"][k - 1]["commands"][i];
            let mut u = json!({
                "position": {"x_km": p["x_km"], "y_km": p["y_km"]},
                "heading_math_rad": c["heading_math_rad"],
                "speed_mps": c["speed_mps"],
                "role": body["situation"]["uavs"][i]["role"],
            });
            if let Some(w) = body["situation"]["uavs"][i].get("weapons") {
                u["weapons"] = w.clone();
            }
            u
        })
        .collect();
    let sams: Vec<Value> = (0..2)
        .map(|j| json!({"position": body["situation"]["sams"][j]}))
        .collect();
    let state = json!({"t_s": k as f64 * dt, "uavs": uavs, "sams": sams});
    let replan = json!({"scenario": "strike", "state": state});
    let r = app.post_plan(&replan).await;
    assert_eq!(r.status(), StatusCode::OK);
    let rest: Value = r.json().await.unwrap();
    assert_eq!(rest["start_t_s"], k as f64 * dt);
    assert_eq!(rest["package"]["uavs"][1]["weapons"], 1);
    // Weapons left fewer than the live SAMs: the mission has failed, nothing to plan.
    let mut out = replan.clone();
    out["state"]["uavs"][0]["weapons"] = json!(0);
    out["state"]["uavs"][1]["weapons"] = json!(1);
    let v = problem(app.post_plan(&out).await, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_eq!(error_fields(&v), ["state.uavs"]);
    assert!(v["errors"][0]["message"]
        .as_str()
        .unwrap()
        .contains("fewer than the 2 live SAMs"));
}

#[tokio::test]
async fn the_limits_are_stated_and_a_request_past_one_is_told_which() {
    let app = spawn_app().await;
    let list: Value = app.get("/scenarios").await.json().await.unwrap();
    let strike = scenario_info(&list, "strike");
    assert_eq!(strike["family"], "strike");
    let limits = &strike["limits"];
    assert_eq!(
        (limits["fighters"].as_u64(), limits["jammers"].as_u64()),
        (Some(10), Some(4))
    );
    assert_eq!(
        (limits["decoys"].as_u64(), limits["sams"].as_u64()),
        (Some(8), Some(10))
    );
    assert_eq!(scenario_info(&list, "fighter-jammer")["family"], "paper");
    assert!(scenario_info(&list, "fighter-jammer")
        .get("limits")
        .is_none());
    // One past each limit, each named with the limit.
    for (p, field, what) in [
        (set(11, 0, 0, 2), "situation.uavs", "11 fighters"),
        (set(2, 5, 0, 2), "situation.uavs", "5 jammers"),
        (set(2, 0, 9, 2), "situation.uavs", "9 decoys"),
    ] {
        let body = json!({"scenario": "strike", "situation": {
            "uavs": (0..p.uavs()).map(|i| {
                let role = if i < p.fighters { "fighter" } else if i < p.fighters + p.jammers { "jammer" } else { "decoy" };
                json!({"role": role, "x_km": 10.0 + i as f64, "y_km": 10.0})
            }).collect::<Vec<_>>(),
            "sams": [{"x_km": 150.0, "y_km": 50.0}, {"x_km": 150.0, "y_km": 150.0}]}});
        let v = problem(app.post_plan(&body).await, StatusCode::UNPROCESSABLE_ENTITY).await;
        assert_eq!(error_fields(&v), [field], "{v}");
        let m = v["errors"][0]["message"].as_str().unwrap();
        assert!(m.starts_with(what) && m.contains("GET /scenarios"), "{m}");
    }
    let mut body = package_request(Package::DEFAULT, 200.0, 3);
    body["situation"]["sams"] = json!((0..11)
        .map(|j| json!({"x_km": 120.0 + 5.0 * (j % 3) as f64, "y_km": 10.0 + 17.0 * j as f64}))
        .collect::<Vec<_>>());
    let v = problem(app.post_plan(&body).await, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_eq!(error_fields(&v), ["situation.sams"]);
    assert!(v["errors"][0]["message"]
        .as_str()
        .unwrap()
        .contains("1 to 10 SAMs"));
}

#[tokio::test]
async fn a_12v8_plan_reads_in_every_real_reader() {
    let app = spawn_app().await;
    let mut body = package_request(set(6, 2, 4, 8), 200.0, 2612);
    body["origin"] = json!({"lat_deg": 54.3, "lon_deg": 10.1});
    // One altitude per UAV of the package (not of the model's nominal 4v2).
    body["altitude_m"] = json!((0..12).map(|i| 900.0 + 10.0 * i as f64).collect::<Vec<_>>());
    let plan: Value = answer(&app, "/plan", &body).await;
    assert_eq!(plan["package"]["uavs"].as_array().unwrap().len(), 12);
    for (i, route) in plan["waypoints"].as_array().unwrap().iter().enumerate() {
        assert_eq!(route["altitude_m"], 900.0 + 10.0 * i as f64);
    }
    // The files of a plan that fails are served on request, named so: the readers
    // are checked either way.
    let anyway = if plan["outcome"]["status"] == "success" {
        ""
    } else {
        "&allow_unsuccessful=true"
    };
    let dir = std::env::temp_dir().join(format!("sead-package-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // GeoJSON, through shapely.
    let geo: Value = answer(&app, "/plan?format=geojson", &body).await;
    let (gp, pp) = (dir.join("plan.geojson"), dir.join("plan.json"));
    std::fs::write(&gp, geo.to_string()).unwrap();
    std::fs::write(&pp, plan.to_string()).unwrap();
    let out = std::process::Command::new(python())
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/tools/check_geojson.py"
        ))
        .args([&gp, &pp])
        .output()
        .expect("python with shapely (scripts/setup-python.sh)");
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // A QGroundControl plan and a MAVLink waypoint list per UAV: QGC's rules here,
    // pymavlink and MAVSDK's importer in one Python run.
    let mut expectations = Vec::new();
    for uav in 0..12 {
        let route = &plan["waypoints"][uav];
        let path = format!("/plan?format=qgc&uav={uav}&firmware=ardupilot{anyway}");
        let doc: Value = answer(&app, &path, &body).await;
        check_qgc_format(&doc, route, false);
        let fence = expected_fence(&geo, &doc);
        let path = format!("/plan?format=wpl&uav={uav}{anyway}");
        let wpl = post_with(&app, &path, None, &body).await;
        assert_eq!(wpl.status(), StatusCode::OK);
        let (wp, qp) = (
            dir.join(format!("{uav}.waypoints")),
            dir.join(format!("{uav}.plan")),
        );
        std::fs::write(&wp, wpl.bytes().await.unwrap()).unwrap();
        std::fs::write(&qp, doc.to_string()).unwrap();
        let w0 = &route["waypoints"][0];
        expectations.push(json!({
            "wpl": wp, "qgc": qp,
            "home": [w0["lat_deg"], w0["lon_deg"]],
            "items": checked_items(&doc, route, false),
            "fence": fence,
        }));
    }
    let exp = dir.join("expected.json");
    std::fs::write(&exp, Value::from(expectations).to_string()).unwrap();
    let out = std::process::Command::new(python())
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/tools/check_ground_files.py"
        ))
        .arg(&exp)
        .output()
        .expect("python with pymavlink and mavsdk (scripts/setup-python.sh)");
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // The picture, as SVG and PNG.
    let svg = post_with(&app, "/plan/render", None, &body)
        .await
        .text()
        .await
        .unwrap();
    resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default()).expect("the SVG parses");
    assert_eq!(svg.matches(r#"class="track""#).count(), 12);
    let png = post_with(&app, "/plan/render", Some("image/png"), &body).await;
    assert_eq!(png.status(), StatusCode::OK);
    let bytes = png.bytes().await.unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    std::fs::remove_dir_all(&dir).ok();
}
