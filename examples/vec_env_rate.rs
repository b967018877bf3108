//! The Rust side of issue 27's throughput figure: `sim::VecEnv` (the trainer's vector
//! environment, autoreset included) stepping `N` environments of a built-in scenario
//! with fixed random actions for `SECONDS`, one core; prints env steps per second.
//! `scripts/python-bench.sh` runs it beside the Python vector env on the same machine.
//!
//! `cargo run --release --example vec_env_rate -- SCENARIO [N] [SECONDS]`

use std::time::Instant;

use sead_planner::rng::Rng;
use sead_planner::sim::{Scenario, VecEnv};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("fighter-jammer", String::as_str);
    let n: usize = args.get(2).map_or(256, |a| a.parse().expect("N"));
    let secs: f64 = args.get(3).map_or(3.0, |a| a.parse().expect("SECONDS"));
    let sc = Scenario::by_name(name).expect("a built-in scenario");
    let mut venv = VecEnv::new(&sc, n).expect("a valid scenario");
    venv.reset(1);
    let mut rng = Rng::seed_from_u64(7);
    // 64 action batches, cycled: random headings and speeds.
    let batches: Vec<Vec<f32>> = (0..64)
        .map(|_| {
            (0..n * sc.act_dim())
                .map(|_| rng.range(-1.0, 1.0) as f32)
                .collect()
        })
        .collect();
    let t0 = Instant::now();
    let mut steps = 0u64;
    while t0.elapsed().as_secs_f64() < secs {
        for b in &batches {
            std::hint::black_box(venv.step(b).expect("steps").rewards.len());
        }
        steps += 64 * n as u64;
    }
    let rate = steps as f64 / t0.elapsed().as_secs_f64();
    println!("{{\"side\":\"rust\",\"scenario\":\"{name}\",\"num_envs\":{n},\"env_steps_per_s\":{rate:.0}}}");
}
