//! Issue 26's hand baselines (`sim::sequential`): (a) the sequential tactic and the
//! greedy parallel heuristic the issue quotes, on `wide` starts of the five
//! sets, beside the family's lower bound: one CSV row per set and baseline.
//!
//! `cargo run --release --example strike_baselines -- [STARTS] [SEED]` (defaults: 200
//! starts per set, seed 2612250001, fresh for issue 26).

use sead_planner::rng::Rng;
use sead_planner::sim::bound::remaining_steps;
use sead_planner::sim::randomise::sample_situation;
use sead_planner::sim::sequential::{Parallel, Sequential};
use sead_planner::sim::{Env, FailureReason, Outcome, Package, Randomisation, Scenario};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let starts: u64 = args.get(1).map_or(200, |a| a.parse().expect("STARTS"));
    let seed: u64 = args
        .get(2)
        .map_or(2_612_250_001, |a| a.parse().expect("SEED"));
    let sets = [
        (
            Package {
                fighters: 2,
                jammers: 1,
                decoys: 1,
                sams: 2,
            },
            200.0,
        ),
        (
            Package {
                fighters: 2,
                jammers: 1,
                decoys: 2,
                sams: 3,
            },
            200.0,
        ),
        (
            Package {
                fighters: 3,
                jammers: 1,
                decoys: 2,
                sams: 4,
            },
            200.0,
        ),
        (
            Package {
                fighters: 6,
                jammers: 2,
                decoys: 4,
                sams: 8,
            },
            200.0,
        ),
        (
            Package {
                fighters: 10,
                jammers: 4,
                decoys: 8,
                sams: 10,
            },
            300.0,
        ),
    ];
    println!("set,map_km,baseline,starts,success_rate,mean_steps,mean_bound,shot_down,left_map,truncated,out_of_weapons");
    for ((p, l), parallel) in sets.iter().flat_map(|s| [(*s, false), (*s, true)]) {
        let sc = Scenario::strike(p, l);
        let mut rng = Rng::seed_from_u64(seed);
        let (mut wins, mut steps, mut bound) = (0u64, 0u64, 0.0);
        let mut fails = [0u64; 4];
        for _ in 0..starts {
            let s = sample_situation(&sc, Randomisation::Wide, &mut rng);
            let mut env = Env::new(sc.clone()).expect("valid scenario");
            env.reset_to(&s).expect("a fair start");
            let b = remaining_steps(&sc, env.state());
            let sequential = Sequential::new(env.state());
            let mut greedy = Parallel::default();
            let outcome = loop {
                let a = if parallel {
                    greedy.action(&sc, env.state())
                } else {
                    sequential.action(&sc, env.state())
                };
                let r = env.step(&a).expect("an action per UAV");
                if r.terminated || r.truncated {
                    break r.info.outcome;
                }
            };
            match outcome {
                Some(Outcome::Success) => {
                    wins += 1;
                    steps += u64::from(env.state().step);
                    bound += b;
                }
                Some(Outcome::Truncated) => fails[2] += 1,
                Some(Outcome::Failure { failure }) => match failure.reason() {
                    FailureReason::ShotDown | FailureReason::TooClose => fails[0] += 1,
                    FailureReason::LeftMap => fails[1] += 1,
                    FailureReason::OutOfWeapons => fails[3] += 1,
                },
                None => unreachable!("an ended episode has an outcome"),
            }
        }
        let w = wins.max(1) as f64;
        println!(
            "{},{l},{},{starts},{},{:.1},{:.1},{},{},{},{}",
            p.label(),
            if parallel { "parallel" } else { "sequential" },
            wins as f64 / starts as f64,
            steps as f64 / w,
            bound / w,
            fails[0],
            fails[1],
            fails[2],
            fails[3]
        );
    }
}
