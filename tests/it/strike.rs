//! The `strike` family (issue 26, `sead-model.md`): several UAVs against several SAMs on
//! the one engine — simultaneous SAM and fighter fire, one jammer covering two SAMs, a
//! decoy drawing the shot meant for a fighter, weapons running out, per-SAM
//! re-engagement, the family's lower bound and its random starts.

use std::f64::consts::PI;

use sead_planner::rng::Rng;
use sead_planner::sim::bound::remaining_steps;
use sead_planner::sim::randomise::{is_fair_start, sample_situation};
use sead_planner::sim::scenario::{STRIKE_LIMITS, STRIKE_NAMES, STRIKE_SAM_SPACING_KM};
use sead_planner::sim::sequential::{Parallel, Sequential};
use sead_planner::sim::{
    ActionFrame, Env, EventKind, Failure, Family, Outcome, Package, Randomisation, Scenario,
    Situation, StepResult, UavRole,
};

use crate::helpers::{env_at, env_mid, fly};

fn package(fighters: usize, jammers: usize, decoys: usize, sams: usize) -> Package {
    Package {
        fighters,
        jammers,
        decoys,
        sams,
    }
}

/// A strike scenario whose actions are absolute headings (so `fly` commands it).
fn strike(p: Package) -> Scenario {
    let mut sc = Scenario::strike(p, 200.0);
    sc.action_frame = ActionFrame::Absolute;
    sc
}

fn sit(uavs: &[[f64; 2]], sams: &[[f64; 2]]) -> Situation {
    Situation {
        uavs: uavs.to_vec(),
        sams: sams.to_vec(),
    }
}

fn kinds(r: &StepResult) -> Vec<EventKind> {
    r.info.events.iter().map(|e| e.kind.clone()).collect()
}

/// The step's `sam_destroyed` events.
fn destroyed(r: &StepResult) -> Vec<EventKind> {
    kinds(r)
        .into_iter()
        .filter(|k| matches!(k, EventKind::SamDestroyed { .. }))
        .collect()
}

/// Every UAV crawls east (the slowest speed: 50 m a step), so nobody's range changes
/// what it covers.
fn crawl(sc: &Scenario) -> Vec<f32> {
    fly(sc, &vec![(0.0, 1.0); sc.uavs.len()])
}

/// The five sets: (package, map side).
fn sets() -> Vec<(Package, f64)> {
    vec![
        (package(2, 1, 1, 2), 200.0),
        (package(2, 1, 2, 3), 200.0),
        (package(3, 1, 2, 4), 200.0),
        (package(6, 2, 4, 8), 200.0),
        (package(10, 4, 8, 10), 300.0),
    ]
}

#[test]
fn the_built_in_packages_and_the_limits() {
    for name in STRIKE_NAMES {
        let sc = Scenario::by_name(name).unwrap();
        sc.validate().unwrap();
        assert_eq!(sc.family, Family::Strike);
        assert_eq!(sc.package(), Package::DEFAULT);
        assert_eq!(sc.package().label(), "4v2");
        assert_eq!(sc.map_size_km, 200.0);
        assert_eq!(sc.start_margin_km, 10.0, "{name}");
        assert!(is_fair_start(&sc, &Situation::nominal(&sc)), "{name}");
    }
    assert!(Scenario::by_name("strike-fixed-wing")
        .unwrap()
        .flight
        .is_some());
    // The paper's scenarios are of the paper's family.
    assert_eq!(Scenario::fighter_jammer().family, Family::Paper);
    for (p, l) in sets() {
        let sc = Scenario::strike(p, l);
        sc.validate().unwrap();
        assert_eq!(sc.package(), p);
        let nominal = Situation::nominal(&sc);
        assert!(
            is_fair_start(&sc, &nominal),
            "{}: nominal {nominal:?}",
            p.label()
        );
    }
    // Past a limit, the problem names it.
    let too_many = |p: Package, what: &str| {
        let err = Scenario::strike(p, 200.0).validate().unwrap_err();
        assert!(err.iter().any(|e| e.contains(what)), "{err:?}");
    };
    too_many(package(STRIKE_LIMITS.fighters + 1, 0, 0, 1), "fighters");
    too_many(package(1, STRIKE_LIMITS.jammers + 1, 0, 1), "jammers");
    too_many(package(1, 0, STRIKE_LIMITS.decoys + 1, 1), "decoys");
    too_many(package(1, 0, 0, STRIKE_LIMITS.sams + 1), "SAMs");
    too_many(package(0, 1, 0, 1), "fighter");
    let mut armed_jammer = Scenario::strike(package(1, 1, 0, 1), 200.0);
    armed_jammer.uavs[1].weapons = Some(2);
    let err = armed_jammer.validate().unwrap_err();
    assert!(
        err.iter()
            .any(|e| e.contains("uavs[1]") && e.contains("jammer")),
        "{err:?}"
    );
}

#[test]
fn sams_fire_together_at_the_units_alive_when_the_phase_began() {
    // A decoy nearest to both SAMs, a fighter inside SAM 1's range but farther from it:
    // one after the other, SAM 1 would find the decoy gone and shoot the fighter; fired
    // together, both pick the decoy and the fighter lives.
    let sc = strike(package(1, 0, 1, 2));
    let sams = [[140.0, 80.0], [140.0, 120.0]];
    let fighter = [140.0, 155.0]; // 35 km from SAM 1, 75 km from SAM 0
    let decoy = [125.0, 100.0]; // 25 km from each
    let mut env = env_mid(&sc, &sit(&[fighter, decoy], &sams));
    let r = env.step(&crawl(&sc)).unwrap();
    let k = kinds(&r);
    assert!(
        k.contains(&EventKind::SamEngaged { sam: 0, uav: 1 }),
        "{k:?}"
    );
    assert!(
        k.contains(&EventKind::SamEngaged { sam: 1, uav: 1 }),
        "{k:?}"
    );
    let destroyed: Vec<_> = k
        .iter()
        .filter(|e| matches!(e, EventKind::UavDestroyed { .. }))
        .collect();
    assert_eq!(
        destroyed,
        [&EventKind::UavDestroyed { uav: 1, by_sam: 0 }],
        "destroyed once, by the first SAM"
    );
    assert!(env.state().uavs[0].alive, "the fighter was not picked");
    assert!(
        env.state().sams.iter().all(|s| s.cooldown == 10),
        "both fired"
    );
    assert_eq!(r.info.outcome, None, "the decoy is expendable");

    // Two SAMs, two fighters, each in one SAM's range: both shot in the same step; the
    // failure names the first by SAM index.
    let sc = strike(package(2, 0, 0, 2));
    let mut env = env_mid(&sc, &sit(&[[101.0, 80.0], [101.0, 120.0]], &sams));
    let r = env.step(&crawl(&sc)).unwrap();
    assert!(env.state().uavs.iter().all(|u| !u.alive));
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Failure {
            failure: Failure::ShotDown { uav: 0, by_sam: 0 }
        })
    );
}

#[test]
fn one_jammer_covers_two_sams() {
    let sc = strike(package(1, 1, 0, 2));
    let sams = [[140.0, 80.0], [140.0, 120.0]];
    // The jammer steps to within 50 km of both (from 50.4 km), the fighter is far.
    let jammer = [140.0 - 46.3, 100.0];
    let mut env = env_at(&sc, &sit(&[[20.0, 100.0], jammer], &sams));
    assert!(env.state().sams.iter().all(|s| !s.jammed));
    let r = env.step(&fly(&sc, &[(PI, 250.0), (0.0, 250.0)])).unwrap();
    let k = kinds(&r);
    assert!(k.contains(&EventKind::JammingOn { sam: 0 }), "{k:?}");
    assert!(k.contains(&EventKind::JammingOn { sam: 1 }), "{k:?}");
    let (st, spec) = (env.state(), &env.scenario().sams);
    assert!(st
        .sams
        .iter()
        .zip(spec)
        .all(|(s, sp)| s.current_range(sp) == 25.0));
}

#[test]
fn a_decoy_draws_the_shot_meant_for_a_fighter_and_the_fighter_strikes_while_it_reloads() {
    let sc = strike(package(1, 0, 1, 1));
    let sam = [140.0, 100.0];
    // Both step inside the 40 km range together; the decoy is nearer.
    let fighter = [140.0 - 40.5, 100.0];
    let decoy = [140.0, 100.0 - 40.3];
    let mut env = env_at(&sc, &sit(&[fighter, decoy], &[sam]));
    let r = env
        .step(&fly(&sc, &[(0.0, 250.0), (PI / 2.0, 250.0)]))
        .unwrap();
    assert!(kinds(&r).contains(&EventKind::UavDestroyed { uav: 1, by_sam: 0 }));
    assert!(env.state().uavs[0].alive);
    // 39.5 km out, the fighter needs 10 steps to its 30 km attack range: the SAM is
    // busy for exactly those 10.
    let mut last = r;
    for _ in 0..10 {
        last = env.step(&fly(&sc, &[(0.0, 250.0), (0.0, 250.0)])).unwrap();
        if last.terminated {
            break;
        }
    }
    assert!(kinds(&last).contains(&EventKind::SamDestroyed { sam: 0, by_uav: 0 }));
    assert_eq!(last.info.outcome, Some(Outcome::Success));
    assert_eq!(env.state().step, 11);
}

/// A jammer 41 km from two SAMs jams both (to 25 km); a fighter 26.9 km from each is
/// outside their jammed ranges and inside its 30 km attack range of both.
fn two_sams_in_reach(weapons: Option<u32>) -> Env {
    let mut sc = strike(package(1, 1, 0, 2));
    sc.uavs[0].weapons = weapons;
    let sams = [[140.0, 90.0], [140.0, 110.0]];
    env_mid(&sc, &sit(&[[115.0, 100.0], [100.0, 100.0]], &sams))
}

#[test]
fn a_fighter_destroys_the_nearest_sam_in_reach_one_per_step() {
    let mut env = two_sams_in_reach(None);
    let sc = env.scenario().clone();
    // Crawling east keeps the two at one distance: the tie goes to SAM 0.
    let r = env.step(&crawl(&sc)).unwrap();
    assert_eq!(
        destroyed(&r),
        [EventKind::SamDestroyed { sam: 0, by_uav: 0 }]
    );
    assert_eq!(r.info.outcome, None);
    let r = env.step(&crawl(&sc)).unwrap();
    assert!(kinds(&r).contains(&EventKind::SamDestroyed { sam: 1, by_uav: 0 }));
    assert_eq!(r.info.outcome, Some(Outcome::Success));
}

#[test]
fn weapons_run_out_and_a_sam_picked_twice_costs_one() {
    // One weapon against two SAMs: the first strike leaves none for the second.
    let mut env = two_sams_in_reach(Some(1));
    let sc = env.scenario().clone();
    let r = env.step(&crawl(&sc)).unwrap();
    assert!(kinds(&r).contains(&EventKind::SamDestroyed { sam: 0, by_uav: 0 }));
    assert_eq!(env.state().uavs[0].weapons, Some(0));
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Failure {
            failure: Failure::OutOfWeapons
        })
    );
    assert_eq!(Failure::OutOfWeapons.uav(), None);
    assert_eq!(Failure::OutOfWeapons.reason().as_str(), "out_of_weapons");

    // A fighter without weapons does not fire (and the mission is over at once).
    let mut env = two_sams_in_reach(Some(0));
    let r = env.step(&crawl(&sc)).unwrap();
    assert!(!kinds(&r)
        .iter()
        .any(|k| matches!(k, EventKind::SamDestroyed { .. })));
    assert!(env.state().sams.iter().all(|s| s.alive));
    assert_eq!(
        r.info.outcome,
        Some(Outcome::Failure {
            failure: Failure::OutOfWeapons
        })
    );

    // Two fighters pick one SAM in the same step: only the lower index spends a weapon.
    let mut sc = strike(package(2, 1, 0, 2));
    sc.uavs[0].weapons = Some(2);
    sc.uavs[1].weapons = Some(2);
    let sams = [[140.0, 90.0], [140.0, 150.0]];
    let mut env = env_mid(
        &sc,
        &sit(&[[115.0, 95.0], [115.0, 85.0], [100.0, 100.0]], &sams),
    );
    let r = env.step(&crawl(&sc)).unwrap();
    assert_eq!(
        destroyed(&r),
        [EventKind::SamDestroyed { sam: 0, by_uav: 0 }]
    );
    let w: Vec<_> = env.state().uavs.iter().map(|u| u.weapons).collect();
    assert_eq!(w, [Some(1), Some(2), None]);
    assert_eq!(r.info.outcome, None, "3 weapons left for 1 SAM");
}

#[test]
fn each_sam_reloads_in_its_own_time() {
    let mut sc = strike(package(1, 0, 2, 2));
    sc.sams[1].reengage_steps = Some(3);
    sc.validate().unwrap();
    let sams = [[140.0, 60.0], [140.0, 140.0]];
    // A decoy inside each SAM's range; the fighter far away.
    let mut env = env_mid(
        &sc,
        &sit(&[[20.0, 100.0], [140.0, 95.0], [140.0, 105.0]], &sams),
    );
    env.step(&crawl(&sc)).unwrap();
    let cd: Vec<u32> = env.state().sams.iter().map(|s| s.cooldown).collect();
    assert_eq!(cd, [10, 3]);
    let mut ready_at = None;
    for _ in 0..5 {
        let r = env.step(&crawl(&sc)).unwrap();
        if kinds(&r).contains(&EventKind::SamReady { sam: 1 }) {
            ready_at = Some(env.state().step);
        }
        assert!(!kinds(&r).contains(&EventKind::SamReady { sam: 0 }));
    }
    assert_eq!(ready_at, Some(4), "busy for steps 2 to 4");
}

#[test]
fn the_familys_bound_is_the_paper_s_for_one_fighter_and_one_jammer_and_the_worst_sam_s() {
    // The paper's fighter-jammer, counted with the strike family's formula, gives the
    // paper's bound on every start (the formulas agree there).
    let paper = Scenario::fighter_jammer();
    let mut as_strike = paper.clone();
    as_strike.family = Family::Strike;
    let mut rng = Rng::seed_from_u64(26);
    for _ in 0..300 {
        let s = sample_situation(&paper, Randomisation::Wide, &mut rng);
        let (a, b) = (env_at(&paper, &s), env_at(&as_strike, &s));
        let (pa, pb) = (
            remaining_steps(&paper, a.state()),
            remaining_steps(&as_strike, b.state()),
        );
        assert!((pa - pb).abs() < 1e-9, "{s:?}: {pa} against {pb}");
    }
    // Two SAMs, each with its own fighter and jammer support already on: the bound is
    // the farther fighter's flight to its attack range.
    let sc = strike(package(2, 1, 0, 2));
    let sams = [[140.0, 60.0], [140.0, 140.0]];
    let env = env_mid(
        &sc,
        &sit(
            &[[140.0 - 35.0, 60.0], [140.0 - 45.0, 140.0], [115.0, 100.0]],
            &sams,
        ),
    );
    assert!(env.state().sams.iter().all(|s| s.jammed));
    assert!((remaining_steps(&sc, env.state()) - 15.0).abs() < 1e-9);
    // Mid-mission, a fighter inside the ring of a jammed SAM needs only its own leg:
    // 35 km out, 5 steps to its 30 km attack range (each SAM's term on its own).
    let one = strike(package(1, 1, 0, 1));
    let env = env_mid(
        &one,
        &sit(&[[140.0 - 35.0, 60.0], [115.0, 100.0]], &[sams[0]]),
    );
    assert!(env.state().sams[0].jammed);
    assert!((remaining_steps(&one, env.state()) - 5.0).abs() < 1e-9);
    // Not yet jammed, it waits for the jammer (8 km from its 50 km) and then flies its
    // last 10 km: 18 steps.
    let env = env_mid(
        &one,
        &sit(&[[140.0 - 45.0, 60.0], [140.0 - 58.0, 60.0]], &[sams[0]]),
    );
    assert!(!env.state().sams[0].jammed);
    assert!((remaining_steps(&one, env.state()) - 18.0).abs() < 1e-9);
    // Without support, a 40 km SAM cannot be struck from 30 km: no finite bound.
    let sc = strike(package(1, 0, 0, 1));
    let env = env_at(&sc, &sit(&[[20.0, 100.0]], &[[140.0, 100.0]]));
    assert!(remaining_steps(&sc, env.state()).is_infinite());
}

#[test]
fn random_starts_follow_the_familys_rules_for_every_set() {
    for (p, l) in sets() {
        let sc = Scenario::strike(p, l);
        for rnd in [
            Randomisation::Wide,
            Randomisation::Local { radius_km: 10.0 },
        ] {
            let mut rng = Rng::seed_from_u64(7);
            let mut again = Rng::seed_from_u64(7);
            for _ in 0..100 {
                let s = sample_situation(&sc, rnd, &mut rng);
                assert_eq!(s, sample_situation(&sc, rnd, &mut again), "seeded");
                assert!(is_fair_start(&sc, &s), "{}: {s:?}", p.label());
                assert_ne!(s, Situation::nominal(&sc), "drawn, not the fallback");
                for (i, u) in s.uavs.iter().enumerate() {
                    for (q, spec) in s.sams.iter().zip(&sc.sams) {
                        let d = (u[0] - q[0]).hypot(u[1] - q[1]);
                        assert!(d >= spec.range_km + 10.0, "uavs[{i}] {d} km from a SAM");
                    }
                    if rnd == Randomisation::Wide {
                        assert!(u[0] <= l / 3.0, "uavs[{i}] in the west third");
                    }
                }
                if rnd == Randomisation::Wide {
                    for (j, q) in s.sams.iter().enumerate() {
                        assert!(q[0] >= l / 2.0, "sams[{j}] in the east half");
                        for r in &s.sams[..j] {
                            assert!((q[0] - r[0]).hypot(q[1] - r[1]) >= STRIKE_SAM_SPACING_KM);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn random_strike_episodes_are_seeded_and_end_well_formed() {
    let mut sc = Scenario::strike(package(10, 4, 8, 10), 300.0);
    sc.randomisation = Randomisation::Wide;
    let run = |seed: u64| {
        let mut env = Env::new(sc.clone()).unwrap();
        let mut rng = Rng::seed_from_u64(seed);
        env.reset(Some(seed));
        let mut trace = Vec::new();
        loop {
            let a: Vec<f32> = (0..sc.act_dim())
                .map(|_| rng.range(-1.0, 1.0) as f32)
                .collect();
            let r = env.step(&a).unwrap();
            trace.push((
                r.obs.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                r.reward.to_bits(),
            ));
            assert!(r.obs.iter().all(|x| x.is_finite()));
            if r.terminated || r.truncated {
                return (trace, r.info.outcome);
            }
        }
    };
    let mut outcomes = std::collections::BTreeSet::new();
    for seed in 0..5 {
        let (a, outcome) = run(seed);
        outcomes.insert(format!("{outcome:?}"));
        assert_eq!((a, outcome), run(seed), "bit for bit");
    }
    assert!(
        !outcomes.iter().any(|o| o.contains("Success")),
        "random actions do not win a 22v10: {outcomes:?}"
    );
    // The roles are as asked, in order: fighters, jammers, decoys.
    let roles: Vec<UavRole> = sc.uavs.iter().map(|u| u.role).collect();
    assert_eq!(roles.iter().filter(|r| **r == UavRole::Decoy).count(), 8);
    assert!(roles.windows(2).all(|w| w[0] as u8 <= w[1] as u8));
}

/// Success rate and mean steps of the sequential baseline on `n` starts of `sc`.
fn sequential_on(sc: &Scenario, rnd: Randomisation, n: u64) -> (f64, f64, f64, Vec<String>) {
    baseline_on(sc, rnd, n, false)
}

/// As [`sequential_on`], for the sequential baseline or (`parallel`) the greedy one.
fn baseline_on(
    sc: &Scenario,
    rnd: Randomisation,
    n: u64,
    parallel: bool,
) -> (f64, f64, f64, Vec<String>) {
    let (mut wins, mut steps, mut bound, mut fails) = (0, 0.0, 0.0, Vec::new());
    for seed in 0..n {
        let mut rng = Rng::seed_from_u64(1000 + seed);
        let s = sample_situation(sc, rnd, &mut rng);
        let mut env = env_at(sc, &s);
        let b = remaining_steps(sc, env.state());
        let base = Sequential::new(env.state());
        let mut greedy = Parallel::default();
        loop {
            let a = if parallel {
                greedy.action(sc, env.state())
            } else {
                base.action(sc, env.state())
            };
            let r = env.step(&a).unwrap();
            if r.terminated || r.truncated {
                match r.info.outcome {
                    Some(Outcome::Success) => {
                        let t = env.state().step as f64;
                        assert!(t >= b - 1e-9, "{s:?}: {t} steps beat the bound {b}");
                        wins += 1;
                        steps += env.state().step as f64;
                        bound += b;
                    }
                    o => fails.push(format!("{o:?}")),
                }
                break;
            }
        }
    }
    let w = wins.max(1) as f64;
    (wins as f64 / n as f64, steps / w, bound / w, fails)
}

#[test]
fn the_hand_baselines_win_every_set_and_no_success_beats_the_bound() {
    for (p, l) in sets() {
        let sc = Scenario::strike(p, l);
        let (rate, steps, bound, fails) = sequential_on(&sc, Randomisation::Wide, 40);
        assert!(rate >= 0.95, "{}: {rate} ({fails:?})", p.label());
        // The greedy pairs work in parallel: shorter missions, most of them won.
        let (g_rate, g_steps, _, g_fails) = baseline_on(&sc, Randomisation::Wide, 40, true);
        assert!(
            g_rate >= 0.85,
            "{} parallel: {g_rate} ({g_fails:?})",
            p.label()
        );
        assert!(
            g_steps < steps,
            "{}: parallel {g_steps} against {steps}",
            p.label()
        );
        assert!(
            steps > bound,
            "{}: {steps} steps against a bound of {bound}",
            p.label()
        );
        // The nominal package too.
        let mut env = env_at(&sc, &Situation::nominal(&sc));
        let base = Sequential::new(env.state());
        let order = base.order.clone();
        let mut struck = Vec::new();
        let outcome = loop {
            let r = env.step(&base.action(&sc, env.state())).unwrap();
            for e in &r.info.events {
                if let EventKind::SamDestroyed { sam, .. } = e.kind {
                    struck.push(sam);
                }
            }
            if r.terminated || r.truncated {
                break r.info.outcome;
            }
        };
        assert_eq!(outcome, Some(Outcome::Success), "{} nominal", p.label());
        assert_eq!(struck, order, "{}: one at a time, in its order", p.label());
    }
    // Without a jammer, each SAM is opened by a decoy crossing the ring with a fighter.
    let sc = Scenario::strike(package(2, 0, 2, 2), 200.0);
    let (rate, _, _, fails) = sequential_on(&sc, Randomisation::Wide, 40);
    assert!(rate >= 0.95, "decoys only: {rate} ({fails:?})");
}
