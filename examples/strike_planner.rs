//! Issue 26's planner (c) — an ONNX `strike` policy (the `unit` layout: one network
//! per UAV) with the service's default planning (`auto` search within its default step
//! budget) — and (b), search without a policy, on the same `wide` starts as
//! `examples/strike_baselines.rs` (same seed, same draws), beside the family's lower
//! bound: one CSV row per set and planner, with plan-time percentiles.
//!
//! `SEAD_ORT_LIB=… cargo run --release --example strike_planner -- MODEL.onnx [STARTS]
//! [SEED] [SETS] [NO_PRIOR]` (defaults: 200 starts, seed 2612250001, every set;
//! `SETS` a comma list of `4v2,5v3,6v4,12v8,22v10`; `NO_PRIOR` 1 adds (b)). Plan times
//! are wall times of one planning thread on this machine: compare them with each other,
//! in one run.

use std::path::PathBuf;
use std::time::Instant;

use sead_planner::planner::search::{plan_with_search, Prior, SearchOptions};
use sead_planner::planner::{Cancel, Controller, Zero};
use sead_planner::policy::runtime::{default_library_path, init_runtime};
use sead_planner::policy::OnnxPolicy;
use sead_planner::rng::Rng;
use sead_planner::service::settings::DEFAULT_MAX_SEARCH_STEPS;
use sead_planner::sim::bound::remaining_steps;
use sead_planner::sim::randomise::sample_situation;
use sead_planner::sim::{Env, Mission, Package, Randomisation, Scenario};

fn sets() -> Vec<(&'static str, Package, f64)> {
    let p = |fighters, jammers, decoys, sams| Package {
        fighters,
        jammers,
        decoys,
        sams,
    };
    vec![
        ("4v2", p(2, 1, 1, 2), 200.0),
        ("5v3", p(2, 1, 2, 3), 200.0),
        ("6v4", p(3, 1, 2, 4), 200.0),
        ("12v8", p(6, 2, 4, 8), 200.0),
        ("22v10", p(10, 4, 8, 10), 300.0),
    ]
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((sorted.len() as f64 - 1.0) * q).round() as usize;
    sorted[k]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let model = PathBuf::from(args.get(1).expect("MODEL.onnx"));
    let starts: u64 = args.get(2).map_or(200, |a| a.parse().expect("STARTS"));
    let seed: u64 = args
        .get(3)
        .map_or(2_612_250_001, |a| a.parse().expect("SEED"));
    let only: Option<Vec<String>> = args
        .get(4)
        .filter(|s| !s.is_empty() && s.as_str() != "all")
        .map(|s| s.split(',').map(str::to_string).collect());
    let no_prior = args.get(5).is_some_and(|a| a == "1");
    let lib = std::env::var_os("SEAD_ORT_LIB").map_or_else(default_library_path, PathBuf::from);
    let env = init_runtime(&lib).expect("ONNX Runtime (SEAD_ORT_LIB)");
    let policy = OnnxPolicy::load(env, &model, 1).expect("a strike model");
    let template = policy.scenario().clone();
    let log_std = policy.meta().log_std.clone();
    println!("set,map_km,planner,starts,success_rate,mean_steps,mean_bound,searched,p50_ms,p99_ms,max_ms");
    for (name, p, l) in sets() {
        if only.as_ref().is_some_and(|o| !o.iter().any(|s| s == name)) {
            continue;
        }
        // The model's scenario (its flight limits, layout and frame) with this package.
        let mut sc = Scenario::strike(p, l);
        sc.name = template.name.clone();
        sc.flight = template.flight;
        sc.start_margin_km = template.start_margin_km;
        sc.observation = template.observation;
        sc.action_frame = template.action_frame;
        let planners: Vec<(&str, &dyn Controller, Prior)> = if no_prior {
            vec![
                ("policy", &policy, Prior::Policy),
                ("no_prior", &Zero, Prior::None),
            ]
        } else {
            vec![("policy", &policy, Prior::Policy)]
        };
        for (label, controller, prior) in planners {
            let mut rng = Rng::seed_from_u64(seed);
            let (mut wins, mut steps, mut bound, mut searched) = (0u64, 0u64, 0.0, 0u64);
            let mut times = Vec::new();
            for _ in 0..starts {
                let s = sample_situation(&sc, Randomisation::Wide, &mut rng);
                let mut e = Env::new(sc.clone()).expect("valid scenario");
                e.reset_to(&s).expect("a fair start");
                let b = remaining_steps(&sc, e.state());
                let mission = Mission::new(sc.clone(), s).expect("a fair start");
                let opts = SearchOptions {
                    prior,
                    // The service's budget, per UAV as the request check sets it.
                    step_budget: Some(DEFAULT_MAX_SEARCH_STEPS * 2 / sc.uavs.len().max(2) as u64),
                    ..SearchOptions::default()
                };
                let t0 = Instant::now();
                let out = plan_with_search(
                    &mission,
                    controller,
                    log_std.as_deref(),
                    &opts,
                    &Cancel::default(),
                )
                .expect("plans");
                times.push(t0.elapsed().as_secs_f64() * 1000.0);
                searched += u64::from(out.report.searched);
                if out.plan.outcome.is_success() {
                    wins += 1;
                    steps += u64::from(out.plan.steps);
                    bound += b;
                }
            }
            times.sort_by(f64::total_cmp);
            let w = wins.max(1) as f64;
            println!(
                "{name},{l},{label},{starts},{:.4},{:.1},{:.1},{searched},{:.1},{:.1},{:.1}",
                wins as f64 / starts as f64,
                steps as f64 / w,
                bound / w,
                percentile(&times, 0.5),
                percentile(&times, 0.99),
                times.last().copied().unwrap_or(f64::NAN)
            );
        }
    }
}
