//! Batching across requests: plans stepped together on the engine are the plans each
//! request gets alone, whole answers compared; a request that times out leaves the
//! batch without stalling the others.

use std::sync::atomic::Ordering;

use reqwest::StatusCode;
use sead_planner::evaluation::{eval_sets, TRAINING_EVAL_SEED};
use sead_planner::sim::Scenario;
use serde_json::{json, Value};

use crate::api::{models_dir, problem, spawn_app_with};

/// Requests of many kinds: plain plans, searches, uncertainty, sampled plans.
fn requests() -> Vec<Value> {
    let mut out = Vec::new();
    for sc in [Scenario::fighter_jammer(), Scenario::fighter_decoy()] {
        for (k, s) in eval_sets(&sc, 12, TRAINING_EVAL_SEED)[1]
            .situations
            .iter()
            .enumerate()
        {
            let pos = |p: &[f64; 2]| json!({"x_km": p[0], "y_km": p[1]});
            let mut body = json!({"scenario": sc.name, "situation": {
                "uavs": s.uavs.iter().map(pos).collect::<Vec<_>>(),
                "sams": s.sams.iter().map(pos).collect::<Vec<_>>()}});
            match k % 4 {
                1 => body["search"] = json!({"mode": "best", "candidates": 16, "iterations": 2}),
                2 => {
                    body["uncertainty"] =
                        json!({"sam_pos_std_km": 1.0, "uav_pos_std_km": 0.5, "samples": 8})
                }
                3 => {
                    body["deterministic"] = json!(false);
                    body["seed"] = json!(k);
                }
                _ => {}
            }
            out.push(body);
        }
    }
    out
}

fn without_timing(mut v: Value) -> Value {
    v["search"]["compute_ms"] = json!(0);
    v
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plans_batched_together_equal_plans_alone() {
    // One engine thread: every request in flight shares its steps.
    let app = spawn_app_with(|c| c.workers = 1).await;
    let bodies = requests();
    let mut tasks = Vec::new();
    for b in bodies.clone() {
        let (client, url) = (app.client.clone(), format!("{}/plan", app.base));
        tasks.push(tokio::spawn(async move {
            let r = client.post(url).json(&b).send().await.unwrap();
            assert_eq!(r.status(), StatusCode::OK);
            r.json::<Value>().await.unwrap()
        }));
    }
    let mut together = Vec::new();
    for t in tasks {
        together.push(t.await.unwrap());
    }
    assert!(
        app.state.stats.largest_batch.load(Ordering::Relaxed) > 1,
        "the requests were batched"
    );
    for (b, t) in bodies.iter().zip(together) {
        let alone: Value = app.post_plan(b).await.json().await.unwrap();
        assert_eq!(without_timing(t), without_timing(alone), "{b}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_request_that_times_out_leaves_the_batch_without_stalling_it() {
    let dir = tempfile::tempdir().unwrap();
    let model = crate::hardening::loiter_model(dir.path());
    let app = spawn_app_with(|c| {
        c.models = vec![models_dir(), model.clone()];
        c.workers = 1;
        c.request_timeout_s = 0.5;
        c.max_steps = 5000;
    })
    .await;
    // A long rollout (4,000 steps of the loitering model, far past the timeout) and
    // ordinary plans beside it on the one engine thread.
    let mut slow = crate::api::nominal("fighter-decoy");
    slow["model"] = json!("loiter");
    slow["max_steps"] = json!(5000);
    slow["search"] = json!({"mode": "best", "candidates": 256, "iterations": 32});
    let slow_task = {
        let (client, url) = (app.client.clone(), format!("{}/plan", app.base));
        tokio::spawn(async move { client.post(url).json(&slow).send().await.unwrap() })
    };
    tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    for b in requests().into_iter().take(8) {
        let r = app.post_plan(&b).await;
        assert_eq!(r.status(), StatusCode::OK, "{b}");
    }
    problem(slow_task.await.unwrap(), StatusCode::REQUEST_TIMEOUT).await;
    for _ in 0..500 {
        if app.state.stats.plans_cancelled.load(Ordering::Relaxed) > 0 {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(10)).await;
    }
    assert_eq!(app.state.stats.plans_cancelled.load(Ordering::Relaxed), 1);
}
