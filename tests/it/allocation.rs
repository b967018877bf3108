//! The `strike` allocation level (issue 26): the proposal's pairs and SAM orders, the
//! targets re-decided by events, the `unit_target` rows about each pair's target, and
//! the planner's search over allocations, seeded, and the training starts that leave units
//! out (the mixture of package sizes).

use sead_planner::rng::Rng;
use sead_planner::sim::allocation::Allocation;
use sead_planner::sim::observation::ObsLayout;
use sead_planner::sim::unit_obs::{row_names, UNIT_ROW};
use sead_planner::sim::{Env, Package, Randomisation, Scenario, UavRole};

fn targeted(p: Package, map_km: f64) -> Scenario {
    let mut sc = Scenario::strike(p, map_km);
    sc.observation = ObsLayout::UnitTarget;
    sc.randomisation = Randomisation::Wide;
    sc
}

fn sets() -> Vec<(Package, f64)> {
    let p = |fighters, jammers, decoys, sams| Package {
        fighters,
        jammers,
        decoys,
        sams,
    };
    vec![
        (p(2, 1, 1, 2), 200.0),
        (p(3, 1, 2, 4), 200.0),
        (p(6, 2, 4, 8), 200.0),
        (p(10, 4, 8, 10), 300.0),
    ]
}

#[test]
fn the_proposal_pairs_every_support_and_deals_every_sam_once_within_the_weapons() {
    for (p, l) in sets() {
        let mut sc = targeted(p, l);
        for (seed, weapons) in [(1, None), (2, Some(2)), (3, Some(1))] {
            for u in sc.uavs.iter_mut().filter(|u| u.role == UavRole::Fighter) {
                u.weapons = weapons;
            }
            let mut env = Env::new(sc.clone()).unwrap();
            env.reset(Some(seed));
            let (st, a) = (env.state(), env.allocation().expect("proposed").clone());
            assert!(a.fits(&sc));
            let mut supports = vec![0; sc.uavs.len()];
            for (i, u) in sc.uavs.iter().enumerate() {
                let f = a.lead[i];
                assert_eq!(
                    sc.uavs[f].role,
                    UavRole::Fighter,
                    "{p:?}: UAV {i} led by {f}"
                );
                if u.role == UavRole::Fighter {
                    assert_eq!(f, i);
                } else {
                    supports[f] += 1;
                }
                if u.role != UavRole::Fighter {
                    assert!(a.order[i].is_empty());
                }
            }
            // No fighter has a second support while another has none.
            let fighters: Vec<usize> = (0..sc.uavs.len())
                .filter(|&i| sc.uavs[i].role == UavRole::Fighter)
                .collect();
            let (lo, hi) = fighters.iter().fold((usize::MAX, 0), |(lo, hi), &f| {
                (lo.min(supports[f]), hi.max(supports[f]))
            });
            assert!(hi <= lo + 1, "{p:?}: supports {supports:?}");
            let mut dealt: Vec<usize> = a.order.iter().flatten().copied().collect();
            dealt.sort();
            let n = dealt.len();
            dealt.dedup();
            assert_eq!(dealt.len(), n, "{p:?}: a SAM dealt twice");
            let cap = weapons.map_or(usize::MAX, |w| w as usize * p.fighters);
            assert_eq!(n, p.sams.min(cap), "{p:?} weapons {weapons:?}");
            for f in &fighters {
                assert!(weapons.is_none_or(|w| a.order[*f].len() <= w as usize));
            }
            for i in 0..sc.uavs.len() {
                let t = a.target(&sc, st, i).expect("a target for every unit");
                assert!(st.sams[t].alive);
            }
        }
    }
}

#[test]
fn targets_move_on_with_the_sams_and_supports_with_the_fighters() {
    let sc = targeted(sets()[1].0, 200.0);
    let mut env = Env::new(sc.clone()).unwrap();
    env.reset(Some(7));
    let a = env.allocation().unwrap().clone();
    let mut st = env.state().clone();
    let f = (0..sc.uavs.len())
        .find(|&f| sc.uavs[f].role == UavRole::Fighter && a.order[f].len() >= 2)
        .expect("4 SAMs over 3 fighters: one strikes two");
    let (first, second) = (a.order[f][0], a.order[f][1]);
    assert_eq!(a.target(&sc, &st, f), Some(first));
    st.sams[first].alive = false;
    assert_eq!(a.target(&sc, &st, f), Some(second), "on to its next SAM");
    // Its SAMs all struck: it helps at the live SAM nearest it.
    for &j in &a.order[f] {
        st.sams[j].alive = false;
    }
    let nearest = st.nearest_live_sam(st.uavs[f].pos).map(|(j, _)| j);
    assert_eq!(a.target(&sc, &st, f), nearest);
    // A support whose fighter is lost follows the nearest live armed fighter.
    let s = (0..sc.uavs.len())
        .find(|&s| a.lead[s] == f && s != f)
        .unwrap();
    st.uavs[f].alive = false;
    let new = a.leader(&sc, &st, s).unwrap();
    assert_ne!(new, f);
    assert_eq!(sc.uavs[new].role, UavRole::Fighter);
    // A fighter out of weapons leads nobody, itself included.
    let mut st = env.state().clone();
    st.uavs[f].weapons = Some(0);
    assert_eq!(a.leader(&sc, &st, f), None);
    assert_eq!(a.target(&sc, &st, f), None);
}

#[test]
fn unit_target_rows_are_about_the_pairs_target_and_unit_rows_unchanged() {
    let names = row_names();
    let at = |n: &str| names.iter().position(|x| x == n).unwrap();
    let (d0, bias) = (at("sam0_dist"), at("package_bias"));
    let (u0_present, u0_dist) = (at("uav0_present"), at("uav0_dist"));
    for (p, l) in sets() {
        let sc = targeted(p, l);
        let mut env = Env::new(sc.clone()).unwrap();
        let (obs, _) = env.reset(Some(11));
        let (st, a) = (env.state().clone(), env.allocation().unwrap().clone());
        assert_eq!(obs.len(), sc.uavs.len() * UNIT_ROW);
        for (i, row) in obs.chunks_exact(UNIT_ROW).enumerate() {
            let t = a.target(&sc, &st, i).unwrap();
            let d = (st.sams[t].pos - st.uavs[i].pos).norm() / 100.0;
            assert!(
                (row[d0] as f64 - d).abs() < 1e-5,
                "{p:?} UAV {i}: first token its target"
            );
            assert_eq!(row[bias], 1.0);
            // The nearest unit of its pair comes first among the UAVs.
            let partner = (0..sc.uavs.len())
                .filter(|&k| k != i && a.lead[k] == a.lead[i])
                .map(|k| (st.uavs[k].pos - st.uavs[i].pos).norm() / 100.0)
                .min_by(f64::total_cmp);
            if let Some(dk) = partner {
                assert_eq!(row[u0_present], 1.0);
                assert!((row[u0_dist] as f64 - dk).abs() < 1e-5, "{p:?} UAV {i}");
            }
        }
        // The same state under `unit`: the nearest SAM first, as before.
        let mut plain = sc.clone();
        plain.observation = ObsLayout::Unit;
        let mut e2 = Env::new(plain).unwrap();
        assert!(e2.allocation().is_none());
        let o2 = e2.resume(st.clone()).unwrap();
        for (i, row) in o2.chunks_exact(UNIT_ROW).enumerate() {
            let (_, d) = st.nearest_live_sam(st.uavs[i].pos).unwrap();
            assert!((row[d0] as f64 - d / 100.0).abs() < 1e-5);
        }
    }
}

#[test]
fn noisy_proposals_are_seeded_and_vary() {
    let sc = targeted(sets()[2].0, 200.0);
    let mut env = Env::new(sc.clone()).unwrap();
    env.reset(Some(5));
    let st = env.state().clone();
    let draw = |seed: u64| {
        let mut rng = Rng::seed_from_u64(seed);
        (0..8)
            .map(|_| Allocation::propose(&sc, &st, Some((&mut rng, 0.3))))
            .collect::<Vec<_>>()
    };
    assert_eq!(draw(1), draw(1));
    let distinct: std::collections::BTreeSet<String> =
        draw(1).iter().map(|a| format!("{a:?}")).collect();
    assert!(distinct.len() > 1, "the spread makes other candidates");
    assert_eq!(
        Allocation::propose(&sc, &st, None),
        Allocation::propose(&sc, &st, None)
    );
}

#[test]
fn the_planner_flies_the_best_allocation_and_plans_the_same_twice() {
    use sead_planner::planner::search::{allocate, plan_with_search, SearchOptions};
    use sead_planner::planner::{drive, Cancel};
    use sead_planner::policy::network::{ActorCritic, NetShape};
    use sead_planner::sim::randomise::sample_situation;
    use sead_planner::sim::Mission;

    let sc = targeted(sets()[1].0, 200.0);
    let mut rng = Rng::seed_from_u64(3);
    let shape = NetShape {
        hidden: vec![16, 16],
        shared: true,
    };
    let net = ActorCritic::new(
        sc.policy_obs_dim(),
        sc.policy_act_dim(),
        &shape,
        true,
        &mut rng,
    );
    let situation = sample_situation(&sc, Randomisation::Wide, &mut rng);
    let mission = Mission::new(sc.clone(), situation).unwrap();
    let opts = SearchOptions {
        candidates: 8,
        iterations: 2,
        seed: 9,
        ..SearchOptions::default()
    };
    let plan = |m: &Mission| plan_with_search(m, &net, None, &opts, &Cancel::new()).unwrap();
    let a = plan(&mission);
    assert_eq!(a.plan, plan(&mission).plan, "seeded: the same plan twice");
    // By hand: fly the candidates, take the best, and plan under it.
    let candidates = allocate::candidates(&mission, opts.seed);
    assert!(candidates.len() > 1 && candidates.len() <= allocate::ALLOCATION_CANDIDATES);
    assert_eq!(
        candidates[0],
        Allocation::propose(&sc, Env::start(&mission).0.state(), None)
    );
    let mut flights = allocate::flights(&mission, &candidates, Cancel::new());
    drive(&mut flights, &net).unwrap();
    let best = allocate::best(&flights.into_parts().0);
    let chosen = mission.with_allocation(candidates[best].clone()).unwrap();
    assert!(!allocate::applies(&chosen));
    assert_eq!(a.plan, plan(&chosen).plan);
    // An allocation that does not fit is refused.
    let mut wrong = candidates[0].clone();
    wrong.lead.pop();
    assert!(mission.with_allocation(wrong).is_none());
    let mut plain = sc.clone();
    plain.observation = ObsLayout::Unit;
    let m = Mission::new(plain, mission.situation().clone()).unwrap();
    assert!(m.with_allocation(candidates[0].clone()).is_none());
}

#[test]
fn the_package_mixture_leaves_units_out_of_training_starts_only() {
    use sead_planner::sim::vec_env::TrainingRules;
    use sead_planner::sim::VecEnv;
    let sc = targeted(sets()[1].0, 200.0);
    let rules = TrainingRules {
        package_mixture: 0.5,
        ..TrainingRules::default()
    };
    let starts = |seed: u64| {
        let mut venv = VecEnv::new(&sc, 64).unwrap().with_rules(rules.clone());
        venv.reset(seed);
        venv.envs()
            .iter()
            .map(|e| e.state().clone())
            .collect::<Vec<_>>()
    };
    let all = starts(4);
    assert_eq!(all, starts(4), "seeded");
    let (mut fewer_uavs, mut fewer_sams, mut decoy_only) = (0, 0, 0);
    for st in &all {
        let live = |r: UavRole| {
            (0..sc.uavs.len())
                .filter(|&i| st.uavs[i].alive && sc.uavs[i].role == r)
                .count()
        };
        assert!(live(UavRole::Fighter) >= 1);
        assert!(live(UavRole::Jammer) + live(UavRole::Decoy) >= 1);
        assert!(st.sams.iter().any(|s| s.alive));
        fewer_uavs += usize::from(st.uavs.iter().any(|u| !u.alive));
        fewer_sams += usize::from(st.sams.iter().any(|s| !s.alive));
        decoy_only += usize::from(live(UavRole::Jammer) == 0);
        // Nobody is jammed by a jammer left out.
        if live(UavRole::Jammer) == 0 {
            assert!(st.sams.iter().all(|s| !s.jammed));
        }
    }
    assert!(fewer_uavs > 10 && fewer_sams > 10 && decoy_only > 10);
    // Without the rule (and in planning, which never sets it) every unit starts.
    let mut venv = VecEnv::new(&sc, 16).unwrap();
    venv.reset(4);
    assert!(venv
        .envs()
        .iter()
        .all(|e| e.state().uavs.iter().all(|u| u.alive) && e.state().sams.iter().all(|s| s.alive)));
}
