//! Issue 12's switches for learning without the scripted tactic: the `sam_relative`
//! action frame (layout `v2`), the `ego` observation, the training-only episode rules,
//! and search-guided training.

use std::f64::consts::PI;

use sead_planner::planner::{plan, Scripted};
use sead_planner::policy::contract::{keys, ContractError, PolicyMeta};
use sead_planner::policy::OnnxPolicy;
use sead_planner::rng::Rng;
use sead_planner::sim::action::{action_for, command_for, wrap_pi};
use sead_planner::sim::randomise::sample_situation;
use sead_planner::sim::vec_env::{unwinnable, TrainingRules};
use sead_planner::sim::{
    ActionFrame, Env, ObsLayout, Outcome, Randomisation, Scenario, Situation, VecEnv,
};
use sead_planner::train::config::TrainRandomisation;
use sead_planner::train::run::train;
use sead_planner::train::{write_model, Algorithm, TrainConfig, TrainerState};

use crate::helpers::{env_at, env_mid, fly, ort_env};

fn relative(mut sc: Scenario) -> Scenario {
    sc.action_frame = ActionFrame::SamRelative;
    sc
}

fn sit(uavs: &[[f64; 2]], sams: &[[f64; 2]]) -> Situation {
    Situation {
        uavs: uavs.to_vec(),
        sams: sams.to_vec(),
    }
}

#[test]
fn a_relative_heading_of_zero_flies_at_the_nearest_live_sam() {
    let sc = relative(Scenario::fighter_decoy());
    let env = env_at(&sc, &sit(&[[10.0, 10.0], [90.0, 20.0]], &[[50.0, 50.0]]));
    let c = command_for(&sc, env.state(), 0, 0.0, 1.0);
    assert!(
        (c.heading_rad - PI / 4.0).abs() < 1e-12,
        "{}",
        c.heading_rad
    );
    assert_eq!(c.speed_mps, 250.0);
    // 0.5 turns left of the bearing by 90°, ±1 flies straight away.
    let c = command_for(&sc, env.state(), 1, 0.5, -1.0);
    let bearing = (50.0f64 - 20.0).atan2(50.0 - 90.0);
    assert!((c.heading_rad - wrap_pi(bearing + PI / 2.0)).abs() < 1e-12);
    let away = command_for(&sc, env.state(), 1, 1.0, 0.0).heading_rad;
    assert!((wrap_pi(away - bearing).abs() - PI).abs() < 1e-12);
    // The absolute frame is the paper's: 0 is east wherever the SAM is.
    let abs = Scenario::fighter_decoy();
    assert_eq!(command_for(&abs, env.state(), 0, 0.0, 1.0).heading_rad, 0.0);
}

#[test]
fn action_for_inverts_command_for_in_both_frames() {
    let mut rng = Rng::seed_from_u64(12);
    for frame in [ActionFrame::Absolute, ActionFrame::SamRelative] {
        let mut sc = Scenario::fighter_jammer();
        sc.action_frame = frame;
        for _ in 0..200 {
            let s = sample_situation(&sc, Randomisation::Wide, &mut rng);
            let env = env_at(&sc, &s);
            let (h, v) = (rng.range(-PI, PI), rng.range(12.5, 250.0));
            for uav in 0..2 {
                let a = action_for(&sc, env.state(), uav, h, v);
                let c = command_for(&sc, env.state(), uav, a[0], a[1]);
                assert!(wrap_pi(c.heading_rad - h).abs() < 1e-5, "{frame:?}");
                assert!((c.speed_mps - v).abs() < 1e-3);
            }
        }
    }
}

#[test]
fn the_scripted_tactic_flies_the_same_plan_in_either_frame() {
    let mut rng = Rng::seed_from_u64(7);
    for sc in [Scenario::fighter_jammer(), Scenario::fighter_decoy()] {
        for _ in 0..40 {
            let s = sample_situation(&sc, Randomisation::Wide, &mut rng);
            let a = plan(&sc, &s, &Scripted).unwrap();
            let b = plan(&relative(sc.clone()), &s, &Scripted).unwrap();
            assert_eq!(a.outcome, b.outcome, "{}", sc.name);
            assert_eq!(a.steps, b.steps, "{}", sc.name);
            let worst = a
                .tracks
                .iter()
                .zip(&b.tracks)
                .flat_map(|(ta, tb)| ta.iter().zip(tb))
                .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
                .fold(0.0, f64::max);
            // The frames differ by rounding only: actions are f32, so a heading is good
            // to ~1e-7 rad, ~0.1 mm per 1 km step, whichever way it is measured.
            assert!(worst < 1e-4, "{}: tracks differ by {worst} km", sc.name);
        }
    }
}

#[test]
fn the_ego_observation_has_no_compass() {
    // With the SAM at the map's centre a quarter turn maps the map onto itself, so
    // every feature, the edge rays too, must be unchanged.
    let mut rng = Rng::seed_from_u64(3);
    for base in [Scenario::fighter_jammer(), Scenario::fighter_decoy()] {
        let mut sc = relative(base);
        sc.observation = ObsLayout::Ego;
        for layout in [ObsLayout::Paper, ObsLayout::Markov, ObsLayout::Ego] {
            assert_eq!(layout.feature_names(&sc).len(), layout.dim(&sc));
        }
        let c = [50.0, 50.0];
        for _ in 0..50 {
            let uavs: Vec<[f64; 2]> = (0..2)
                .map(|_| [rng.range(1.0, 99.0), rng.range(1.0, 99.0)])
                .collect();
            let obs0 = env_mid(&sc, &sit(&uavs, &[c])).observe();
            for quarter in 1..4 {
                let a = quarter as f64 * PI / 2.0;
                let turned: Vec<[f64; 2]> = uavs
                    .iter()
                    .map(|p| {
                        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
                        [
                            c[0] + dx * a.cos() - dy * a.sin(),
                            c[1] + dx * a.sin() + dy * a.cos(),
                        ]
                    })
                    .collect();
                let obs = env_mid(&sc, &sit(&turned, &[c])).observe();
                for (k, (x, y)) in obs0.iter().zip(&obs).enumerate() {
                    assert!(
                        (x - y).abs() < 1e-5,
                        "{}: {} changed by a quarter turn: {x} vs {y}",
                        sc.name,
                        ObsLayout::Ego.feature_names(&sc)[k]
                    );
                }
            }
        }
    }
}

#[test]
fn a_model_in_the_relative_frame_is_read_and_an_unknown_action_layout_refused() {
    let mut sc = relative(Scenario::fighter_decoy());
    sc.observation = ObsLayout::Ego;
    let meta = PolicyMeta::for_scenario(&sc, "m", "fixture");
    assert!(meta.action_layout.starts_with("v2:fighter.heading_to_sam,"));
    let props: std::collections::BTreeMap<_, _> = meta.to_props().into_iter().collect();
    let read = PolicyMeta::from_props(&props).unwrap();
    let played = read.scenario().unwrap();
    assert_eq!(played.action_frame, ActionFrame::SamRelative);
    assert_eq!(played.observation, ObsLayout::Ego);

    let mut props = props;
    props.insert(
        keys::ACTION_LAYOUT.into(),
        "v7:fighter.heading,fighter.speed,decoy.heading,decoy.speed".into(),
    );
    let err = PolicyMeta::from_props(&props).unwrap_err();
    assert!(matches!(err, ContractError::UnknownActionLayout(_)));
    assert!(err.to_string().contains("unknown version"), "{err}");
}

/// The decoy scenario after the decoy has drawn the SAM's shot: `cooldown` steps of
/// reload left, the fighter `gap` km outside its attack range.
fn decoy_spent(cooldown: u32, gap: f64) -> Env {
    let sc = Scenario::fighter_decoy();
    let mut env = env_mid(
        &sc,
        &sit(&[[80.0 - 20.0 - gap, 80.0], [80.0, 70.0]], &[[80.0, 80.0]]),
    );
    let mut st = env.state().clone();
    st.uavs[1].alive = false;
    st.sams[0].cooldown = cooldown;
    env.resume(st).unwrap();
    env
}

#[test]
fn unwinnable_means_no_action_sequence_wins() {
    let sc = Scenario::fighter_decoy();
    assert!(unwinnable(&sc, decoy_spent(0, 3.0).state()));
    assert!(!unwinnable(&sc, decoy_spent(4, 3.0).state()));
    // Ready SAM, no decoy: 300 random action sequences, none succeeds.
    let mut rng = Rng::seed_from_u64(1);
    for _ in 0..300 {
        let mut env = decoy_spent(0, rng.range(0.1, 10.0));
        for _ in 0..60 {
            let a: Vec<f32> = (0..4).map(|_| rng.range(-1.0, 1.0) as f32).collect();
            let r = env.step(&a).unwrap();
            assert_ne!(r.info.outcome, Some(Outcome::Success));
            if r.terminated {
                break;
            }
        }
    }
    // While the SAM reloads the fighter can still dash in and win.
    let mut env = decoy_spent(4, 1.5);
    let r1 = env.step(&fly(&sc, &[(0.0, 250.0), (0.0, 12.5)])).unwrap();
    let r2 = env.step(&fly(&sc, &[(0.0, 250.0), (0.0, 12.5)])).unwrap();
    assert!(r1.info.outcome.is_none());
    assert_eq!(r2.info.outcome, Some(Outcome::Success));
    // A live jammer brings the fighter-jammer SAM within reach: never unwinnable.
    let fj = Scenario::fighter_jammer();
    let env = env_at(&fj, &Situation::nominal(&fj));
    assert!(!unwinnable(&fj, env.state()));
}

#[test]
fn training_rules_cut_unwinnable_episodes_short_and_pay_failure_exactly() {
    let mut fd = Scenario::fighter_decoy();
    fd.randomisation = Randomisation::None;
    let venv_with = |rules: TrainingRules| {
        let mut venv = VecEnv::new(&fd, 1).unwrap().with_rules(rules);
        venv.reset(0);
        venv
    };
    // From the nominal start the decoy dashes in and is shot while the fighter creeps
    // away: once the SAM has reloaded the mission cannot be won.
    let spend_decoy = |rules: TrainingRules| {
        let mut venv = venv_with(rules);
        for step in 0..200 {
            let st = venv.envs()[0].state().clone();
            let to_sam = |i: usize| {
                let d = st.sams[0].pos - st.uavs[i].pos;
                d.y.atan2(d.x)
            };
            let a = fly(&fd, &[(to_sam(0) + PI, 12.5), (to_sam(1), 250.0)]);
            let r = venv.step(&a).unwrap();
            if let Some(e) = r.ended.first() {
                return Some((step, r.rewards[0], r.terminated[0], e.clone()));
            }
        }
        None
    };
    assert_eq!(
        spend_decoy(TrainingRules::default()),
        None,
        "without the rule the episode flies on"
    );
    let (_, reward, terminated, end) = spend_decoy(TrainingRules {
        exact_failure: false,
        stop_unwinnable: true,
        step_cost: 0.0,
        potential_shaping: false,
        package_mixture: 0.0,
    })
    .expect("the episode was cut short");
    assert!(end.cut_short && terminated);
    assert_eq!(reward, -1.0);
    assert_eq!(end.outcome, Outcome::Truncated);

    // Exact failure: the fighter flies into the SAM's range alone.
    let lone = |rules: TrainingRules| {
        let mut venv = venv_with(rules);
        loop {
            let st = venv.envs()[0].state().clone();
            let d = st.sams[0].pos - st.uavs[0].pos;
            let a = fly(&fd, &[(d.y.atan2(d.x), 250.0), (PI, 12.5)]);
            let r = venv.step(&a).unwrap();
            if !r.ended.is_empty() {
                return r.rewards[0];
            }
        }
    };
    let shaped = lone(TrainingRules::default());
    let exact = lone(TrainingRules {
        exact_failure: true,
        stop_unwinnable: false,
        step_cost: 0.0,
        potential_shaping: false,
        package_mixture: 0.0,
    });
    assert_eq!(exact, -1.0);
    assert!(
        shaped > -0.95 && shaped < -0.5,
        "shaped failure pays {shaped}"
    );
}

fn exit_config() -> TrainConfig {
    let mut c = TrainConfig::for_algorithm(Algorithm::Ppo);
    c.scenario = "fighter-decoy".into();
    c.observation = ObsLayout::Ego;
    c.action_frame = ActionFrame::SamRelative;
    c.randomisation = TrainRandomisation::Local;
    c.init_log_std = -2.0;
    c.log_std_max = -1.0;
    c.rules = TrainingRules {
        exact_failure: true,
        stop_unwinnable: true,
        step_cost: 0.0,
        potential_shaping: false,
        package_mixture: 0.0,
    };
    c.total_steps = 4 * 1024;
    c.eval_every = 2;
    c.eval_episodes = 10;
    c.keep_best = true;
    c.checkpoint_every = 0;
    c.exit.every = 2;
    c.exit.starts = 6;
    c.exit.candidates = 32;
    c.exit.iterations = 4;
    c
}

#[test]
fn search_guided_training_labels_what_the_search_solves_and_is_deterministic() {
    let cfg = exit_config();
    let (d1, d2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let a = train(TrainerState::new(cfg.clone()).unwrap(), d1.path(), false).unwrap();
    let ex = a.exit.as_ref().expect("search rounds ran");
    assert_eq!(ex.drawn, 2 * 6, "two search rounds of six starts");
    assert!(ex.searched > 0, "an untrained policy fails some starts");
    assert!(ex.solved > 0, "the search solves some of them");
    let n = ex.len(a.net.obs_dim);
    assert!(n > 0 && ex.actions.len() == n * a.net.act_dim);
    assert!(ex.actions.iter().all(|v| (-1.0..=1.0).contains(v)));
    // Replaying every buffered action sequence is not possible without its start,
    // but the buffer's observations are the environment's: finite and of its layout.
    assert!(ex.obs.iter().all(|v| v.is_finite()));
    let best = a.best.as_ref().expect("kept the best evaluated network");
    assert!(best.round == 2 || best.round == 4);
    let metrics = std::fs::read_to_string(d1.path().join("metrics.csv")).unwrap();
    let header: Vec<&str> = metrics.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "exit/imitation_loss")
        .expect("an imitation-loss column");
    assert!(header.contains(&"exit/solved"));
    assert!(
        metrics.lines().skip(1).any(|l| l
            .split(',')
            .nth(col)
            .is_some_and(|v| v.parse::<f64>().is_ok())),
        "some round ran supervised steps on the buffer"
    );

    let b = train(TrainerState::new(cfg).unwrap(), d2.path(), false).unwrap();
    let bits = |s: &TrainerState| -> Vec<u32> {
        s.net
            .param_slices()
            .concat()
            .iter()
            .map(|x| x.to_bits())
            .collect()
    };
    assert_eq!(bits(&a), bits(&b), "search-guided training is seeded too");
    assert_eq!(
        sead_planner::train::artifact::algorithm_name(&a.cfg),
        "ppo+exit"
    );
}

#[test]
fn a_model_of_the_new_layouts_exports_and_plans_the_same_through_ort() {
    let mut cfg = exit_config();
    cfg.total_steps = 2 * 1024;
    let dir = tempfile::tempdir().unwrap();
    let st = train(TrainerState::new(cfg).unwrap(), dir.path(), false).unwrap();
    let path = dir.path().join("model.onnx");
    write_model(&path, "ego-test", &st, None).unwrap();
    let card = std::fs::read_to_string(path.with_extension("md")).unwrap();
    assert!(card.contains("`ppo+exit`") && card.contains("action frame `sam_relative`"));
    let policy = OnnxPolicy::load(ort_env(), &path, 1).unwrap();
    assert_eq!(policy.meta().algorithm, "ppo+exit");
    let sc = policy.scenario().clone();
    assert_eq!(sc.action_frame, ActionFrame::SamRelative);
    assert_eq!(sc.observation, ObsLayout::Ego);
    let net = st.final_net();
    let mut rng = Rng::seed_from_u64(5);
    for _ in 0..10 {
        let s = sample_situation(&sc, Randomisation::Wide, &mut rng);
        let a = plan(&sc, &s, &net).unwrap();
        let b = plan(&sc, &s, &policy).unwrap();
        assert_eq!((a.outcome.clone(), a.steps), (b.outcome, b.steps));
        assert_eq!(a.tracks.len(), b.tracks.len());
    }
}

#[test]
fn schedules_stop_at_their_floors_and_the_noise_at_its_ceiling() {
    let mut c = TrainConfig {
        lr_floor: 0.1,
        clip_floor: 0.25,
        ..TrainConfig::default()
    };
    assert_eq!(c.lr_at(1.0), c.lr);
    assert!((c.lr_at(0.5) - 0.5 * c.lr).abs() < 1e-15);
    assert!((c.lr_at(0.01) - 0.1 * c.lr).abs() < 1e-15);
    assert!((c.clip_at(0.0) - 0.25 * c.clip).abs() < 1e-15);
    c.tricks.lr_decay = false;
    assert_eq!(c.lr_at(0.01), c.lr);
    // The paper's defaults decay to 0.
    let d = TrainConfig::default();
    assert_eq!(d.lr_at(0.0), 0.0);
    assert_eq!(d.clip_at(0.0), 0.0);
    // A start above the ceiling is refused by name.
    c.init_log_std = 0.0;
    c.log_std_max = -1.0;
    assert!(c.validate().unwrap_err().contains("log_std_max"));
    // The speed outputs start where `init_speed` says, the headings at 0.
    let st = TrainerState::new(TrainConfig {
        init_speed: 1.0,
        ..TrainConfig::default()
    })
    .unwrap();
    assert_eq!(st.net.mu_head.b, vec![0.0, 1.0, 0.0, 1.0]);
    // A trained run never exceeds its ceiling.
    let mut cfg = exit_config();
    cfg.exit.every = 0;
    cfg.init_log_std = -1.05;
    cfg.total_steps = 3 * 1024;
    let dir = tempfile::tempdir().unwrap();
    let st = train(TrainerState::new(cfg).unwrap(), dir.path(), false).unwrap();
    assert!(
        st.net.log_std.iter().all(|&l| l <= -1.0),
        "{:?}",
        st.net.log_std
    );
}

#[test]
fn distilling_the_search_alone_learns_to_win_and_then_keeps_the_wins() {
    // No reinforcement-learning update: only the search's labels move the network.
    let mut cfg = exit_config();
    cfg.scenario = "fighter-jammer".into();
    cfg.randomisation = TrainRandomisation::None;
    cfg.rl = false;
    cfg.keep_best = false;
    cfg.eval_every = 0;
    cfg.total_steps = 10 * 1024;
    cfg.exit.every = 1;
    cfg.exit.starts = 2;
    cfg.exit.anchor = true;
    cfg.exit.minibatches = 64;
    cfg.exit.lr = 1e-3;
    let dir = tempfile::tempdir().unwrap();
    let before = TrainerState::new(cfg.clone()).unwrap();
    let sc = sead_planner::train::config::base_scenario(&cfg).unwrap();
    let nominal = sead_planner::sim::Situation::nominal(&sc);
    assert_ne!(
        plan(&sc, &nominal, &before.export_net()).unwrap().outcome,
        Outcome::Success,
        "the untrained policy fails the nominal start"
    );
    let st = train(before, dir.path(), false).unwrap();
    let ex = st.exit.as_ref().unwrap();
    assert_eq!(ex.drawn, 10 * 2);
    assert_eq!(
        ex.searched + ex.anchored,
        ex.drawn,
        "every start searched or kept"
    );
    assert!(
        ex.solved > 0 && ex.anchored > 0,
        "solved {}, anchored {}",
        ex.solved,
        ex.anchored
    );
    assert_eq!(
        plan(&sc, &nominal, &st.export_net()).unwrap().outcome,
        Outcome::Success,
        "distilled onto the search's plans, the policy wins the start itself"
    );
    assert_eq!(
        sead_planner::train::artifact::algorithm_name(&st.cfg),
        "exit"
    );

    // The value head is left alone, and without labels nothing moves at all.
    assert_eq!(
        st.net.v_head,
        TrainerState::new(cfg.clone()).unwrap().net.v_head
    );
    let mut still = cfg.clone();
    still.exit.minibatches = 0;
    let d2 = tempfile::tempdir().unwrap();
    let unmoved = train(TrainerState::new(still.clone()).unwrap(), d2.path(), false).unwrap();
    assert_eq!(
        unmoved.net.param_slices().concat(),
        TrainerState::new(still)
            .unwrap()
            .net
            .param_slices()
            .concat()
    );
    // Rewound: the search first corrects the policy's own failed plan a few steps before
    // its failure (one of these is early enough to be solved as the start is), and the
    // labels are the whole plan from the start, the policy's steps then the search's:
    // every labelled plan, rewound or not, begins with the start's observation.
    let mut rewind = cfg.clone();
    rewind.total_steps = 2 * 1024;
    rewind.exit.rewind = vec![2, 8, 32, 128];
    let d3 = tempfile::tempdir().unwrap();
    let r = train(TrainerState::new(rewind.clone()).unwrap(), d3.path(), false).unwrap();
    let rx = r.exit.as_ref().unwrap();
    assert!(
        rx.rewound > 0 && rx.rewound <= rx.solved,
        "rewound {}",
        rx.rewound
    );
    assert!(rx.obs.iter().all(|v| v.is_finite()));
    let start_obs =
        Env::start(&sead_planner::sim::Mission::new(sc.clone(), nominal.clone()).unwrap()).1;
    let plans_labelled = rx
        .obs
        .chunks(start_obs.len())
        .filter(|o| *o == &start_obs[..])
        .count();
    assert_eq!(plans_labelled as u64, rx.solved + rx.anchored);
    let d4 = tempfile::tempdir().unwrap();
    let again = train(TrainerState::new(rewind).unwrap(), d4.path(), false).unwrap();
    assert_eq!(
        again.exit.as_ref().unwrap().obs,
        rx.obs,
        "seeded like the rest"
    );

    // Switching both learners off is refused by name.
    let mut idle = cfg;
    idle.exit.every = 0;
    assert!(idle.validate().unwrap_err().contains("rl = false"));
}
