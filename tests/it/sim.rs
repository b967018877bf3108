//! The simulator against `sead-model.md`: kinematics, every engagement rule and the step
//! order, outcomes, determinism, properties, the scripted tactics and the rewards.

use std::f64::consts::PI;

use proptest::prelude::*;
use sead_planner::rng::Rng;
use sead_planner::sim::{
    randomise::{is_fair_start, sample_situation},
    Env, EventKind, Failure, Outcome, Randomisation, RewardKind, Scenario, Situation, State,
    VecEnv,
};

use crate::helpers::{discounted, env_at, env_mid, fly, heading, scripted_episode};

fn fj() -> Scenario {
    Scenario::fighter_jammer()
}
fn fd() -> Scenario {
    Scenario::fighter_decoy()
}
fn sit(uavs: &[[f64; 2]], sams: &[[f64; 2]]) -> Situation {
    Situation {
        uavs: uavs.to_vec(),
        sams: sams.to_vec(),
    }
}
fn pos(st: &State, i: usize) -> [f64; 2] {
    [st.uavs[i].pos.x, st.uavs[i].pos.y]
}
const SAM: [f64; 2] = [80.0, 80.0];

#[test]
fn kinematics_follow_eq_12_by_hand() {
    let sc = fj();
    let mut env = env_at(&sc, &Situation::nominal(&sc));
    // a = (0.25, 1): φ = π/4, v = 250 m/s; dt = 4 s → 1 km along the diagonal.
    // a = (-0.5, 0): φ = −π/2, v = 250·(0.05 + 0.95/2) m/s, south.
    env.step(&[0.25, 1.0, -0.5, 0.0]).unwrap();
    let st = env.state();
    let d = 250.0 * 4.0 / 1000.0;
    assert!((st.uavs[0].pos.x - (40.0 + d * (PI / 4.0).cos())).abs() < 1e-12);
    assert!((st.uavs[0].pos.y - (40.0 + d * (PI / 4.0).sin())).abs() < 1e-12);
    let v = 250.0 * (0.05 + 0.95 * 0.5);
    assert!((st.uavs[1].pos.x - 30.0).abs() < 1e-12);
    assert!((st.uavs[1].pos.y - (30.0 - v * 4.0 / 1000.0)).abs() < 1e-12);
    assert!((st.uavs[0].last_command.compass_deg() - 45.0).abs() < 1e-9);
    assert!((st.uavs[1].last_command.compass_deg() - 180.0).abs() < 1e-9);
}

#[test]
fn jamming_shrinks_the_sam_range() {
    // Fighter steps from 40.8 km to 39.8 km: inside the unjammed 40 km range.
    let sc = fj();
    let f0 = [80.0 - 40.8, 80.0];
    let toward = heading(f0, SAM);
    // Without a jammer in range: shot down.
    let mut env = env_at(&sc, &sit(&[f0, [10.0, 10.0]], &[SAM]));
    let r = env.step(&fly(&sc, &[(toward, 250.0), (PI, 12.5)])).unwrap();
    assert!(r.terminated);
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Failure {
            failure: Failure::ShotDown { uav: 0, by_sam: 0 }
        })
    );
    // With the jammer 45 km from the SAM: range 25 km, the fighter lives.
    let j0 = [80.0, 80.0 - 45.0];
    let mut env = env_mid(&sc, &sit(&[f0, j0], &[SAM]));
    assert!(
        env.state().sams[0].jammed,
        "jamming is already computed at t = 0"
    );
    let r = env
        .step(&fly(&sc, &[(toward, 250.0), (-PI / 2.0, 12.5)]))
        .unwrap();
    assert!(!r.terminated);
    assert!(env.state().uavs[0].alive && env.state().sams[0].jammed);
}

#[test]
fn jamming_on_event_and_strike_from_the_ring() {
    let sc = fj();
    // Jammer steps from 50.5 to 49.5 km: jamming comes on in that step.
    let j0 = [80.0, 80.0 - 50.5];
    let f0 = [80.0 - 30.6, 80.0];
    let mut env = env_mid(&sc, &sit(&[f0, j0], &[SAM]));
    // Fighter holds still-ish (moves away at min speed), jammer in at full speed.
    let r = env
        .step(&fly(&sc, &[(PI, 12.5), (PI / 2.0, 250.0)]))
        .unwrap();
    assert!(r
        .info
        .events
        .iter()
        .any(|e| e.kind == EventKind::JammingOn { sam: 0 }));
    assert!(
        !r.terminated,
        "30.65 km: outside the jammed 25 km and the 30 km attack range"
    );
    // Fighter steps in to 29.65 km: strikes, success.
    let r = env
        .step(&fly(&sc, &[(0.0, 250.0), (PI / 2.0, 12.5)]))
        .unwrap();
    assert_eq!(r.info.outcome, Some(Outcome::Success));
    assert!(r.terminated && !r.truncated);
    assert!(r
        .info
        .events
        .iter()
        .any(|e| e.kind == EventKind::SamDestroyed { sam: 0, by_uav: 0 }));
    assert!(!env.state().sams[0].alive);
}

#[test]
fn sam_fires_at_the_nearest_and_the_fighter_strikes_in_the_same_step() {
    let sc = fd();
    // Both step inside 20 km together; the decoy (19.0) is nearer than the fighter (19.5).
    let f0 = [80.0 - 20.5, 80.0];
    let d0 = [80.0, 80.0 - 20.2];
    let mut env = env_at(&sc, &sit(&[f0, d0], &[SAM]));
    let r = env
        .step(&fly(&sc, &[(0.0, 250.0), (PI / 2.0, 250.0)]))
        .unwrap();
    let kinds: Vec<_> = r.info.events.iter().map(|e| e.kind.clone()).collect();
    assert!(kinds.contains(&EventKind::SamEngaged { sam: 0, uav: 1 }));
    assert!(kinds.contains(&EventKind::UavDestroyed { uav: 1, by_sam: 0 }));
    assert!(kinds.contains(&EventKind::SamDestroyed { sam: 0, by_uav: 0 }));
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Success),
        "the decoy is expendable"
    );
}

#[test]
fn sam_ties_go_to_the_lowest_index() {
    let sc = fd();
    // Fighter and decoy both step to exactly 19.5 km.
    let f0 = [80.0 - 20.5, 80.0];
    let d0 = [80.0, 80.0 - 20.5];
    let mut env = env_at(&sc, &sit(&[f0, d0], &[SAM]));
    let r = env
        .step(&fly(&sc, &[(0.0, 250.0), (PI / 2.0, 250.0)]))
        .unwrap();
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Failure {
            failure: Failure::ShotDown { uav: 0, by_sam: 0 }
        })
    );
}

#[test]
fn reengagement_interval_lets_the_fighter_in_and_then_closes() {
    let sc = fd();
    assert_eq!(sc.reengage_steps, 10);
    // The decoy goes in alone and is shot at step 1; the SAM is busy for steps 2..=11.
    let d0 = [80.0, 80.0 - 20.5];
    let far = [80.0 - 35.0, 80.0];
    let mut env = env_at(&sc, &sit(&[far, d0], &[SAM]));
    let hold = |env: &mut Env| {
        env.step(&fly(env.scenario(), &[(PI, 12.5), (PI / 2.0, 12.5)]))
            .unwrap()
    };
    let r = env
        .step(&fly(&sc, &[(PI, 12.5), (PI / 2.0, 250.0)]))
        .unwrap();
    assert!(r
        .info
        .events
        .iter()
        .any(|e| e.kind == EventKind::UavDestroyed { uav: 1, by_sam: 0 }));
    assert!(!r.terminated, "losing the decoy does not end the mission");
    assert_eq!(env.state().sams[0].cooldown, 10);
    let mut ready_at = None;
    for _ in 0..10 {
        let r = hold(&mut env);
        if r.info
            .events
            .iter()
            .any(|e| e.kind == EventKind::SamReady { sam: 0 })
        {
            ready_at = Some(r.info.step);
        }
    }
    assert_eq!(ready_at, Some(11), "busy for exactly reengage_steps steps");

    // Inside the interval: a fighter staged at 21.5 km reaches 19.5 km in two steps.
    let f0 = [80.0 - 21.5, 80.0];
    let mut env = env_at(&sc, &sit(&[f0, d0], &[SAM]));
    env.step(&fly(&sc, &[(PI, 12.5), (PI / 2.0, 250.0)]))
        .unwrap(); // decoy shot
    env.step(&fly(&sc, &[(0.0, 250.0), (0.0, 12.5)])).unwrap();
    let r = env.step(&fly(&sc, &[(0.0, 250.0), (0.0, 12.5)])).unwrap();
    assert_eq!(r.info.outcome, Some(Outcome::Success));

    // After the interval: the same dash 11 steps later is shot down.
    let mut env = env_at(&sc, &sit(&[[80.0 - 21.45, 80.0], d0], &[SAM]));
    env.step(&fly(&sc, &[(PI, 12.5), (PI / 2.0, 250.0)]))
        .unwrap();
    for k in 0..10 {
        let h = if k % 2 == 0 { 0.0 } else { PI };
        env.step(&fly(&sc, &[(h, 12.5), (0.0, 12.5)])).unwrap();
    }
    env.step(&fly(&sc, &[(0.0, 250.0), (0.0, 12.5)])).unwrap();
    let r = env.step(&fly(&sc, &[(0.0, 250.0), (0.0, 12.5)])).unwrap();
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Failure {
            failure: Failure::ShotDown { uav: 0, by_sam: 0 }
        })
    );
}

#[test]
fn losing_the_jammer_fails() {
    let sc = fj();
    // Jammer at 25.5 km steps to 24.5 km, inside even the jammed range.
    let j0 = [80.0 - 25.5, 80.0];
    let mut env = env_mid(&sc, &sit(&[[10.0, 10.0], j0], &[SAM]));
    let phi0 = sead_planner::sim::reward::potential(&sc, env.state());
    let r = env.step(&fly(&sc, &[(PI, 12.5), (0.0, 250.0)])).unwrap();
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Failure {
            failure: Failure::ShotDown { uav: 1, by_sam: 0 }
        })
    );
    assert!(r.terminated && !r.truncated);
    // Shaped reward at termination: −1 + Φ(s') − Φ(s) − step cost.
    let phi1 = sead_planner::sim::reward::potential(&sc, env.state());
    assert!((r.reward - (-1.0 + phi1 - phi0 - 0.001)).abs() < 1e-12);
}

#[test]
fn leaving_the_map_fails_for_any_uav_even_the_decoy() {
    let sc = fd();
    let mut env = env_at(&sc, &sit(&[[40.0, 40.0], [0.5, 30.0]], &[SAM]));
    let r = env.step(&fly(&sc, &[(0.0, 12.5), (PI, 250.0)])).unwrap();
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Failure {
            failure: Failure::LeftMap { uav: 1 }
        })
    );
    assert!(r
        .info
        .events
        .iter()
        .any(|e| e.kind == EventKind::LeftMap { uav: 1 }));
    assert!(r.terminated);
}

#[test]
fn truncation_is_not_termination() {
    let mut sc = fj();
    sc.max_steps = 5;
    let mut env = env_at(&sc, &Situation::nominal(&sc));
    for k in 1..=5 {
        let h = if k % 2 == 0 { 0.0 } else { PI };
        let r = env.step(&fly(&sc, &[(h, 12.5), (h, 12.5)])).unwrap();
        if k < 5 {
            assert!(!r.terminated && !r.truncated);
        } else {
            assert!(r.truncated, "the step cap truncates");
            assert!(!r.terminated, "truncation is not termination");
            assert_eq!(r.info.outcome, Some(Outcome::Truncated));
        }
    }
    assert!(env.is_done());
}

#[test]
fn invalid_situations_are_named() {
    let sc = fj();
    let bad = sit(&[[f64::NAN, 1.0], [120.0, 5.0], [1.0, 1.0]], &[SAM]);
    let problems = bad.problems(&sc);
    let fields: Vec<&str> = problems.iter().map(|e| e.field.as_str()).collect();
    assert!(fields.contains(&"uavs"), "{problems:?}");
    assert!(fields.contains(&"uavs[0]"));
    assert!(fields.contains(&"uavs[1]"));
    let inside = sit(&[[70.0, 70.0], [30.0, 30.0]], &[SAM]);
    let p = inside.problems(&sc);
    let p = p.into_vec();
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].field, "uavs[0]");
    assert!(
        p[0].message.contains("inside its 40 km range"),
        "{}",
        p[0].message
    );
}

fn random_episode(sc: &Scenario, seed: u64, steps: usize) -> Vec<(Vec<f32>, f64, bool, bool)> {
    let mut env = Env::new(sc.clone()).unwrap();
    let mut rng = Rng::seed_from_u64(seed ^ 0xABCD);
    let (obs, _) = env.reset(Some(seed));
    let mut out = vec![(obs, 0.0, false, false)];
    for _ in 0..steps {
        let a: Vec<f32> = (0..sc.act_dim())
            .map(|_| rng.range(-1.0, 1.0) as f32)
            .collect();
        let r = env.step(&a).unwrap();
        out.push((r.obs, r.reward, r.terminated, r.truncated));
        if r.terminated || r.truncated {
            env.reset(None);
        }
    }
    out
}

#[test]
fn same_seed_same_episode_bit_for_bit() {
    for sc in [fj(), fd()] {
        for rnd in [
            Randomisation::Local { radius_km: 10.0 },
            Randomisation::Wide,
        ] {
            let mut sc = sc.clone();
            sc.randomisation = rnd;
            let a = random_episode(&sc, 42, 300);
            let b = random_episode(&sc, 42, 300);
            let bits = |v: &[(Vec<f32>, f64, bool, bool)]| -> Vec<(Vec<u32>, u64, bool, bool)> {
                v.iter()
                    .map(|(o, r, t, u)| {
                        (o.iter().map(|x| x.to_bits()).collect(), r.to_bits(), *t, *u)
                    })
                    .collect()
            };
            assert_eq!(bits(&a), bits(&b));
            let c = random_episode(&sc, 43, 300);
            assert_ne!(bits(&a), bits(&c), "another seed gives another episode");
        }
    }
}

#[test]
fn randomised_starts_are_fair_and_varied() {
    for sc in [fj(), fd()] {
        for rnd in [
            Randomisation::Local { radius_km: 10.0 },
            Randomisation::Wide,
        ] {
            let mut rng = Rng::seed_from_u64(5);
            let mut firsts = Vec::new();
            for _ in 0..500 {
                let s = sample_situation(&sc, rnd, &mut rng);
                assert!(is_fair_start(&sc, &s), "{s:?}");
                if let Randomisation::Local { radius_km } = rnd {
                    for (p, u) in s.uavs.iter().zip(&sc.uavs) {
                        assert!((p[0] - u.nominal_start[0]).abs() <= radius_km);
                        assert!((p[1] - u.nominal_start[1]).abs() <= radius_km);
                    }
                }
                firsts.push(s.uavs[0][0]);
            }
            let spread = firsts.iter().cloned().fold(f64::MIN, f64::max)
                - firsts.iter().cloned().fold(f64::MAX, f64::min);
            assert!(spread > 5.0, "starts vary ({spread})");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn moves_are_bounded_and_observations_finite(
        seed in any::<u64>(),
        decoy in any::<bool>(),
        wide in any::<bool>(),
        actions in proptest::collection::vec(
            prop_oneof![-1.5f32..1.5f32, Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)],
            4 * 60,
        ),
    ) {
        let mut sc = if decoy { fd() } else { fj() };
        if wide { sc.randomisation = Randomisation::Wide; }
        let mut env = Env::new(sc.clone()).unwrap();
        let (obs, _) = env.reset(Some(seed));
        prop_assert!(obs.iter().all(|x| x.is_finite()));
        for a in actions.chunks(4) {
            let before = env.state().clone();
            let r = env.step(a).unwrap();
            prop_assert!(r.obs.iter().all(|x| x.is_finite()));
            prop_assert!(r.reward.is_finite());
            for (i, u) in env.state().uavs.iter().enumerate() {
                let moved = (u.pos - before.uavs[i].pos).norm();
                prop_assert!(moved <= sc.max_step_km(i) + 1e-9, "moved {moved}");
            }
            if r.terminated || r.truncated { break; }
        }
    }
}

#[test]
fn scripted_tactic_wins_from_the_nominal_starts_and_the_fig_13_case() {
    for sc in [fj(), fd()] {
        let steps = scripted_episode(&sc, &Situation::nominal(&sc));
        let last = steps.last().unwrap();
        assert_eq!(last.info.outcome, Some(Outcome::Success), "{}", sc.name);
    }
    let sc = fd();
    let fig13 = sit(&[[20.0, 20.0], [85.0, 95.0]], &[[55.0, 60.0]]);
    let steps = scripted_episode(&sc, &fig13);
    assert_eq!(steps.last().unwrap().info.outcome, Some(Outcome::Success));
    // The tactic of Fig. 13: the decoy is lost before the SAM is destroyed.
    let events: Vec<_> = steps.iter().flat_map(|s| s.info.events.clone()).collect();
    let decoy_lost = events
        .iter()
        .position(|e| e.kind == EventKind::UavDestroyed { uav: 1, by_sam: 0 });
    let sam_killed = events
        .iter()
        .position(|e| matches!(e.kind, EventKind::SamDestroyed { .. }));
    assert!(decoy_lost.unwrap() < sam_killed.unwrap());
}

#[test]
fn scripted_tactic_wins_from_randomised_starts() {
    for sc in [fj(), fd()] {
        for rnd in [
            Randomisation::Local { radius_km: 10.0 },
            Randomisation::Wide,
        ] {
            let mut rng = Rng::seed_from_u64(99);
            let n = 300;
            let wins = (0..n)
                .filter(|_| {
                    let s = sample_situation(&sc, rnd, &mut rng);
                    scripted_episode(&sc, &s).last().unwrap().info.outcome == Some(Outcome::Success)
                })
                .count();
            assert_eq!(wins, n, "{} {rnd:?}: {wins}/{n}", sc.name);
        }
    }
}

/// Flies every UAV radially to `dist[i]` km from the SAM and holds there.
fn loiter(sc: &Scenario, st: &State, dist: &[f64]) -> Vec<f32> {
    let s = [st.sams[0].pos.x, st.sams[0].pos.y];
    let cmds: Vec<(f64, f64)> = (0..sc.uavs.len())
        .map(|i| {
            let p = pos(st, i);
            let d = ((p[0] - s[0]).powi(2) + (p[1] - s[1]).powi(2)).sqrt();
            let toward = heading(p, s);
            if d > dist[i] + 0.05 {
                (toward, ((d - dist[i]) * 250.0).min(250.0))
            } else if st.step.is_multiple_of(2) {
                (toward, 12.5)
            } else {
                (toward + PI, 12.5)
            }
        })
        .collect();
    fly(sc, &cmds)
}

fn loiter_episode(sc: &Scenario, dist: &[f64]) -> Vec<sead_planner::sim::StepResult> {
    let mut env = Env::new(sc.clone()).unwrap();
    let d = dist.to_vec();
    sead_planner::sim::rollout(&mut env, &Situation::nominal(sc), |e, _| {
        loiter(e.scenario(), e.state(), &d)
    })
    .unwrap()
}

#[test]
fn shaped_reward_makes_loitering_worse_than_finishing() {
    for (sc, d) in [(fj(), [45.0, 45.0]), (fd(), [25.0, 25.0])] {
        let lo = loiter_episode(&sc, &d);
        assert_eq!(lo.last().unwrap().info.outcome, Some(Outcome::Truncated));
        let win = scripted_episode(&sc, &Situation::nominal(&sc));
        let (gl, gw) = (discounted(&lo, 0.995), discounted(&win, 0.995));
        assert!(
            gw > gl,
            "{}: scripted {gw} must beat loitering {gl}",
            sc.name
        );
        let (ul, uw): (f64, f64) = (
            lo.iter().map(|s| s.reward).sum(),
            win.iter().map(|s| s.reward).sum(),
        );
        assert!(uw > ul, "{}: undiscounted too: {uw} vs {ul}", sc.name);
    }
}

#[test]
fn paper_reward_pays_loitering_more_than_finishing() {
    // Recorded, not endorsed: eq. 13 / eq. 22 as printed pay a positive reward per step
    // while holding outside the SAM's range, which outweighs the +1 for success.
    for (mut sc, d) in [(fj(), [45.0, 45.0]), (fd(), [25.0, 25.0])] {
        sc.reward = RewardKind::Paper;
        let lo = loiter_episode(&sc, &d);
        let win = scripted_episode(&sc, &Situation::nominal(&sc));
        assert_eq!(win.last().unwrap().info.outcome, Some(Outcome::Success));
        let (gl, gw) = (discounted(&lo, 0.995), discounted(&win, 0.995));
        assert!(gl > gw, "{}: loitering {gl} vs scripted {gw}", sc.name);
    }
}

#[test]
fn vec_env_auto_resets_and_keeps_the_final_observation() {
    let mut sc = fj();
    sc.max_steps = 3;
    let mut venv = VecEnv::new(&sc, 4).unwrap();
    let obs0 = venv.reset(7);
    assert_eq!(obs0.len(), 4 * sc.obs_dim());
    let act = vec![0.0f32; 4 * sc.act_dim()];
    for _ in 0..2 {
        let r = venv.step(&act).unwrap();
        assert!(r.ended.is_empty());
    }
    let r = venv.step(&act).unwrap();
    assert_eq!(r.ended.len(), 4);
    assert!(r.truncated.iter().all(|&t| t) && r.terminated.iter().all(|&t| !t));
    for i in 0..4 {
        let fin = r.final_obs[i]
            .as_ref()
            .expect("final obs kept for bootstrapping");
        let next = &r.obs[i * sc.obs_dim()..(i + 1) * sc.obs_dim()];
        assert_ne!(
            fin.as_slice(),
            next,
            "obs is the new episode's first observation"
        );
    }
    // Same seed, same batch.
    let mut other = VecEnv::new(&sc, 4).unwrap();
    assert_eq!(other.reset(7), obs0);
}

#[test]
fn observation_layouts_have_the_documented_sizes() {
    let sc = fj();
    assert_eq!(sead_planner::sim::ObsLayout::Paper.dim(&sc), 6);
    assert_eq!(sc.obs_dim(), 22);
    assert_eq!(
        sead_planner::sim::ObsLayout::Markov
            .feature_names(&sc)
            .len(),
        22
    );
    let mut p = sc.clone();
    p.observation = sead_planner::sim::ObsLayout::Paper;
    let env = env_at(&p, &Situation::nominal(&p));
    assert_eq!(env.observe(), vec![0.4, 0.4, 0.3, 0.3, 0.8, 0.8]);
}

#[test]
fn clearance_fails_a_fighter_or_jammer_near_a_ready_sam_and_changes_nothing_else() {
    // The fighter steps from 42.5 km to 41.5 km of the SAM: outside its 40 km range,
    // inside a 2 km clearance.
    let f0 = [80.0 - 42.5, 80.0];
    let toward = heading(f0, SAM);
    let start = sit(&[f0, [10.0, 10.0]], &[SAM]);
    let mut sc = fj();
    sc.clearance_km = 2.0;
    let action = fly(&sc, &[(toward, 250.0), (PI, 12.5)]);
    let r = env_at(&sc, &start).step(&action).unwrap();
    assert!(r.terminated);
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Failure {
            failure: Failure::TooClose { uav: 0, by_sam: 0 }
        })
    );
    // A 1 km clearance is kept at 41.5 km: the step is the one without a clearance.
    sc.clearance_km = 1.0;
    let kept = env_at(&sc, &start).step(&action).unwrap();
    let plain = env_at(&fj(), &start).step(&action).unwrap();
    assert!(!kept.terminated);
    assert_eq!(kept.obs, plain.obs);
    assert_eq!(kept.reward, plain.reward);
    // A SAM that fires at a decoy during a step was ready during it: the fighter keeps
    // the clearance that step (20 km range, 5 km clearance; the fighter ends at 25 km).
    let mut sc = fd();
    sc.clearance_km = 5.0;
    let decoy = [80.0 - 19.5, 80.0];
    let lure = |fighter: [f64; 2]| fly(&sc, &[(heading(fighter, SAM), 250.0), (0.0, 250.0)]);
    let close = [80.0 - 25.8, 80.0];
    let mut env = env_mid(&sc, &sit(&[close, decoy], &[SAM]));
    let r = env.step(&lure(close)).unwrap();
    assert!(
        r.info
            .events
            .iter()
            .any(|e| e.kind == EventKind::UavDestroyed { uav: 1, by_sam: 0 }),
        "the SAM fired at the decoy this step"
    );
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Failure {
            failure: Failure::TooClose { uav: 0, by_sam: 0 }
        })
    );
    // A SAM busy from the step's start has no clearance: the fighter closes in while
    // it reloads after shooting the decoy.
    let fighter = [80.0 - 26.6, 80.0];
    let mut env = env_mid(&sc, &sit(&[fighter, decoy], &[SAM]));
    let r = env.step(&lure(fighter)).unwrap();
    assert!(!r.terminated, "{:?}", r.info.outcome);
    assert!(!env.state().uavs[1].alive);
    let now = pos(env.state(), 0);
    let r = env.step(&lure(now)).unwrap();
    assert!(!r.terminated, "{:?}", r.info.outcome);
    let d = (pos(env.state(), 0)[0] - SAM[0]).hypot(pos(env.state(), 0)[1] - SAM[1]);
    assert!(d < 25.0, "{d}");
    // Jamming that begins during a step leaves the unjammed range in force for part of
    // it: the fighter steps from 42.0 to 41.0 km while the jammer comes within its
    // 50 km (range 40 km, jammed 25 km; 2 km clearance).
    let mut sc = fj();
    sc.clearance_km = 2.0;
    let f0 = [80.0 - 42.0, 80.0];
    let j0 = [80.0, 80.0 - 50.5];
    let mut env = env_at(&sc, &sit(&[f0, j0], &[SAM]));
    let r = env
        .step(&fly(&sc, &[(heading(f0, SAM), 250.0), (PI / 2.0, 250.0)]))
        .unwrap();
    assert!(env.state().sams[0].jammed);
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Failure {
            failure: Failure::TooClose { uav: 0, by_sam: 0 }
        })
    );
    // Once jammed from the step's start, the jammed range counts: 41.0 to 40.0 km is
    // 15 km outside the 25 km range.
    let mut env = env_mid(
        &sc,
        &sit(&[[80.0 - 41.0, 80.0], [80.0, 80.0 - 49.0]], &[SAM]),
    );
    assert!(env.state().sams[0].jammed);
    let r = env.step(&fly(&sc, &[(0.0, 250.0), (PI, 12.5)])).unwrap();
    assert!(!r.terminated, "{:?}", r.info.outcome);
    // ... and a scenario refuses a clearance outside [0, 10] km.
    let mut sc = fj();
    sc.clearance_km = 10.5;
    assert!(sc.validate().is_err());
}

#[test]
fn a_hold_start_is_one_where_the_fighter_waits_for_its_jammer() {
    use sead_planner::sim::bound::{hold_steps, remaining_steps, HOLD_START_STEPS};
    let sc = fj();
    // Nominal: the fighter 56.6 km out flies 26.6 steps to its 30 km attack range; the
    // jammer, 70.7 km out, jams after 20.7 steps and the fighter then needs 10 more
    // from the 40 km ring: a 4.1-step wait.
    let env = env_at(&sc, &Situation::nominal(&sc));
    let hold = hold_steps(&sc, env.state());
    assert!((hold - (50.0 * 2f64.sqrt() - 50.0 + 10.0 - (40.0 * 2f64.sqrt() - 30.0))).abs() < 1e-9);
    let direct = (40.0 * 2f64.sqrt() - 30.0).max(0.0);
    assert!(
        (hold - (remaining_steps(&sc, env.state()) - direct)).abs() < 1e-9,
        "{hold}"
    );
    assert!(hold < HOLD_START_STEPS);
    // The fighter at 42 km, the jammer 95 km out: 45 steps to jam, then 10: a 43-step
    // wait, a hold start.
    let far = 80.0 - 95.0 / 2f64.sqrt();
    let env = env_at(&sc, &sit(&[[80.0 - 42.0, 80.0], [far, far]], &[SAM]));
    let hold = hold_steps(&sc, env.state());
    assert!((hold - 43.0).abs() < 1e-9, "{hold}");
    assert!(hold > HOLD_START_STEPS);
}
