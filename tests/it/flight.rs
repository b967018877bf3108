//! Issue 14: fixed-wing flight limits (the `turn` action frame, layout `v3`) and
//! re-planning from a mission under way. The limits are checked here by an
//! independent reading of the decisions, not by the engine's own mapping.

use std::f64::consts::PI;

use proptest::prelude::*;
use sead_planner::planner::search::{plan_with_search, SearchMode, SearchOptions};
use sead_planner::planner::{plan, plan_mission, Cancel, Controller, Plan, Replay, Scripted};
use sead_planner::policy::{ActorCritic, NetShape};
use sead_planner::rng::Rng;
use sead_planner::sim::randomise::sample_situation;
use sead_planner::sim::scenario::G_MPS2;
use sead_planner::sim::situation::Underway;
use sead_planner::sim::{Env, Mission, Outcome, Randomisation, Scenario, Situation, State};

use crate::helpers::ort_env;
use serde_json::{json, Value};

fn fixed_wing() -> [Scenario; 2] {
    ["fighter-jammer-fixed-wing", "fighter-decoy-fixed-wing"].map(|n| Scenario::by_name(n).unwrap())
}

fn wrap(a: f64) -> f64 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// Every limit, read off the plan: from the state it starts at, each decision's speed is
/// within [stall floor, top speed] and within one step's acceleration of the last one;
/// its heading within one step's coordinated turn at the step's mean speed; and each
/// track point no further from the last than that mean speed flies in a step.
fn check_limits(sc: &Scenario, start: &State, plan: &Plan) -> Result<(), String> {
    let f = sc.flight.expect("a limited scenario");
    let dt = sc.dt_s;
    let tan = f.max_bank_deg.to_radians().tan();
    let mut now: Vec<(f64, f64)> = start
        .uavs
        .iter()
        .map(|u| (u.last_command.heading_rad, u.last_command.speed_mps))
        .collect();
    let mut point = vec![0usize; sc.uavs.len()];
    for d in &plan.decisions {
        for c in &d.commands {
            let (h0, v0) = now[c.uav];
            let (h1, v1) = (c.heading_math_rad, c.speed_mps);
            let vmax = sc.uavs[c.uav].max_speed_mps;
            let tol = 1e-9;
            if v1 < f.min_speed_mps - tol || v1 > vmax + tol {
                return Err(format!("step {}: uav {} at {v1} m/s", d.step, c.uav));
            }
            if (v1 - v0).abs() > f.max_accel_mps2 * dt + tol {
                return Err(format!("step {}: uav {} {v0} -> {v1} m/s", d.step, c.uav));
            }
            let mean = 0.5 * (v0 + v1);
            let max_turn = G_MPS2 * tan / mean * dt;
            let turn = wrap(h1 - h0).abs();
            if turn > max_turn * (1.0 + 1e-9) + tol {
                return Err(format!(
                    "step {}: uav {} turned {:.3}° > {:.3}° at {mean:.1} m/s",
                    d.step,
                    c.uav,
                    turn.to_degrees(),
                    max_turn.to_degrees()
                ));
            }
            let t = &plan.tracks[c.uav];
            let k = point[c.uav];
            if k + 1 < t.len() {
                let (a, b) = (t[k], t[k + 1]);
                let moved = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
                if moved > mean * dt / 1000.0 + 1e-9 {
                    return Err(format!("step {}: uav {} moved {moved} km", d.step, c.uav));
                }
            }
            point[c.uav] += 1;
            now[c.uav] = (h1, v1);
        }
    }
    Ok(())
}

fn untrained(sc: &Scenario, seed: u64) -> ActorCritic {
    let mut rng = Rng::seed_from_u64(seed);
    let mut net = ActorCritic::new(
        sc.obs_dim(),
        sc.act_dim(),
        &NetShape::default(),
        true,
        &mut rng,
    );
    // Far from zero, so that it turns and accelerates hard (and past the limits).
    net.mu_head.w.iter_mut().for_each(|w| *w *= 300.0);
    net
}

fn shipped(sc: &Scenario) -> sead_planner::policy::OnnxPolicy {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(format!("{}.onnx", sc.name));
    sead_planner::policy::OnnxPolicy::load(ort_env(), &path, 1).unwrap()
}

fn start_of(mission: &Mission) -> State {
    Env::start(mission).0.state().clone()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Every plan of a limited variant respects every limit: the shipped policy, an
    /// untrained network that saturates its outputs, search, and the scripted tactic.
    #[test]
    fn every_plan_of_a_limited_variant_respects_every_limit(
        which in 0usize..2, seed in any::<u64>(), wide in any::<bool>()
    ) {
        let sc = fixed_wing()[which].clone();
        let mut rng = Rng::seed_from_u64(seed);
        let r = if wide { Randomisation::Wide } else { Randomisation::Local { radius_km: 10.0 } };
        let situation = sample_situation(&sc, r, &mut rng);
        let mission = Mission::new(sc.clone(), situation).unwrap();
        let start = start_of(&mission);
        let policy = shipped(&sc);
        let net = untrained(&sc, seed);
        let controllers: [(&str, &dyn Controller); 3] =
            [("policy", &policy), ("untrained", &net), ("scripted", &Scripted)];
        for (name, c) in controllers {
            let p = plan_mission(&mission, c).unwrap();
            prop_assert!(check_limits(&sc, &start, &p).is_ok(), "{name}: {:?}", check_limits(&sc, &start, &p));
        }
        let opts = SearchOptions {
            mode: SearchMode::Best,
            candidates: 8,
            iterations: 2,
            seed,
            ..SearchOptions::default()
        };
        let log_std = policy.meta().log_std.clone();
        let searched = plan_with_search(&mission, &policy, log_std.as_deref(), &opts, &Cancel::new()).unwrap();
        prop_assert!(check_limits(&sc, &start, &searched.plan).is_ok(), "search: {:?}", check_limits(&sc, &start, &searched.plan));
    }
}

#[test]
fn a_full_rate_turn_flies_the_coordinated_turn_circle() {
    // At a constant speed and the full turn every step, the UAV flies a circle of
    // radius v/ω = v²/(g·tan(bank)): after a quarter turn it is one radius ahead and
    // one radius to the side.
    let sc = fixed_wing()[0].clone();
    let f = sc.flight.unwrap();
    let v = f.start_speed_mps;
    let mut env = Env::new(sc.clone()).unwrap();
    let s = Situation {
        uavs: vec![[10.0, 10.0], [20.0, 10.0]],
        sams: vec![[90.0, 10.0]],
    };
    env.reset_to(&s).unwrap();
    assert_eq!(
        env.state().uavs[0].last_command.heading_rad,
        0.0,
        "starts toward the SAM"
    );
    assert_eq!(env.state().uavs[0].last_command.speed_mps, v);
    let per_step = f.max_turn_per_step(v, sc.dt_s);
    let radius_km = v * v / (G_MPS2 * f.max_bank_deg.to_radians().tan()) / 1000.0;
    let mut turned = 0.0;
    while turned + per_step <= PI / 2.0 + 1e-12 {
        // Full left turn, speed held (a speed change of 0).
        env.step(&[1.0, 0.0, 0.0, 0.0]).unwrap();
        turned += per_step;
    }
    let u = &env.state().uavs[0];
    assert!((u.last_command.heading_rad - turned).abs() < 1e-9);
    assert_eq!(u.last_command.speed_mps, v);
    let expect = [
        10.0 + radius_km * turned.sin(),
        10.0 + radius_km * (1.0 - turned.cos()),
    ];
    assert!(
        (u.pos.x - expect[0]).abs() < 1e-9 && (u.pos.y - expect[1]).abs() < 1e-9,
        "{:?} vs {expect:?}",
        u.pos
    );
    // The other UAV, due west of the SAM, flew straight on east at v.
    let other = &env.state().uavs[1];
    let steps = env.state().step as f64;
    assert_eq!(other.pos.y, 10.0);
    assert!((other.pos.x - (20.0 + steps * v * sc.dt_s / 1000.0)).abs() < 1e-9);
}

#[test]
fn the_loader_reads_the_turn_layout_and_a_limited_scenario_refuses_other_frames() {
    let sc = fixed_wing()[1].clone();
    assert_eq!(
        sead_planner::policy::contract::action_layout(&sc),
        "v3:fighter.turn,fighter.speed_change,decoy.turn,decoy.speed_change"
    );
    let mut bad = sc.clone();
    bad.action_frame = sead_planner::sim::ActionFrame::SamRelative;
    let problems = bad.validate().unwrap_err().join("; ");
    assert!(problems.contains("the `turn` frame"), "{problems}");
    let mut bad = Scenario::fighter_decoy();
    bad.action_frame = sead_planner::sim::ActionFrame::Turn;
    assert!(bad.validate().is_err());
    // Limits that would let a step turn more than half a turn are refused (a step's
    // turn is flown the short way round).
    let mut bad = sc.clone();
    bad.flight.as_mut().unwrap().min_speed_mps = 20.0;
    let problems = bad.validate().unwrap_err().join("; ");
    assert!(problems.contains("at most 180°"), "{problems}");
}

/// The state after `k` steps of `plan` (flown again from its mission).
fn state_after(mission: &Mission, plan: &Plan, k: usize) -> State {
    let (mut env, _, _) = Env::start(mission);
    for a in &plan.actions[..k] {
        env.step(a).unwrap();
    }
    env.state().clone()
}

fn assert_is_tail(full: &Plan, tail: &Plan, k: usize, what: &str) {
    assert_eq!(tail.start_step, k as u32, "{what}");
    assert_eq!(tail.outcome, full.outcome, "{what}");
    assert_eq!(tail.steps, full.steps, "{what}");
    assert_eq!(tail.actions, full.actions[k..], "{what}: actions");
    assert_eq!(tail.decisions, full.decisions[k..], "{what}: decisions");
    let later: Vec<_> = full
        .events
        .iter()
        .filter(|e| e.step > k as u32)
        .cloned()
        .collect();
    assert_eq!(tail.events, later, "{what}: events");
    for (i, t) in tail.tracks.iter().enumerate() {
        let from = k.min(full.tracks[i].len() - 1);
        assert_eq!(t[..], full.tracks[i][from..], "{what}: track {i}");
    }
    assert_eq!(tail.time_at(0), k as f64 * full.dt_s);
}

#[test]
fn a_plan_from_the_state_at_step_k_is_the_plans_tail_bit_for_bit() {
    let mut rng = Rng::seed_from_u64(14);
    let mut scenarios = vec![Scenario::fighter_jammer(), Scenario::fighter_decoy()];
    scenarios.extend(fixed_wing());
    for sc in scenarios {
        let net = untrained(&sc, 3);
        let situations = [
            Situation::nominal(&sc),
            sample_situation(&sc, Randomisation::Wide, &mut rng),
        ];
        for situation in situations {
            let mission = Mission::new(sc.clone(), situation).unwrap();
            let controllers: [(&str, &dyn Controller); 2] =
                [("scripted", &Scripted), ("network", &net)];
            for (name, c) in controllers {
                let full = plan_mission(&mission, c).unwrap();
                for k in [1, 7, full.steps as usize / 2, full.steps as usize - 1] {
                    let now = Underway::of_state(&state_after(&mission, &full, k));
                    let resumed = Mission::resume(sc.clone(), &now).unwrap();
                    let tail = plan_mission(&resumed, c).unwrap();
                    assert_is_tail(&full, &tail, k, &format!("{} {name} k={k}", sc.name));
                }
            }
        }
    }
}

#[test]
fn a_re_plan_after_the_sam_moves_succeeds_where_the_plan_would_now_fail() {
    for sc in [Scenario::fighter_decoy(), fixed_wing()[1].clone()] {
        let mission = Mission::new(sc.clone(), Situation::nominal(&sc)).unwrap();
        let full = plan(&sc, mission.situation(), &Scripted).unwrap();
        assert_eq!(full.outcome, Outcome::Success, "{}", sc.name);
        // Ten steps in, the SAM is found in the north-west, not the north-east.
        let k = 10;
        let mut now = Underway::of_state(&state_after(&mission, &full, k));
        now.sams[0].pos = [15.0, 85.0];
        let moved = Mission::resume(sc.clone(), &now).unwrap();
        let rest = Replay(full.actions[k..].to_vec());
        let stale = plan_mission(&moved, &rest).unwrap();
        assert_ne!(
            stale.outcome,
            Outcome::Success,
            "{}: the old plan still works",
            sc.name
        );
        let replanned = plan_mission(&moved, &Scripted).unwrap();
        assert_eq!(replanned.outcome, Outcome::Success, "{}", sc.name);
        assert_eq!(replanned.decisions[0].step, k as u32 + 1);
    }
}

#[test]
fn an_impossible_mission_state_names_every_bad_field() {
    let sc = fixed_wing()[0].clone();
    let mission = Mission::new(sc.clone(), Situation::nominal(&sc)).unwrap();
    let mut now = Underway::of_state(&start_of(&mission));
    now.step = 5;
    now.uavs[0].speed_mps = 20.0; // below the stall floor
    now.uavs[0].pos = [70.0, 70.0]; // inside its own attack range of the SAM
    now.uavs[1].alive = false; // the jammer lost
    now.sams[0].cooldown_steps = 11; // more than the re-engagement time
    let errors = Mission::resume(sc.clone(), &now).unwrap_err();
    let fields: Vec<&str> = errors.iter().map(|e| e.field.as_str()).collect();
    for f in [
        "uavs[0].speed_mps",
        "uavs[0]",
        "uavs[1].alive",
        "sams[0].cooldown_s",
    ] {
        assert!(fields.contains(&f), "{f} not in {errors}");
    }
    now = Underway::of_state(&start_of(&mission));
    now.sams[0].alive = false;
    now.step = 1000;
    let errors = Mission::resume(sc, &now).unwrap_err().to_string();
    assert!(errors.contains("has succeeded"), "{errors}");
    assert!(errors.contains("step cap"), "{errors}");
}

/// The mission state after `k` steps of a plan's answer, read off the answer alone as
/// a front end would (the planning page does the same): positions from the trajectory,
/// heading and speed from the step's decision, who is alive and each SAM's timer from
/// the events.
fn state_from_answer(answer: &Value, sams: &Value, k: u32, reengage_s: f64) -> Value {
    let dt = answer["dt_s"].as_f64().unwrap();
    let events = answer["events"].as_array().unwrap();
    let happened = |kind: &str, key: &str, idx: usize| {
        events
            .iter()
            .filter(|e| {
                e["kind"] == kind && e[key] == idx && e["step"].as_u64().unwrap() <= k as u64
            })
            .map(|e| e["step"].as_u64().unwrap())
            .max()
    };
    // A UAV's last command up to step k (a lost UAV's: the one it was lost flying).
    let last_command = |i: usize| {
        answer["decisions"]
            .as_array()
            .unwrap()
            .iter()
            .rev()
            .filter(|d| d["step"].as_u64().unwrap() <= k as u64)
            .find_map(|d| {
                d["commands"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|c| c["uav"] == i)
            })
            .cloned()
    };
    let uavs: Vec<Value> = answer["trajectory"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let pts = t["points"].as_array().unwrap();
            let p = &pts[(k as usize).min(pts.len() - 1)];
            let mut u = json!({
                "position": {"x_km": p["x_km"], "y_km": p["y_km"]},
                "alive": happened("uav_destroyed", "uav", i).is_none(),
            });
            if let Some(c) = last_command(i) {
                u["heading_math_rad"] = c["heading_math_rad"].clone();
                u["speed_mps"] = c["speed_mps"].clone();
            }
            u
        })
        .collect();
    let sams: Vec<Value> = (sams.as_array().unwrap().iter().enumerate())
        .map(|(j, p)| {
            let engaged = happened("sam_engaged", "sam", j);
            let cooldown =
                engaged.map_or(0.0, |e| (reengage_s - (k as u64 - e) as f64 * dt).max(0.0));
            json!({"position": p, "alive": happened("sam_destroyed", "sam", j).is_none(), "cooldown_s": cooldown})
        })
        .collect();
    json!({"t_s": k as f64 * dt, "uavs": uavs, "sams": sams})
}

#[tokio::test]
async fn the_service_re_plans_from_a_state_read_off_its_own_answer() {
    let app = crate::api::spawn_app().await;
    let scenarios: Value = app.get("/scenarios").await.json().await.unwrap();
    for name in ["fighter-jammer", "fighter-decoy-fixed-wing"] {
        let info = crate::api::scenario_info(&scenarios, name);
        let mut body = crate::api::nominal(name);
        body["search"] = json!({"mode": "none"});
        let full: Value = app.post_plan(&body).await.json().await.unwrap();
        assert_eq!(full["outcome"]["status"], "success", "{name}: {full}");
        assert_eq!(full["start_t_s"], 0.0);
        let steps = full["steps"].as_u64().unwrap() as u32;
        for k in [1, 9, steps / 2, steps - 1] {
            let sams = &body["situation"]["sams"];
            let state = state_from_answer(&full, sams, k, info["reengage_s"].as_f64().unwrap());
            let r = app
                .post_plan(&json!({"scenario": name, "state": state, "search": {"mode": "none"}}))
                .await;
            assert_eq!(r.status(), 200, "{name} k={k}");
            let tail: Value = r.json().await.unwrap();
            let ks = k as usize;
            assert_eq!(
                tail["start_t_s"],
                json!(k as f64 * full["dt_s"].as_f64().unwrap())
            );
            for f in ["outcome", "steps", "mission_time_s"] {
                assert_eq!(tail[f], full[f], "{name} k={k}: {f}");
            }
            assert_eq!(
                tail["decisions"].as_array().unwrap()[..],
                full["decisions"].as_array().unwrap()[ks..],
                "{name} k={k}: decisions"
            );
            let later: Vec<&Value> = full["events"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|e| e["step"].as_u64().unwrap() > k as u64)
                .collect();
            let got: Vec<&Value> = tail["events"].as_array().unwrap().iter().collect();
            assert_eq!(got, later, "{name} k={k}: events");
            for (t, f) in tail["trajectory"]
                .as_array()
                .unwrap()
                .iter()
                .zip(full["trajectory"].as_array().unwrap())
            {
                let fp = f["points"].as_array().unwrap();
                let tp = t["points"].as_array().unwrap();
                if ks < fp.len() {
                    assert_eq!(tp[..], fp[ks..], "{name} k={k}: track");
                } else {
                    // Lost before step k: the re-plan holds where it was lost, at k.
                    let at = |p: &Value| (p["x_km"].clone(), p["y_km"].clone());
                    assert_eq!(tp.len(), 1, "{name} k={k}");
                    assert_eq!(at(&tp[0]), at(fp.last().unwrap()), "{name} k={k}: lost at");
                }
            }
        }
    }
}

#[tokio::test]
async fn an_impossible_state_is_a_422_that_names_each_field() {
    let app = crate::api::spawn_app().await;
    let live = |x: f64, y: f64| json!({"position": {"x_km": x, "y_km": y}, "heading_compass_deg": 45.0, "speed_mps": 150.0});
    let cases = [
        // (state, the fields named)
        (
            json!({"t_s": 10.0, "uavs": [live(40.0, 40.0), live(30.0, 30.0)], "sams": [{"position": {"x_km": 80.0, "y_km": 80.0}, "cooldown_s": 60.0}]}),
            vec!["state.t_s", "state.sams[0].cooldown_s"],
        ),
        (
            json!({"t_s": 40.0, "uavs": [
                {"position": {"x_km": 40.0, "y_km": 40.0}, "heading_compass_deg": 45.0, "heading_math_rad": 0.5, "speed_mps": 20.0},
                {"position": {"x_km": 30.0, "y_km": 30.0}, "alive": false}],
              "sams": [{"position": {"x_km": 80.0, "y_km": 80.0}}]}),
            vec![
                "state.uavs[0].heading_compass_deg",
                "state.uavs[0].speed_mps",
            ],
        ),
        (
            json!({"t_s": 40.0, "uavs": [live(70.0, 75.0), {"position": {"x_km": 130.0, "y_km": 30.0}}],
              "sams": [{"position": {"x_km": 80.0, "y_km": 80.0}}]}),
            vec![
                "state.uavs[0]",
                "state.uavs[1].position",
                "state.uavs[1].speed_mps",
            ],
        ),
        (
            json!({"t_s": 40.0, "uavs": [live(40.0, 40.0), live(30.0, 30.0)],
              "sams": [{"position": {"x_km": 80.0, "y_km": 80.0}, "alive": false}]}),
            vec!["state.sams"],
        ),
    ];
    for (state, fields) in cases {
        let r = app
            .post_plan(&json!({"scenario": "fighter-decoy-fixed-wing", "state": state}))
            .await;
        assert_eq!(r.status(), 422, "{state}");
        let p: Value = r.json().await.unwrap();
        let named: Vec<&str> = p["errors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["field"].as_str().unwrap())
            .collect();
        for f in fields {
            assert!(named.contains(&f), "{f} not in {p}");
        }
    }
    // The decoy lost, the fighter too: "the fighter is lost".
    let r = app
        .post_plan(&json!({"scenario": "fighter-decoy", "state": {"t_s": 4.0,
            "uavs": [{"position": {"x_km": 40.0, "y_km": 40.0}, "alive": false}, {"position": {"x_km": 30.0, "y_km": 30.0}}],
            "sams": [{"position": {"x_km": 80.0, "y_km": 80.0}}]}}))
        .await;
    assert_eq!(r.status(), 422);
    let text = r.text().await.unwrap();
    assert!(
        text.contains("state.uavs[0].alive") && text.contains("the fighter is lost"),
        "{text}"
    );
    // Both a situation and a state, or neither.
    let mut both = crate::api::nominal("fighter-decoy");
    both["state"] = json!({"t_s": 0.0, "uavs": [], "sams": []});
    let r = app.post_plan(&both).await;
    assert_eq!(r.status(), 422);
    assert!(r.text().await.unwrap().contains("not both"));
    let r = app.post_plan(&json!({"scenario": "fighter-decoy"})).await;
    assert_eq!(r.status(), 422);
    // An unknown field of a unit's state is named by the parser.
    let r = app
        .post_plan(&json!({"scenario": "fighter-decoy", "state": {"t_s": 4.0,
            "uavs": [{"position": {"x_km": 40.0, "y_km": 40.0}, "fuel_kg": 3}, {"position": {"x_km": 30.0, "y_km": 30.0}}],
            "sams": [{"position": {"x_km": 80.0, "y_km": 80.0}}]}}))
        .await;
    assert_eq!(r.status(), 422);
    assert!(r.text().await.unwrap().contains("fuel_kg"));
}
