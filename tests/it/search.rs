//! Planning by search: the batched engine, the search and the robustness estimates,
//! in the library and over HTTP.

use reqwest::StatusCode;
use sead_planner::evaluation::{eval_sets, TRAINING_EVAL_SEED};
use sead_planner::planner::robust::{estimate, Uncertainty};
use sead_planner::planner::search::{plan_with_search, Prior, SearchMode, SearchOptions};
use sead_planner::planner::{plan_mission, Cancel, Controller, PlanError, Scripted};
use sead_planner::planner::{run_lockstep, Horizon};
use sead_planner::policy::OnnxPolicy;
use sead_planner::rng::Rng;
use sead_planner::sim::{Env, Mission, Scenario, Situation};
use serde_json::{json, Value};

use crate::api::{nominal, problem, spawn_app};
use crate::helpers::ort_env;

fn shipped(name: &str) -> OnnxPolicy {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("models/{name}.onnx"));
    OnnxPolicy::load(ort_env(), &path, 1).unwrap()
}

#[test]
fn a_row_s_actions_do_not_depend_on_the_batch_around_it() {
    // The search flies candidates at batch K and replays the winner at batch 1: the
    // replay is the candidate only if ONNX Runtime gives a row the same actions in any
    // batch.
    let policy = shipped("fighter-jammer");
    let d = policy.meta().obs_dim;
    let mut rng = Rng::seed_from_u64(7);
    let rows: Vec<f32> = (0..256 * d)
        .map(|_| rng.range(-50.0, 100.0) as f32)
        .collect();
    let (all, _) = policy.infer(&rows).unwrap();
    let a = policy.meta().act_dim;
    for batch in [1usize, 2, 7, 16, 64, 256] {
        for start in (0..256).step_by(batch).take(4) {
            let end = (start + batch).min(256);
            let (part, _) = policy.infer(&rows[start * d..end * d]).unwrap();
            assert_eq!(
                part,
                all[start * a..end * a],
                "rows {start}..{end} at batch {batch}"
            );
        }
    }
}

#[test]
fn lockstep_rollouts_equal_rollouts_one_by_one() {
    let policy = shipped("fighter-decoy");
    let sc = policy.scenario().clone();
    let sets = eval_sets(&sc, 24, TRAINING_EVAL_SEED);
    let missions: Vec<Mission> = sets[1]
        .situations
        .iter()
        .map(|s| Mission::new(sc.clone(), s.clone()).unwrap())
        .collect();
    let starts = missions
        .iter()
        .map(|m| {
            let (env, obs, _) = Env::start(m);
            (env, obs)
        })
        .collect();
    let batched = run_lockstep(
        starts,
        &policy,
        &mut |_, _, _| {},
        Horizon::Episode,
        &Cancel::new(),
    )
    .unwrap();
    for (m, s) in missions.iter().zip(&batched) {
        let alone = plan_mission(m, &policy).unwrap();
        assert_eq!(s.outcome.as_ref(), Some(&alone.outcome));
        assert_eq!(s.steps, alone.steps);
    }
}

/// The scripted tactic flying every heading 70° off: it fails from the nominal start,
/// and a search around it has to learn the correction.
struct Clumsy;

impl Controller for Clumsy {
    fn act(&self, env: &Env, obs: &[f32]) -> Result<Vec<f32>, PlanError> {
        let mut a = Scripted.act(env, obs)?;
        for h in a.iter_mut().step_by(2) {
            *h = ((*h + 70.0 / 180.0) + 1.0).rem_euclid(2.0) - 1.0;
        }
        Ok(a)
    }
}

#[test]
fn auto_search_rescues_a_start_the_deterministic_rollout_fails() {
    let sc = Scenario::fighter_jammer();
    let mission = Mission::new(sc.clone(), Situation::nominal(&sc)).unwrap();
    let det = plan_mission(&mission, &Clumsy).unwrap();
    assert!(
        !det.outcome.is_success(),
        "the clumsy tactic fails: {:?}",
        det.outcome
    );
    let opts = SearchOptions {
        temperature: 1.0,
        ..SearchOptions::default()
    };
    let std = [-1.0f32];
    let s = plan_with_search(&mission, &Clumsy, Some(&std), &opts, &Cancel::new()).unwrap();
    assert!(s.report.searched);
    assert!(
        s.plan.outcome.is_success(),
        "{:?} after {:?}",
        s.plan.outcome,
        s.report
    );
    assert_eq!(s.report.deterministic.0, det.outcome);
    assert!(s.report.winner.is_some());
    // The budget: whole iterations of the asked candidates, no more than asked.
    assert!(s.report.iterations <= opts.iterations);
    assert_eq!(s.report.candidates, s.report.iterations * opts.candidates);
    // And it is the simulator's own plan: flying its actions again gives it.
    let replay = plan_mission(
        &mission,
        &sead_planner::planner::Replay(s.plan.actions.clone()),
    )
    .unwrap();
    assert_eq!(replay.outcome, s.plan.outcome);
    assert_eq!(replay.tracks, s.plan.tracks);
    // Deterministic.
    let again = plan_with_search(&mission, &Clumsy, Some(&std), &opts, &Cancel::new()).unwrap();
    assert_eq!(again.plan, s.plan);
    assert_eq!(again.report.winner, s.report.winner);
}

#[test]
fn the_shipped_models_failures_are_rescued_by_auto_search() {
    // The deterministic rollouts that fail on the trainer's evaluation starts (not the
    // held-out ones) succeed with the default search. The shipped networks fail well
    // under 1 % of `wide` starts, so the first three failures among 2000 are taken.
    for name in ["fighter-jammer", "fighter-decoy"] {
        let policy = shipped(name);
        let sc = policy.scenario().clone();
        let log_std = policy.meta().log_std.clone();
        let mut failures = 0;
        for s in &eval_sets(&sc, 2000, TRAINING_EVAL_SEED)[1].situations {
            if failures == 3 {
                break;
            }
            let m = Mission::new(sc.clone(), s.clone()).unwrap();
            let searched = plan_with_search(
                &m,
                &policy,
                log_std.as_deref(),
                &SearchOptions::default(),
                &Cancel::new(),
            )
            .unwrap();
            if !searched.report.deterministic.0.is_success() {
                failures += 1;
                assert!(
                    searched.plan.outcome.is_success(),
                    "{name} from {s:?}: {:?}",
                    searched.report
                );
            } else {
                assert!(!searched.report.searched, "auto does not search a success");
            }
        }
        assert!(
            failures > 0,
            "{name}: no failing start to rescue among 2000"
        );
    }
}

#[test]
fn best_mode_is_never_slower_than_the_deterministic_plan() {
    let policy = shipped("fighter-jammer");
    let sc = policy.scenario().clone();
    let m = Mission::new(sc.clone(), Situation::nominal(&sc)).unwrap();
    let opts = SearchOptions {
        mode: SearchMode::Best,
        candidates: 32,
        iterations: 3,
        ..SearchOptions::default()
    };
    let s = plan_with_search(
        &m,
        &policy,
        policy.meta().log_std.as_deref(),
        &opts,
        &Cancel::new(),
    )
    .unwrap();
    assert!(s.plan.outcome.is_success());
    assert!(s.plan.steps <= s.report.deterministic.1);
    assert!(s.report.searched);
    // The search-only baseline runs too (no policy in it).
    let none = SearchOptions {
        prior: Prior::None,
        ..opts
    };
    let b = plan_with_search(&m, &policy, None, &none, &Cancel::new()).unwrap();
    assert!(b.report.searched);
}

#[test]
fn with_zero_uncertainty_the_probability_is_the_outcome() {
    let policy = shipped("fighter-decoy");
    let sc = policy.scenario().clone();
    let zero = Uncertainty {
        sam_pos_std_km: 0.0,
        uav_pos_std_km: 0.0,
        samples: 16,
        seed: 3,
    };
    for (sit, want) in [
        (Situation::nominal(&sc), 1.0),
        (
            Situation {
                uavs: vec![[40.0, 40.0], [1.0, 1.0]],
                sams: vec![[62.0, 62.0]],
            },
            -1.0,
        ),
    ] {
        let m = Mission::new(sc.clone(), sit).unwrap();
        let plan = plan_mission(&m, &policy).unwrap();
        let r = estimate(&m, &plan, &policy, &zero, &Cancel::new()).unwrap();
        let p = if plan.outcome.is_success() { 1.0 } else { 0.0 };
        if want >= 0.0 {
            assert_eq!(p, want);
        }
        assert_eq!(r.open_loop.p, p, "{:?}", plan.outcome);
        assert_eq!(r.closed_loop.p, p);
        assert_eq!(r.open_loop.samples, 16);
    }
    // With uncertainty, a probability in [0, 1] inside its interval.
    let m = Mission::new(sc.clone(), Situation::nominal(&sc)).unwrap();
    let plan = plan_mission(&m, &policy).unwrap();
    let u = Uncertainty {
        sam_pos_std_km: 3.0,
        uav_pos_std_km: 1.0,
        samples: 64,
        seed: 3,
    };
    let r = estimate(&m, &plan, &policy, &u, &Cancel::new()).unwrap();
    for e in [r.open_loop, r.closed_loop] {
        assert!(e.ci95.0 <= e.p && e.p <= e.ci95.1, "{e:?}");
    }
}

fn without_timing(mut v: Value) -> Value {
    v["search"]["compute_ms"] = json!(0);
    v
}

#[tokio::test]
async fn every_mode_is_deterministic_over_http() {
    let app = spawn_app().await;
    for mode in ["none", "auto", "best"] {
        let mut body = nominal("fighter-jammer");
        body["search"] = json!({"mode": mode, "candidates": 16, "iterations": 2, "seed": 5});
        body["uncertainty"] = json!({"sam_pos_std_km": 2.0, "uav_pos_std_km": 0.5, "samples": 16});
        let a: Value = app.post_plan(&body).await.json().await.unwrap();
        let b: Value = app.post_plan(&body).await.json().await.unwrap();
        assert_eq!(without_timing(a.clone()), without_timing(b), "{mode}");
        assert_eq!(a["search"]["mode"], mode);
        assert_eq!(a["search"]["searched"], mode == "best");
        let ol = &a["robustness"]["open_loop"];
        assert!(ol["success_probability"].as_f64().unwrap() >= ol["ci95_low"].as_f64().unwrap());
        if mode == "best" {
            assert!(a["search"]["candidates"].as_u64().unwrap() <= 32);
            assert!(
                a["steps"].as_u64().unwrap()
                    <= a["search"]["deterministic_steps"].as_u64().unwrap()
            );
        }
    }
    // No options: auto, and the nominal start needs no search.
    let plain: Value = app
        .post_plan(&nominal("fighter-decoy"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(plain["search"]["mode"], "auto");
    assert_eq!(plain["search"]["searched"], false);
    assert_eq!(plain["search"]["compute_ms"], 0.0);
    assert!(plain.get("robustness").is_none());
}

#[tokio::test]
async fn bad_search_options_are_422_naming_the_field() {
    let app = spawn_app().await;
    for (search, uncertainty, field) in [
        (json!({"candidates": 0}), Value::Null, "search.candidates"),
        (
            json!({"candidates": 100000}),
            Value::Null,
            "search.candidates",
        ),
        (json!({"iterations": 0}), Value::Null, "search.iterations"),
        (json!({"iterations": 33}), Value::Null, "search.iterations"),
        (
            json!({"temperature": 0.0}),
            Value::Null,
            "search.temperature",
        ),
        (
            json!({"temperature": 25.0}),
            Value::Null,
            "search.temperature",
        ),
        (json!({"seed": 1u64 << 63}), Value::Null, "search.seed"),
        (
            Value::Null,
            json!({"sam_pos_std_km": -1.0, "uav_pos_std_km": 0.0}),
            "uncertainty.sam_pos_std_km",
        ),
        (
            Value::Null,
            json!({"sam_pos_std_km": 1.0, "uav_pos_std_km": 30.0}),
            "uncertainty.uav_pos_std_km",
        ),
        (
            Value::Null,
            json!({"sam_pos_std_km": 1.0, "uav_pos_std_km": 1.0, "samples": 0}),
            "uncertainty.samples",
        ),
        (
            Value::Null,
            json!({"sam_pos_std_km": 1.0, "uav_pos_std_km": 1.0, "samples": 5000}),
            "uncertainty.samples",
        ),
    ] {
        let mut body = nominal("fighter-jammer");
        if !search.is_null() {
            body["search"] = search.clone();
        }
        if !uncertainty.is_null() {
            body["uncertainty"] = uncertainty.clone();
        }
        let v = problem(app.post_plan(&body).await, StatusCode::UNPROCESSABLE_ENTITY).await;
        assert_eq!(
            crate::api::error_fields(&v),
            [field],
            "{search} {uncertainty}"
        );
    }
    let mut sampled = nominal("fighter-jammer");
    sampled["deterministic"] = json!(false);
    sampled["search"] = json!({"mode": "best"});
    let v = problem(
        app.post_plan(&sampled).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_eq!(crate::api::error_fields(&v), ["search.mode"]);
    let mut unknown = nominal("fighter-jammer");
    unknown["search"] = json!({"mode": "fastest"});
    problem(
        app.post_plan(&unknown).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
}

/// The open-loop estimate flies each sample on along its last leg after the decisions,
/// as a vehicle does at the end of a mission without an end item: a SAM displaced a
/// little further than believed is still reached (cut at the plan's last step, about
/// half the samples of this start failed; flown on, most succeed), and no sample with
/// the true positions fails.
#[tokio::test]
async fn the_open_loop_estimate_flies_on_after_the_decisions() {
    let app = spawn_app().await;
    let mut body = nominal("fighter-jammer");
    body["uncertainty"] = json!({"sam_pos_std_km": 2.0, "uav_pos_std_km": 0.5, "samples": 64});
    let a: Value = app.post_plan(&body).await.json().await.unwrap();
    let p = a["robustness"]["open_loop"]["success_probability"]
        .as_f64()
        .unwrap();
    assert!(p > 0.6, "open-loop success {p}");
    body["uncertainty"] = json!({"sam_pos_std_km": 0.0, "uav_pos_std_km": 0.0, "samples": 8});
    let exact: Value = app.post_plan(&body).await.json().await.unwrap();
    assert_eq!(exact["robustness"]["open_loop"]["success_probability"], 1.0);
}

#[tokio::test]
async fn a_clearance_is_kept_by_the_plan_or_named_as_its_failure() {
    let app = spawn_app().await;
    // Out of [0, 10] km: 422 naming the field.
    for c in [-0.5, 10.5] {
        let mut body = nominal("fighter-jammer");
        body["clearance_km"] = json!(c);
        let r = app.post_plan(&body).await;
        let p = problem(r, StatusCode::UNPROCESSABLE_ENTITY).await;
        assert!(p.to_string().contains("clearance_km"), "{p}");
    }
    // A clearance of 0 is no clearance: the same plan, the same id.
    let plain: Value = app
        .post_plan(&nominal("fighter-jammer"))
        .await
        .json()
        .await
        .unwrap();
    let mut body = nominal("fighter-jammer");
    body["clearance_km"] = json!(0.0);
    let zero: Value = app.post_plan(&body).await.json().await.unwrap();
    assert_eq!(without_timing(plain.clone()), without_timing(zero));
    // With a clearance, a success keeps it from the SAM's current range at every step
    // (25 km while the jammer is within its 50 km, else 40 km); the deterministic plan,
    // which does not, is searched past.
    let scenarios: Value = app.get("/scenarios").await.json().await.unwrap();
    let sc = crate::api::scenario_info(&scenarios, "fighter-jammer");
    let sam = &sc["sams"][0];
    let (range, jammed) = (
        sam["range_km"].as_f64().unwrap(),
        sam["jammed_range_km"].as_f64().unwrap(),
    );
    let jam = sc["uavs"][1]["range_km"].as_f64().unwrap();
    let margin = |plan: &Value| {
        let track = |u: usize| plan["trajectory"][u]["points"].as_array().unwrap().clone();
        let (f, j) = (track(0), track(1));
        let d = |p: &Value| {
            (p["x_km"].as_f64().unwrap() - 80.0).hypot(p["y_km"].as_f64().unwrap() - 80.0)
        };
        f.iter()
            .zip(&j)
            .map(|(f, j)| {
                let r = if d(j) <= jam { jammed } else { range };
                (d(f) - r).min(d(j) - r)
            })
            .fold(f64::INFINITY, f64::min)
    };
    // A start where the fighter waits for its jammer near the ring (the jammer 106 km
    // out): ask half a km more than the deterministic plan keeps there (and less than
    // the 5 km the strike from 30 km of the jammed 25 km range allows).
    let mut body = nominal("fighter-jammer");
    body["situation"]["uavs"] = json!([{"x_km": 35.0, "y_km": 75.0}, {"x_km": 5.0, "y_km": 5.0}]);
    let waiting: Value = app.post_plan(&body).await.json().await.unwrap();
    assert_eq!(waiting["search"]["searched"], false);
    let c = margin(&waiting) + 0.5;
    assert!(
        c < 4.5,
        "the deterministic plan keeps {} km",
        margin(&waiting)
    );
    body["clearance_km"] = json!(c);
    let kept: Value = app.post_plan(&body).await.json().await.unwrap();
    assert_eq!(kept["outcome"]["status"], "success", "{}", kept["outcome"]);
    assert!(margin(&kept) >= c, "{} < {c}", margin(&kept));
    assert_eq!(kept["search"]["searched"], true);
    // Without a search, a plan that comes closer fails, naming the UAV and the SAM.
    let mut body = nominal("fighter-jammer");
    body["clearance_km"] = json!(10.0);
    body["search"] = json!({"mode": "none"});
    let close: Value = app.post_plan(&body).await.json().await.unwrap();
    assert_eq!(
        close["outcome"]["reason"], "too_close",
        "{}",
        close["outcome"]
    );
    assert!(close["outcome"]["uav"] == 0 || close["outcome"]["uav"] == 1);
    assert_eq!(close["outcome"]["by_sam"], 0);
    assert_eq!(close["outcome"]["caption"], "failure: too close");
    // A start already inside the buffer can keep no clearance: 422, saying where.
    let mut body = nominal("fighter-jammer");
    body["situation"]["uavs"][0] = json!({"x_km": 80.0 - 45.0, "y_km": 80.0});
    body["clearance_km"] = json!(6.0);
    let p = problem(app.post_plan(&body).await, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_eq!(p["errors"][0]["field"], "clearance_km", "{p}");
    assert!(
        p["errors"][0]["message"].as_str().unwrap().starts_with(
            "uavs[0] is 45.00 km from sams[0] at the start, inside its 40 km range and the 6 km clearance"
        ),
        "{p}"
    );
}
