//! The paper's four scenarios *answer* exactly as they did before the `strike` family
//! (issue 26) changed the request, the answer and the engine: 140 seeded requests —
//! starts around the nominal one; `auto`, `none` and `best` search; a clearance; a step
//! cap; sampled plans; omitted parts; an uncertainty estimate; bad ones that get a 422 —
//! are posted to the real server with the shipped models, and each answer's SHA-256
//! (JSON with the search's wall time zeroed, GeoJSON, the QGroundControl file) is
//! compared with the digest the server of the build before that change (eb7e44a) gave
//! (`tests/fixtures/paper-answers.json`).
//!
//! The fixture is written by pointing this test at that build's server:
//! `SEAD_ANSWERS_URL=http://127.0.0.1:PORT SEAD_ANSWERS_WRITE=1 cargo test --test it
//! unchanged_answers` (see the commit that wrote it); regenerate only on purpose.

use std::collections::BTreeMap;

use serde_json::{json, Value};
use sha2::{Digest, Sha256};

use sead_planner::rng::Rng;

use crate::api::spawn_app;

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/paper-answers.json"
);

const SCENARIOS: [&str; 4] = [
    "fighter-jammer",
    "fighter-decoy",
    "fighter-jammer-fixed-wing",
    "fighter-decoy-fixed-wing",
];

/// The requests: (name, path, body), the same on every run.
fn requests() -> Vec<(String, &'static str, Value)> {
    let mut out = Vec::new();
    for (s, scenario) in SCENARIOS.iter().enumerate() {
        let mut rng = Rng::seed_from_u64(2612 + s as u64);
        let mut jitter = |x: f64| ((x + rng.range(-5.0, 5.0)) * 100.0).round() / 100.0;
        for k in 0..35 {
            let situation = json!({
                "uavs": [{"x_km": jitter(40.0), "y_km": jitter(40.0)},
                         {"x_km": jitter(30.0), "y_km": jitter(30.0)}],
                "sams": [{"x_km": jitter(80.0), "y_km": jitter(80.0)}]
            });
            let mut body = json!({"scenario": scenario, "situation": situation});
            let mut path = "/plan";
            match k % 7 {
                0 => {}
                1 => body["search"] = json!({"mode": "none"}),
                2 => {
                    body["search"] =
                        json!({"mode": "best", "candidates": 8, "iterations": 2, "seed": k})
                }
                3 => body["clearance_km"] = json!(1.5),
                4 => {
                    body["deterministic"] = json!(false);
                    body["seed"] = json!(k);
                }
                5 => {
                    body["origin"] = json!({"lat_deg": 54.3, "lon_deg": 10.1});
                    path = if k % 2 == 0 {
                        "/plan?format=geojson"
                    } else {
                        "/plan?format=qgc&uav=0&firmware=px4&allow_unsuccessful=true"
                    };
                }
                _ => {
                    body["max_steps"] = json!(30);
                    body["omit"] = json!(["trajectory"]);
                    body["uncertainty"] =
                        json!({"sam_pos_std_km": 2.0, "uav_pos_std_km": 0.5, "samples": 8});
                }
            }
            // Every fifth a bad one: a UAV inside the SAM's range.
            if k % 5 == 4 {
                body["situation"]["uavs"][0] = body["situation"]["sams"][0].clone();
            }
            out.push((format!("{scenario}/{k:02}"), path, body));
        }
    }
    out
}

/// An answer's digest: its status and the SHA-256 of its body (a JSON plan with the search's wall time,
/// the one part that is not the plan, zeroed).
fn digest(status: u16, body: &[u8]) -> String {
    let mut bytes = body.to_vec();
    if let Ok(mut v) = serde_json::from_slice::<Value>(body) {
        if v["search"]["compute_ms"].is_number() {
            v["search"]["compute_ms"] = json!(0);
            bytes = serde_json::to_vec(&v).unwrap();
        }
    }
    format!("{status} {:x}", Sha256::digest(&bytes))
}

#[tokio::test]
async fn the_paper_scenarios_answer_as_before_the_strike_family() {
    let external = std::env::var("SEAD_ANSWERS_URL").ok();
    let app = match external {
        Some(_) => None,
        None => Some(spawn_app().await),
    };
    let base = external.unwrap_or_else(|| app.as_ref().unwrap().base.clone());
    let client = reqwest::Client::new();
    let mut got = BTreeMap::new();
    for (name, path, body) in requests() {
        let r = client
            .post(format!("{base}{path}"))
            .json(&body)
            .send()
            .await
            .unwrap();
        let status = r.status().as_u16();
        got.insert(name, digest(status, &r.bytes().await.unwrap()));
    }
    if std::env::var_os("SEAD_ANSWERS_WRITE").is_some() {
        std::fs::write(FIXTURE, serde_json::to_string_pretty(&got).unwrap() + "\n").unwrap();
        return;
    }
    let want: BTreeMap<String, String> =
        serde_json::from_str(&std::fs::read_to_string(FIXTURE).unwrap()).unwrap();
    assert_eq!(want.len(), got.len());
    let differ: Vec<&String> = want.keys().filter(|k| want[*k] != got[*k]).collect();
    assert!(differ.is_empty(), "answers that changed: {differ:?}");
}
