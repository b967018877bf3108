//! Issue 25's learner parts: policy improvement at the policy's own states, failed
//! starts replayed at resets, potential-based shaping, the moving average of weights.

use sead_planner::planner::{run_lockstep, Cancel, Horizon};
use sead_planner::sim::reward::{potential, STEP_COST};
use sead_planner::sim::tactic::scripted_action;
use sead_planner::sim::vec_env::TrainingRules;
use sead_planner::sim::{
    ActionFrame, Env, ObsLayout, Outcome, Randomisation, Scenario, Situation, State, VecEnv,
};
use sead_planner::train::config::TrainRandomisation;
use sead_planner::train::improve::{improve_round, BackwardPlan, ImproveState};
use sead_planner::train::run::train;
use sead_planner::train::{Algorithm, TrainConfig, TrainerState};

fn improve_config() -> TrainConfig {
    let mut c = TrainConfig::for_algorithm(Algorithm::Ppo);
    c.scenario = "fighter-decoy".into();
    c.observation = ObsLayout::Ego;
    c.action_frame = ActionFrame::SamRelative;
    c.randomisation = TrainRandomisation::Wide;
    c.init_log_std = -2.0;
    c.log_std_max = -1.0;
    c.rules = TrainingRules {
        exact_failure: true,
        stop_unwinnable: true,
        potential_shaping: true,
        ..TrainingRules::default()
    };
    c.total_steps = 4 * 1024;
    c.eval_every = 0;
    c.checkpoint_every = 0;
    c.improve.every = 2;
    c.improve.starts = 6;
    c.improve.max_improved = 3;
    c.improve.states = 4;
    c.improve.holds = vec![1, 4];
    c.improve.max_slow = 2;
    c.improve.horizon_factor = 3.0;
    c.improve.resume_states = 16;
    c.improve.backward_step = 4;
    c.ema = 0.9;
    c
}

fn bits(net: &sead_planner::policy::ActorCritic) -> Vec<u32> {
    net.param_slices()
        .concat()
        .iter()
        .map(|x| x.to_bits())
        .collect()
}

#[test]
fn policy_improvement_labels_the_policys_failures_replays_them_and_is_deterministic() {
    let cfg = improve_config();
    let (d1, d2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let a = train(TrainerState::new(cfg.clone()).unwrap(), d1.path(), false).unwrap();
    let ex = a.improve.as_ref().expect("improvement rounds ran");
    assert_eq!(ex.rounds, 2, "rounds 0 and 2 of 4");
    assert!(
        ex.improved > 0,
        "an untrained policy fails or dawdles on some starts"
    );
    assert!(
        ex.fixed > 0,
        "some candidate turns a failure into a success"
    );
    assert!(ex.labelled_states >= ex.fixed);
    let n = ex.len();
    assert!(
        n as u64 >= ex.labelled_states,
        "every labelled state has a label"
    );
    assert_eq!(ex.obs.len(), n * a.net.obs_dim);
    assert_eq!(ex.actions.len(), n * a.net.act_dim);
    assert!(ex.actions.iter().all(|v| (-1.0..=1.0).contains(v)));
    assert!(ex.weights.iter().all(|w| *w > 0.0 && *w <= 1.0));
    // The failures are kept for replay, and each is one the exported policy failed.
    let replayed = &a.venv.replay().starts;
    assert!(!replayed.is_empty() && replayed.len() <= cfg.improve.replay);
    // The states where a failure was fixed are resumed at a share of the resets.
    assert!(!ex.resume.is_empty() && ex.resume.len() as u64 <= ex.fixed.min(16));
    assert_eq!(a.venv.replay().states, ex.resume);
    assert_eq!(a.venv.replay().state_share, cfg.improve.resume_share);
    // The imitation term ran inside PPO's minibatches, and the CSV says so.
    let metrics = std::fs::read_to_string(d1.path().join("metrics.csv")).unwrap();
    let header: Vec<&str> = metrics.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (loss, fixed) = (col("improve/imitation_loss"), col("improve/fixed"));
    let cell = |l: &str, c: usize| l.split(',').nth(c).unwrap().to_string();
    assert!(metrics
        .lines()
        .skip(1)
        .any(|l| cell(l, loss).parse::<f64>().is_ok_and(|v| v > 0.0)));
    assert!(metrics
        .lines()
        .skip(1)
        .any(|l| cell(l, fixed).parse::<u64>().is_ok_and(|v| v > 0)));
    // The moving average is what is exported, and it differs from the trained weights.
    let ema = a.ema.as_ref().expect("a moving average");
    assert_ne!(bits(ema), bits(&a.net));
    assert_eq!(
        bits(&a.export_net()),
        bits(&{
            let mut e = ema.clone();
            e.obs_mean = a.obs_stats.mean_f32();
            e.obs_std = a.obs_stats.std_f32();
            e
        })
    );

    let b = train(TrainerState::new(cfg.clone()).unwrap(), d2.path(), false).unwrap();
    assert_eq!(bits(&a.net), bits(&b.net), "improvement is seeded too");
    assert_eq!(
        sead_planner::train::artifact::algorithm_name(&a.cfg),
        "ppo+improve"
    );
    let mut bad = cfg;
    bad.improve.holds = vec![0];
    bad.improve.replay_share = 1.5;
    bad.improve.resume_share = 0.5;
    let err = TrainerState::new(bad).unwrap_err().to_string();
    assert!(
        err.contains("improve.holds")
            && err.contains("improve.replay_share")
            && err.contains("improve.resume_share"),
        "{err}"
    );
}

/// The scripted tactic's episode from the nominal start of `name`, through a one-env
/// [`VecEnv`] under `rules` and `gamma`: (rewards, the plain env's terminal rewards, the
/// potential at the start).
fn scripted_episode(name: &str, rules: TrainingRules, gamma: f64) -> (Vec<f64>, Vec<f64>, f64) {
    let mut sc = Scenario::by_name(name).unwrap();
    sc.randomisation = Randomisation::None;
    let mut venv = VecEnv::new(&sc, 1)
        .unwrap()
        .with_rules(rules)
        .with_gamma(gamma);
    venv.reset(1);
    let phi0 = potential(&sc, venv.envs()[0].state());
    let (mut rewards, mut terminal) = (Vec::new(), Vec::new());
    loop {
        let a = scripted_action(&sc, venv.envs()[0].state());
        let r = venv.step(&a).unwrap();
        rewards.push(r.rewards[0] as f64);
        match r.ended.first() {
            Some(e) => {
                terminal.push(match e.outcome {
                    Outcome::Success => 1.0,
                    Outcome::Failure { .. } => -1.0,
                    _ => 0.0,
                });
                return (rewards, terminal, phi0);
            }
            None => terminal.push(0.0),
        }
    }
}

#[test]
fn potential_based_shaping_telescopes_to_the_unshaped_return_less_the_start_potential() {
    let gamma = 0.99;
    for name in ["fighter-jammer", "fighter-decoy"] {
        let rules = TrainingRules {
            potential_shaping: true,
            ..TrainingRules::default()
        };
        let (r, terminal, phi0) = scripted_episode(name, rules, gamma);
        assert_eq!(
            terminal.last(),
            Some(&1.0),
            "{name}: the tactic wins the nominal start"
        );
        let disc = |xs: &[f64]| {
            xs.iter()
                .enumerate()
                .map(|(t, x)| gamma.powi(t as i32) * x)
                .sum::<f64>()
        };
        let shaped = disc(&r);
        let plain: Vec<f64> = terminal.iter().map(|t| t - STEP_COST).collect();
        let expected = disc(&plain) - phi0;
        // f32 rewards: a few 1e-7 per step.
        assert!(
            (shaped - expected).abs() < 1e-4,
            "{name}: discounted shaped return {shaped}, unshaped less Φ(s0) {expected}"
        );
        // Off, the engine's undiscounted shaping does not telescope under γ < 1.
        let (r_off, _, _) = scripted_episode(name, TrainingRules::default(), gamma);
        assert!((disc(&r_off) - expected).abs() > 1e-3, "{name}");
    }
}

#[test]
fn a_share_of_resets_starts_from_the_replayed_failures_in_turn() {
    let mut sc = Scenario::by_name("fighter-jammer").unwrap();
    sc.randomisation = Randomisation::Wide;
    let mut venv = VecEnv::new(&sc, 2).unwrap();
    venv.reset(3);
    let nominal = Situation::nominal(&sc);
    let mut moved = nominal.clone();
    moved.uavs[0][1] -= 5.0;
    venv.set_replay(vec![nominal.clone(), moved.clone()], 0.5);
    let starts_at = |env: &Env, s: &Situation| {
        env.state()
            .uavs
            .iter()
            .zip(&s.uavs)
            .all(|(u, p)| (u.pos.x - p[0]).abs() < 1e-9 && (u.pos.y - p[1]).abs() < 1e-9)
    };
    let (mut resets, mut replayed) = (0, Vec::new());
    while resets < 20 {
        let actions: Vec<f32> = venv
            .envs()
            .iter()
            .flat_map(|e| scripted_action(e.scenario(), e.state()))
            .collect();
        let r = venv.step(&actions).unwrap();
        for e in &r.ended {
            resets += 1;
            let env = &venv.envs()[e.env];
            if starts_at(env, &nominal) {
                replayed.push(0);
            } else if starts_at(env, &moved) {
                replayed.push(1);
            }
        }
    }
    assert_eq!(replayed.len(), resets / 2, "every second reset replays");
    assert!(
        replayed.iter().enumerate().all(|(k, &i)| i == k % 2),
        "in turn: {replayed:?}"
    );
}

#[test]
fn a_share_of_resets_resumes_mid_episode_states_in_turn() {
    let mut sc = Scenario::by_name("fighter-jammer").unwrap();
    sc.randomisation = Randomisation::Wide;
    // Two states along the tactic's nominal mission, 5 and 12 steps in.
    let mut env = Env::new(sc.clone()).unwrap();
    env.reset_to(&Situation::nominal(&sc)).unwrap();
    let mut states = Vec::new();
    for step in 1..=12 {
        env.step(&scripted_action(&sc, env.state())).unwrap();
        if step == 5 || step == 12 {
            states.push(env.state().clone());
        }
    }
    let mut venv = VecEnv::new(&sc, 2).unwrap();
    venv.reset(3);
    venv.set_resume_states(states.clone(), 0.5);
    let (mut resets, mut resumed) = (0, Vec::new());
    while resets < 20 {
        let actions: Vec<f32> = venv
            .envs()
            .iter()
            .flat_map(|e| scripted_action(e.scenario(), e.state()))
            .collect();
        let r = venv.step(&actions).unwrap();
        for e in &r.ended {
            resets += 1;
            let env = &venv.envs()[e.env];
            if let Some(k) = states.iter().position(|s| s == env.state()) {
                // A resumed episode counts its steps from the state it resumed.
                assert_eq!(env.episode_step(), 0);
                resumed.push(k);
            }
        }
    }
    assert_eq!(resumed.len(), resets / 2, "every second reset resumes");
    assert!(
        resumed.iter().enumerate().all(|(k, &i)| i == k % 2),
        "in turn: {resumed:?}"
    );
}

/// With the backward curriculum the turn through the resumed states goes on across
/// rounds (`VecEnv::continue_resume_states`): a new state put first does not send the
/// turn back to the start, as `set_resume_states` does.
#[test]
fn a_continued_turn_reaches_the_older_resumed_states() {
    let sc = Scenario::by_name("fighter-jammer").unwrap();
    let mut env = Env::new(sc.clone()).unwrap();
    env.reset_to(&Situation::nominal(&sc)).unwrap();
    let mut at = std::collections::BTreeMap::new();
    for step in 1..=12 {
        env.step(&scripted_action(&sc, env.state())).unwrap();
        at.insert(step, env.state().clone());
    }
    let (a, b, c) = (at[&5].clone(), at[&12].clone(), at[&8].clone());
    // Steps one environment to its next reset and returns the state it restarted from.
    let next_start = |venv: &mut VecEnv| loop {
        let actions = scripted_action(&sc, venv.envs()[0].state());
        if !venv.step(&actions).unwrap().ended.is_empty() {
            return venv.envs()[0].state().clone();
        }
    };
    let fresh = |states: &[State]| {
        let mut venv = VecEnv::new(&sc, 1).unwrap();
        venv.reset(3);
        venv.set_resume_states(states.to_vec(), 1.0);
        venv
    };
    let mut venv = fresh(&[a.clone(), b.clone()]);
    assert_eq!(next_start(&mut venv), a);
    let mut restarted = venv.clone();
    venv.continue_resume_states(vec![c.clone(), a.clone(), b.clone()], 1.0, 1);
    assert_eq!(next_start(&mut venv), b, "the turn had reached b");
    assert_eq!(next_start(&mut venv), c, "then round again, newest first");
    restarted.set_resume_states(vec![c.clone(), a, b], 1.0);
    assert_eq!(
        next_start(&mut restarted),
        c,
        "a restarted turn begins at the newest"
    );
}

/// The backward curriculum (`improve.backward_step`): where the deterministic policy now
/// wins from a plan's resumed state, the state moves one point back towards the
/// episode's start; a plan won from its first point is done and dropped.
#[test]
fn the_backward_curriculum_moves_a_won_start_back_and_drops_a_plan_won_from_its_start() {
    let mut cfg = improve_config();
    cfg.improve.starts = 0;
    cfg.improve.backward_step = 4;
    assert!(cfg.validate().is_ok());
    let mut st = TrainerState::new(cfg.clone()).unwrap();
    let sc = st.venv.envs()[0].scenario().clone();
    // The tactic's nominal mission, every state kept.
    let mut env = Env::new(sc.clone()).unwrap();
    env.reset_to(&Situation::nominal(&sc)).unwrap();
    let mut trail = vec![env.state().clone()];
    loop {
        let r = env.step(&scripted_action(&sc, env.state())).unwrap();
        if r.terminated || r.truncated {
            assert_eq!(r.info.outcome, Some(Outcome::Success));
            break;
        }
        trail.push(env.state().clone());
    }
    // The latest state the (untrained) policy wins from, and one it fails from.
    let wins = |state: &State| {
        let mut e = st.venv.envs()[0].clone();
        let obs = e.resume(state.clone()).unwrap();
        let runs = run_lockstep(
            vec![(e, obs)],
            &st.net,
            &mut |_, _, _| {},
            Horizon::Episode,
            &Cancel::new(),
        )
        .unwrap();
        runs[0].succeeded()
    };
    let won = trail
        .iter()
        .rev()
        .find(|s| wins(s))
        .expect("the policy wins from the state before the strike")
        .clone();
    let lost = trail
        .iter()
        .find(|s| !wins(s))
        .expect("an untrained policy fails somewhere")
        .clone();
    let mut ex = ImproveState::new(7);
    ex.backward = vec![
        BackwardPlan {
            points: vec![won.clone(), lost.clone()],
            at: 0,
        },
        BackwardPlan {
            points: vec![won.clone()],
            at: 0,
        },
        BackwardPlan {
            points: vec![lost.clone(), won.clone()],
            at: 0,
        },
    ];
    let r = improve_round(&cfg.improve, &st.net, &mut ex, &mut st.venv).unwrap();
    assert_eq!((r.retreated, r.mastered), (1, 1), "{r:?}");
    assert_eq!(ex.mastered, 1);
    assert_eq!(
        ex.backward.len(),
        2,
        "the plan won from its start is dropped"
    );
    assert_eq!((ex.backward[0].at, ex.backward[1].at), (1, 0));
    assert_eq!(ex.resume, vec![lost.clone(), lost]);
    assert_eq!(
        st.venv.replay().states,
        ex.resume,
        "the resets resume the current points"
    );
    // Without the curriculum, the points stay where they are.
    let mut still = cfg.improve.clone();
    still.backward_step = 0;
    let mut ex0 = ImproveState::new(7);
    ex0.backward = vec![BackwardPlan {
        points: vec![won.clone()],
        at: 0,
    }];
    let r = improve_round(&still, &st.net, &mut ex0, &mut st.venv).unwrap();
    assert_eq!((r.retreated, r.mastered), (0, 0));
    assert_eq!(ex0.resume, vec![won]);
    // And the curriculum needs resumed starts to move.
    let mut bad = cfg.clone();
    bad.improve.resume_states = 0;
    let err = bad.validate().unwrap_err();
    assert!(err.contains("improve.backward_step"), "{err}");
}

#[test]
fn the_recipes_and_probes_parse_and_validate() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/learn/improve");
    let mut n = 0;
    for dir in [root.clone(), root.join("probes")] {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let text = std::fs::read_to_string(&path).unwrap();
                let cfg: TrainConfig =
                    toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                cfg.validate()
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                n += 1;
            }
        }
    }
    assert!(n >= 7, "{n} files");
}
