//! Issue 25's learner parts: policy improvement at the policy's own states, failed
//! starts replayed at resets, potential-based shaping, the moving average of weights.

use sead_planner::sim::reward::{potential, STEP_COST};
use sead_planner::sim::tactic::scripted_action;
use sead_planner::sim::vec_env::TrainingRules;
use sead_planner::sim::{
    ActionFrame, Env, ObsLayout, Outcome, Randomisation, Scenario, Situation, VecEnv,
};
use sead_planner::train::config::TrainRandomisation;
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
