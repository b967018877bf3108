//! The Rust side of issue 27's "same bits" check: `N` episodes of a built-in scenario
//! flown by the simulator with seeded pseudo-random actions, one JSON line each — the
//! seed, the steps, the outcome and a SHA-256 over every observation, reward and flag —
//! which `python/tests/test_envs.py` compares with the same episodes flown through the
//! Python environments.
//!
//! `cargo run --release --example episode_digests -- SCENARIO N [SEED0] [RANDOMISE]`
//! (episode `k` is reset with seed `SEED0 + k`; `RANDOMISE` none, local or wide).
//!
//! The action of value `j` at step `t` of the episode seeded `s` is [`action_value`]:
//! integer mixing (SplitMix64's finaliser) that Python computes bit for bit, so neither
//! side needs the other's generator.

use sha2::{Digest, Sha256};

use sead_planner::sim::{Env, Randomisation, Scenario};

/// The action value `j` of step `t` of episode `seed`, in [-1, 1): 24 random bits, exact
/// in `f32`.
fn action_value(seed: u64, t: u64, j: u64) -> f32 {
    let mut x = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(t.wrapping_mul(0xBF58_476D_1CE4_E5B9))
        .wrapping_add(j.wrapping_mul(0x94D0_49BB_1331_11EB))
        .wrapping_add(1);
    x ^= x >> 30;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 27;
    x = x.wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^= x >> 31;
    ((x >> 40) as f64 / (1u64 << 24) as f64 * 2.0 - 1.0) as f32
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).expect("SCENARIO");
    let n: u64 = args.get(2).map_or(1000, |a| a.parse().expect("N"));
    let seed0: u64 = args.get(3).map_or(0, |a| a.parse().expect("SEED0"));
    let mut sc = Scenario::by_name(name).expect("a built-in scenario");
    match args.get(4).map(String::as_str) {
        None => {}
        Some("none") => sc.randomisation = Randomisation::None,
        Some("local") => sc.randomisation = Randomisation::Local { radius_km: 10.0 },
        Some("wide") => sc.randomisation = Randomisation::Wide,
        Some(r) => panic!("RANDOMISE is none, local or wide, not {r}"),
    }
    let mut env = Env::new(sc.clone()).expect("a valid scenario");
    for k in 0..n {
        let seed = seed0 + k;
        let (obs, _) = env.reset(Some(seed));
        let mut h = Sha256::new();
        obs.iter().for_each(|v| h.update(v.to_le_bytes()));
        let mut t = 0u64;
        let outcome = loop {
            let a: Vec<f32> = (0..sc.act_dim() as u64)
                .map(|j| action_value(seed, t, j))
                .collect();
            let r = env.step(&a).expect("a valid action");
            r.obs.iter().for_each(|v| h.update(v.to_le_bytes()));
            h.update(r.reward.to_le_bytes());
            h.update([u8::from(r.terminated), u8::from(r.truncated)]);
            t += 1;
            if r.terminated || r.truncated {
                break r.info.outcome;
            }
        };
        let digest: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
        println!(
            "{}",
            serde_json::json!({"seed": seed, "steps": t, "outcome": outcome, "digest": digest})
        );
    }
}
