//! The paper's four scenarios step exactly as they did before the `strike` family
//! (issue 26) changed the engine: every observation, reward, flag, event and state of
//! 1600 seeded episodes per run is hashed and compared with the digests the build before
//! that change wrote (`tests/fixtures/paper-episodes.json`): the tactic, the tactic with
//! noise and random actions from fresh starts, the noisy tactic under a 2 km clearance
//! (the `too_close` rule), and the noisy tactic from a state resumed 15 steps in.
//! Regenerate only on purpose, with `UPDATE_GOLDEN=1`, and say why in the commit.

use std::collections::BTreeMap;

use sead_planner::rng::Rng;
use sead_planner::sim::scenario::SCENARIO_NAMES;
use sead_planner::sim::tactic::scripted_action;
use sead_planner::sim::{Env, Randomisation, Scenario};
use sha2::{Digest, Sha256};

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/paper-episodes.json"
);

/// How an episode's actions are chosen: the scripted tactic, the tactic with noise (so
/// that shots at decoys, late strikes and losses happen too), or uniform at random.
#[derive(Clone, Copy)]
enum Driver {
    Tactic,
    Noisy,
    Random,
}

/// The digest of one episode from `seed`'s start, to its end; with `resume_at`, the
/// tactic flies that many steps (fewer if its mission ends first) and a new environment
/// resumes the state reached.
fn episode(sc: &Scenario, seed: u64, driver: Driver, resume_at: Option<u32>) -> String {
    let mut env = Env::new(sc.clone()).unwrap();
    let mut rng = Rng::seed_from_u64(seed ^ 0x5EAD);
    let (mut obs, mut info) = env.reset(Some(seed));
    if let Some(k) = resume_at {
        // The state k steps in, or the last before the end of a shorter mission.
        let mut state = env.state().clone();
        for _ in 0..k {
            let r = env.step(&scripted_action(sc, env.state())).unwrap();
            if r.terminated || r.truncated {
                break;
            }
            state = env.state().clone();
        }
        env = Env::new(sc.clone()).unwrap();
        obs = env.resume(state).unwrap();
        info = Default::default();
    }
    let mut h = Sha256::new();
    let put_obs = |h: &mut Sha256, obs: &[f32]| {
        for x in obs {
            h.update(x.to_bits().to_le_bytes());
        }
    };
    put_obs(&mut h, &obs);
    h.update(serde_json::to_vec(&info).unwrap());
    h.update(serde_json::to_vec(env.state()).unwrap());
    loop {
        let mut a = match driver {
            Driver::Random => vec![0.0; sc.act_dim()],
            _ => scripted_action(sc, env.state()),
        };
        match driver {
            Driver::Tactic => {}
            Driver::Noisy => a
                .iter_mut()
                .for_each(|v| *v = (*v + 0.3 * rng.normal() as f32).clamp(-1.0, 1.0)),
            Driver::Random => a.iter_mut().for_each(|v| *v = rng.range(-1.0, 1.0) as f32),
        }
        let r = env.step(&a).unwrap();
        put_obs(&mut h, &r.obs);
        h.update(r.reward.to_bits().to_le_bytes());
        h.update([r.terminated as u8, r.truncated as u8]);
        h.update(serde_json::to_vec(&r.info).unwrap());
        h.update(serde_json::to_vec(env.state()).unwrap());
        if r.terminated || r.truncated {
            break;
        }
    }
    h.finalize()[..16]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Every digest, keyed `<scenario>/<set>/<driver>`.
fn digests() -> BTreeMap<String, Vec<String>> {
    let mut out = BTreeMap::new();
    for name in SCENARIO_NAMES {
        for (set, rnd) in [
            ("local", Randomisation::Local { radius_km: 10.0 }),
            ("wide", Randomisation::Wide),
        ] {
            let mut sc = Scenario::by_name(name).unwrap();
            sc.randomisation = rnd;
            let mut cleared = sc.clone();
            cleared.clearance_km = 2.0;
            for (d, sc, driver, resume_at) in [
                ("tactic", &sc, Driver::Tactic, None),
                ("noisy", &sc, Driver::Noisy, None),
                ("random", &sc, Driver::Random, None),
                ("clearance", &cleared, Driver::Noisy, None),
                ("resumed", &sc, Driver::Noisy, Some(15)),
            ] {
                let eps = (0..40u64)
                    .map(|k| episode(sc, 1000 * k + 7, driver, resume_at))
                    .collect();
                out.insert(format!("{name}/{set}/{d}"), eps);
            }
        }
    }
    out
}

#[test]
fn the_paper_scenarios_step_bit_for_bit_as_before_the_strike_family() {
    let now = digests();
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(FIXTURE, serde_json::to_string_pretty(&now).unwrap() + "\n").unwrap();
    }
    let before: BTreeMap<String, Vec<String>> =
        serde_json::from_str(&std::fs::read_to_string(FIXTURE).expect("fixture committed"))
            .unwrap();
    assert_eq!(before.len(), 40, "4 scenarios × 2 sets × 5 drivers");
    for (key, eps) in &before {
        let got = &now[key];
        let diff: Vec<usize> = (0..eps.len()).filter(|&k| eps[k] != got[k]).collect();
        assert!(
            diff.is_empty(),
            "{key}: episodes {diff:?} of {} differ from the build before the strike family",
            eps.len()
        );
    }
    // The episodes are not all alike: the digests tell the drivers and seeds apart.
    let all: std::collections::BTreeSet<&String> = before.values().flatten().collect();
    // (A noisy mission that keeps the 2 km clearance flies as without it, so about half
    // of the clearance episodes repeat a noisy one; the rest end `too_close`.)
    assert!(all.len() > 1350, "{} distinct of 1600", all.len());
}
