//! The trainers end to end, on budgets small enough for CI.

use sead_planner::evaluation::{eval_sets, evaluate};
use sead_planner::planner::plan;
use sead_planner::policy::contract::PolicyMeta;
use sead_planner::policy::export::to_onnx;
use sead_planner::policy::OnnxPolicy;
use sead_planner::sim::Situation;
use sead_planner::train::config::base_scenario;
use sead_planner::train::config::TrainRandomisation;
use sead_planner::train::run::{evaluate_net, load_checkpoint, train, train_until};
use sead_planner::train::{write_model, Algorithm, TrainConfig, TrainerState};

use crate::helpers::{discounted_plan_return, ort_env};

fn easy(algorithm: Algorithm, steps: u64) -> TrainConfig {
    let mut c = TrainConfig::for_algorithm(algorithm);
    c.scenario = "fighter-jammer".into();
    c.randomisation = TrainRandomisation::None;
    c.total_steps = steps;
    c.eval_every = 0;
    c.checkpoint_every = 0;
    c
}

fn bits(st: &TrainerState) -> Vec<u32> {
    st.net
        .param_slices()
        .concat()
        .iter()
        .map(|x| x.to_bits())
        .collect()
}

#[test]
fn a_short_ppo_run_learns_exports_and_matches_through_ort() {
    let cfg = easy(Algorithm::Ppo, 40_960);
    let dir = tempfile::tempdir().unwrap();
    let before = TrainerState::new(cfg.clone()).unwrap();
    let sc = base_scenario(&cfg).unwrap();
    let nominal = Situation::nominal(&sc);
    let ret_before = discounted_plan_return(&sc, &nominal, &before.export_net());
    let after = train(before, dir.path(), false).unwrap();
    let net = after.export_net();
    let ret_after = discounted_plan_return(&sc, &nominal, &net);
    assert!(
        ret_after > ret_before + 0.1,
        "deterministic return on the nominal start: {ret_before:.3} before, {ret_after:.3} after"
    );
    // Metrics were written under CleanRL's names, one row per round.
    let csv = std::fs::read_to_string(dir.path().join("metrics.csv")).unwrap();
    assert!(csv.starts_with(
        "global_step,round,losses/policy_loss,losses/value_loss,losses/entropy,losses/approx_kl"
    ));
    assert_eq!(csv.lines().count(), 1 + cfg.num_rounds());

    // Export and load back through ort: the same actions as the trainer's forward pass.
    let meta = PolicyMeta::for_scenario(&sc, "smoke", "ppo");
    let policy = OnnxPolicy::from_bytes(ort_env(), &to_onnx(&net, &meta), "smoke", 1).unwrap();
    let report = evaluate(&sc, &net, &eval_sets(&sc, 20, 7), "rust", 7).unwrap();
    let mut obs = Vec::new();
    let mut env = sead_planner::sim::Env::new(sc.clone()).unwrap();
    for i in 0..64 {
        obs.extend(env.reset(Some(i)).0);
    }
    let (a_ort, v_ort) = policy.infer(&obs).unwrap();
    let reference = net.forward(&obs);
    let da = a_ort
        .iter()
        .zip(&reference.action)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    let dv = v_ort
        .iter()
        .zip(&reference.value)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(da <= 1e-5 && dv <= 1e-4, "|Δaction| {da}, |Δvalue| {dv}");
    // And whole plans agree step for step.
    let p_rust = plan(&sc, &nominal, &net).unwrap();
    let p_ort = plan(&sc, &nominal, &policy).unwrap();
    assert_eq!(p_rust.outcome, p_ort.outcome);
    assert_eq!(p_rust.steps, p_ort.steps);
    assert_eq!(report.sets.len(), 4);
}

#[test]
fn training_is_bit_identical_for_a_seed_and_resumes_exactly() {
    let cfg = easy(Algorithm::Ppo, 8 * 1024);
    let (d1, d2, d3) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    let a = train(TrainerState::new(cfg.clone()).unwrap(), d1.path(), false).unwrap();
    let b = train(TrainerState::new(cfg.clone()).unwrap(), d2.path(), false).unwrap();
    assert_eq!(bits(&a), bits(&b), "same seed, same network bit for bit");
    let strip = |s: String| {
        s.lines()
            .map(|l| l.rsplitn(3, ',').nth(2).unwrap().to_string())
            .collect::<Vec<_>>()
    };
    let m1 = strip(std::fs::read_to_string(d1.path().join("metrics.csv")).unwrap());
    let m2 = strip(std::fs::read_to_string(d2.path().join("metrics.csv")).unwrap());
    assert_eq!(m1, m2, "same metrics (wall-clock columns aside)");

    // Stop after half the rounds, checkpoint, resume: identical to the straight run.
    let first = train_until(
        TrainerState::new(cfg.clone()).unwrap(),
        d3.path(),
        false,
        Some(4),
    )
    .unwrap();
    assert_eq!(first.round, 4);
    let resumed = load_checkpoint(&d3.path().join("checkpoint.json")).unwrap();
    assert_eq!(resumed.round, 4);
    // A metrics.csv of other columns (an older version's run) is not appended to.
    let metrics = d3.path().join("metrics.csv");
    let ours = std::fs::read_to_string(&metrics).unwrap();
    std::fs::write(&metrics, "global_step,round,charts/SPS,wall_time_s\n").unwrap();
    let err = train(resumed.clone(), d3.path(), false).unwrap_err();
    assert!(err.to_string().contains("other columns"), "{err}");
    std::fs::write(&metrics, ours).unwrap();
    let done = train(resumed, d3.path(), false).unwrap();
    assert_eq!(bits(&done), bits(&a), "resume continues exactly");

    let mut other = cfg.clone();
    other.seed = 2;
    let c = train(TrainerState::new(other).unwrap(), d2.path(), false).unwrap();
    assert_ne!(bits(&c), bits(&a));
}

#[test]
fn a2c_and_trpo_run_and_stay_finite() {
    for alg in [Algorithm::A2c, Algorithm::Trpo] {
        let cfg = easy(alg, 4 * 1024);
        let dir = tempfile::tempdir().unwrap();
        let st = train(TrainerState::new(cfg.clone()).unwrap(), dir.path(), false).unwrap();
        assert!(
            st.net.param_slices().concat().iter().all(|x| x.is_finite()),
            "{alg:?}"
        );
        let before = TrainerState::new(cfg.clone()).unwrap();
        assert_ne!(bits(&st), bits(&before), "{alg:?} changed the network");
        let r = evaluate_net(&cfg, &st.export_net(), 5, 1).unwrap();
        assert_eq!(r.set("local").unwrap().episodes, 5);
    }
}

#[test]
fn write_model_writes_the_onnx_its_config_and_its_card() {
    // A tiny run with a behaviour-cloning warm start, so the algorithm reads `ppo+bc`.
    let mut cfg = easy(Algorithm::Ppo, 1024);
    cfg.bc_steps = 512;
    cfg.bc_epochs = 1;
    let dir = tempfile::tempdir().unwrap();
    let state = train(
        TrainerState::new(cfg.clone()).unwrap(),
        &dir.path().join("run"),
        false,
    )
    .unwrap();
    let report = evaluate_net(&cfg, &state.export_net(), 3, 1).unwrap();
    // The parent directory does not exist yet: write_model creates it.
    let path = dir.path().join("models/nested/smoke.onnx");
    let files = write_model(&path, "smoke", &state, Some(&report)).unwrap();
    assert_eq!(files.onnx, path);
    assert_eq!(files.config, dir.path().join("models/nested/smoke.toml"));
    assert_eq!(files.card, dir.path().join("models/nested/smoke.md"));
    for f in [&files.onnx, &files.config, &files.card] {
        assert!(f.is_file(), "{} missing", f.display());
    }

    // The TOML beside the model is the run's configuration.
    let text = std::fs::read_to_string(&files.config).unwrap();
    assert_eq!(toml::from_str::<TrainConfig>(&text).unwrap(), state.cfg);

    // The card names the model, the file and the retrain command from that TOML.
    let card = std::fs::read_to_string(&files.card).unwrap();
    assert!(card.starts_with("# Model card: `smoke`\n"), "{card}");
    assert!(
        card.contains(&format!("--config {}", files.config.display())),
        "{card}"
    );
    assert!(
        card.contains(&format!("- file: `{}`", path.display())),
        "{card}"
    );
    assert!(card.contains("## Held-out evaluation"), "{card}");
    assert!(card.contains("warm start (beyond the paper)"), "{card}");

    // The ONNX loads through ort and its metadata records the training.
    let policy = OnnxPolicy::load(ort_env(), &path, 1).unwrap();
    let meta = policy.meta();
    assert_eq!(meta.model_name, "smoke");
    assert_eq!(meta.algorithm, "ppo+bc");
    assert_eq!(meta.train_steps, state.global_step);
    assert_eq!(meta.train_steps, 1024);
    assert_eq!(meta.train_seed, cfg.seed);
    assert_eq!(meta.scenario, cfg.scenario);
    assert_eq!(
        meta.log_std.as_deref(),
        Some(&state.export_net().log_std[..])
    );
    assert!(meta.eval.is_some() && meta.config.is_some());
}

#[test]
fn config_files_parse_with_defaults_and_reject_unknown_fields() {
    let c: TrainConfig =
        toml::from_str("algorithm = \"trpo\"\nseed = 9\n[tricks]\nshared_trunk = false\n").unwrap();
    assert_eq!(c.algorithm, Algorithm::Trpo);
    assert_eq!(c.seed, 9);
    assert_eq!(c.gamma, 0.995);
    assert_eq!(c.minibatch_size, 64);
    assert!(toml::from_str::<TrainConfig>("learning_rate = 1.0").is_err());
    let bad = TrainConfig {
        algorithm: Algorithm::Trpo,
        ..TrainConfig::default()
    };
    assert!(bad.validate().unwrap_err().contains("shared_trunk"));
}

/// Mean |heading error| (in action units) of `net` against the scripted tactic along
/// the scripted tactic's own nominal episode.
fn clone_error(cfg: &TrainConfig, net: &sead_planner::policy::ActorCritic) -> f64 {
    let sc = base_scenario(cfg).unwrap();
    let steps = crate::helpers::scripted_episode(&sc, &Situation::nominal(&sc));
    let mut env = sead_planner::sim::Env::new(sc.clone()).unwrap();
    let (mut obs, _) = env.reset_to(&Situation::nominal(&sc)).unwrap();
    let mut err = 0.0;
    for _ in 0..steps.len() {
        let want = sead_planner::sim::tactic::scripted_action(env.scenario(), env.state());
        let got = net.forward_one(&obs).0;
        for k in (0..want.len()).step_by(2) {
            let d = (got[k] - want[k]) as f64;
            err += ((d + 1.0).rem_euclid(2.0) - 1.0).abs();
        }
        let r = env.step(&want).unwrap();
        obs = r.obs;
    }
    err / steps.len() as f64
}

#[test]
fn behaviour_cloning_with_dagger_clones_the_scripted_tactic() {
    let mut cfg = easy(Algorithm::Ppo, 1024);
    cfg.bc_steps = 8192;
    cfg.bc_epochs = 4;
    cfg.dagger_rounds = 1;
    cfg.dagger_steps = 4096;
    cfg.dagger_epochs = 2;
    cfg.lr = 1e-3;
    let before = TrainerState::new(cfg.clone()).unwrap();
    let err_before = clone_error(&cfg, &before.export_net());
    let mut st = TrainerState::new(cfg.clone()).unwrap();
    let stats = st.warm_start().unwrap();
    // The demonstrations plus one DAgger round of the learner's own states.
    assert_eq!(stats.transitions, 8192 + 4096);
    assert!(stats.policy_loss.is_finite() && stats.value_loss.is_finite());
    let err_after = clone_error(&cfg, &st.export_net());
    assert!(
        err_after < 0.5 * err_before,
        "heading error {err_before:.3} → {err_after:.3}"
    );
    // Deterministic like the rest of training.
    let mut again = TrainerState::new(cfg.clone()).unwrap();
    again.warm_start().unwrap();
    assert_eq!(bits(&again), bits(&st));
}

#[test]
fn fine_tuning_starts_from_a_finished_run_and_wider_layers_compute_the_same() {
    let src_cfg = easy(Algorithm::Ppo, 4 * 1024);
    let (src_dir, part_dir) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let src = train(
        TrainerState::new(src_cfg.clone()).unwrap(),
        src_dir.path(),
        false,
    )
    .unwrap();
    let want = src.final_net();
    let want_start = want.clone();
    let sc = base_scenario(&src_cfg).unwrap();
    let mut env = sead_planner::sim::Env::new(sc.clone()).unwrap();
    let obs: Vec<f32> = (0..32).flat_map(|i| env.reset(Some(i)).0).collect();
    let reference = want.forward(&obs);

    // The same shape: the source's exported network, bit for bit, normalisation included.
    let mut tune = easy(Algorithm::Ppo, 2 * 1024);
    tune.init_from = Some(src_dir.path().to_path_buf());
    let same = TrainerState::new(tune.clone()).unwrap().export_net();
    assert_eq!(same, want);

    // Wider layers: the same function (to rounding), and a run that trains from it.
    tune.hidden = vec![96, 80];
    let wide = TrainerState::new(tune.clone()).unwrap().export_net();
    assert_eq!(wide.shape().hidden, vec![96, 80]);
    let out = wide.forward(&obs);
    let max_diff = |a: &[f32], b: &[f32]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max)
    };
    let (da, dv) = (
        max_diff(&out.action, &reference.action),
        max_diff(&out.value, &reference.value),
    );
    assert!(da <= 1e-4 && dv <= 1e-3, "|Δaction| {da}, |Δvalue| {dv}");
    let (d1, d2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let a = train(TrainerState::new(tune.clone()).unwrap(), d1.path(), false).unwrap();
    let b = train(TrainerState::new(tune.clone()).unwrap(), d2.path(), false).unwrap();
    assert_eq!(bits(&a), bits(&b), "fine-tuning is deterministic too");
    assert!(a.net.param_slices().concat().iter().all(|x| x.is_finite()));
    assert_ne!(bits(&a), bits(&TrainerState::new(tune.clone()).unwrap()));
    assert_eq!(
        sead_planner::train::artifact::algorithm_name(&a.cfg),
        "ppo+tuned"
    );

    // Separate actor and critic trunks, one layer left as it is: the same function too.
    let mut apart_cfg = easy(Algorithm::Ppo, 2 * 1024);
    apart_cfg.tricks.shared_trunk = false;
    let apart_dir = tempfile::tempdir().unwrap();
    let apart_src = train(
        TrainerState::new(apart_cfg.clone()).unwrap(),
        apart_dir.path(),
        false,
    )
    .unwrap()
    .final_net();
    apart_cfg.init_from = Some(apart_dir.path().to_path_buf());
    apart_cfg.hidden = vec![64, 100];
    let apart_wide = TrainerState::new(apart_cfg).unwrap().export_net();
    assert_eq!(apart_wide.shape().hidden, vec![64, 100]);
    assert!(!apart_wide.shape().shared);
    let (want, got) = (apart_src.forward(&obs), apart_wide.forward(&obs));
    let (da, dv) = (
        max_diff(&got.action, &want.action),
        max_diff(&got.value, &want.value),
    );
    assert!(
        da <= 1e-4 && dv <= 1e-3,
        "separate trunks: |Δaction| {da}, |Δvalue| {dv}"
    );

    // With `keep_best`, the start is the first candidate, scored on the trainer's set
    // before any round (later rounds replace it only by scoring better).
    let mut kept = easy(Algorithm::Ppo, 2 * 1024);
    kept.init_from = Some(src_dir.path().to_path_buf());
    kept.keep_best = true;
    kept.eval_every = 1;
    kept.eval_episodes = 5;
    let d5 = tempfile::tempdir().unwrap();
    let k = train_until(
        TrainerState::new(kept.clone()).unwrap(),
        d5.path(),
        false,
        Some(0),
    )
    .unwrap();
    let best = k.best.as_ref().expect("the start was scored");
    assert_eq!((best.round, &best.net), (0, &want_start));
    let report = evaluate_net(
        &kept,
        &want_start,
        5,
        sead_planner::evaluation::TRAINING_EVAL_SEED,
    )
    .unwrap();
    assert_eq!(best.score, sead_planner::train::run::eval_score(&report));

    // What cannot be fine-tuned from is refused, with the reason.
    let refused = |c: TrainConfig| TrainerState::new(c).err().unwrap().to_string();
    let mut narrow = tune.clone();
    narrow.hidden = vec![32, 64];
    assert!(refused(narrow).contains("hidden layers [64, 64] cannot grow to [32, 64]"));
    let mut deeper = tune.clone();
    deeper.hidden = vec![64, 64, 64];
    assert!(refused(deeper).contains("cannot grow to [64, 64, 64]"));
    let mut apart = tune.clone();
    apart.tricks.shared_trunk = false;
    assert!(refused(apart).contains("its actor and critic share a trunk, this run's do not"));
    let mut elsewhere = tune.clone();
    elsewhere.scenario = "fighter-decoy".into();
    assert!(
        refused(elsewhere).contains("it played `fighter-jammer`, this run plays `fighter-decoy`")
    );
    let mut linear = tune.clone();
    linear.mean_head = sead_planner::policy::network::MeanHead::Linear;
    assert!(refused(linear).contains("its mean head is `tanh`, this run's `linear`"));
    let mut other = tune.clone();
    other.observation = sead_planner::sim::ObsLayout::Ego;
    assert!(refused(other).contains("its observation is `markov`, this run's `ego`"));
    train_until(
        TrainerState::new(src_cfg.clone()).unwrap(),
        part_dir.path(),
        false,
        Some(2),
    )
    .unwrap();
    let mut unfinished = tune.clone();
    unfinished.init_from = Some(part_dir.path().to_path_buf());
    assert!(refused(unfinished).contains("it stopped at round 2 of 4"));
    let mut missing = tune;
    missing.init_from = Some(part_dir.path().join("nowhere"));
    assert!(refused(missing).contains("init_from"));
}

#[test]
fn late_noise_annealing_a_linear_mean_head_and_selection_on_the_larger_set() {
    use sead_planner::evaluation::TRAINING_EVAL_SEED;
    use sead_planner::policy::network::MeanHead;
    use sead_planner::train::run::eval_score;
    let mut cfg = easy(Algorithm::Ppo, 0);
    cfg.total_steps = 4 * cfg.batch_size() as u64;
    cfg.randomisation = TrainRandomisation::Wide;
    cfg.init_speed = 1.0;
    cfg.log_std_final = Some(-3.0);
    cfg.log_std_anneal = 0.5;
    cfg.keep_best = true;
    cfg.eval_every = 1;
    cfg.eval_episodes = 5;
    cfg.select_episodes = 20;
    cfg.select_top = 2;
    // The ceiling: log_std_max until half-way, then linearly to log_std_final.
    assert_eq!(cfg.log_std_ceiling(1.0), cfg.log_std_max);
    assert_eq!(cfg.log_std_ceiling(0.5), cfg.log_std_max);
    assert!((cfg.log_std_ceiling(0.25) - (-3.0 + 3.5 * 0.5)).abs() < 1e-6);
    assert_eq!(cfg.log_std_ceiling(0.0), -3.0);

    // `init_speed = 1` means full speed with the linear head, tanh(1) with tanh.
    let sc = base_scenario(&cfg).unwrap();
    let obs = sead_planner::sim::Env::new(sc).unwrap().reset(Some(3)).0;
    let speed = |head: MeanHead| {
        let mut c = cfg.clone();
        c.mean_head = head;
        TrainerState::new(c).unwrap().net.forward_one(&obs).0[1]
    };
    // (The head's small initial weights move either by a little.)
    assert!((speed(MeanHead::Linear) - 1.0).abs() < 0.05);
    assert!((speed(MeanHead::Tanh) - 1f32.tanh()).abs() < 0.05);

    cfg.mean_head = MeanHead::Linear;
    let dir = tempfile::tempdir().unwrap();
    let st = train(TrainerState::new(cfg.clone()).unwrap(), dir.path(), false).unwrap();
    // The last update ran at frac = 1/4: log σ is at most the ceiling there.
    let ceiling = cfg.log_std_ceiling(0.25);
    assert!(
        st.net.log_std.iter().all(|&l| l <= ceiling),
        "{:?}",
        st.net.log_std
    );
    // The two best of the four evaluations were scored again on 20 + 20 starts, and the
    // exported network is the better of them there, with that score.
    assert!(st.selected);
    assert_eq!(st.candidates.len(), 2);
    assert!(st.candidates[0].score >= st.candidates[1].score);
    let best = st.best.as_ref().unwrap();
    let rescored: Vec<_> = st
        .candidates
        .iter()
        .map(|c| eval_score(&evaluate_net(&cfg, &c.net, 20, TRAINING_EVAL_SEED).unwrap()))
        .collect();
    let i = st
        .candidates
        .iter()
        .position(|c| c.net == best.net)
        .unwrap();
    assert_eq!(best.score, rescored[i]);
    assert!(rescored.iter().all(|s| *s <= best.score));
    assert_eq!(st.final_net(), best.net);
    // The exported network keeps its head: the deterministic actions stay in [-1, 1].
    assert_eq!(st.final_net().mean_head, MeanHead::Linear);

    let mut bad = cfg.clone();
    bad.keep_best = false;
    let err = TrainerState::new(bad).err().unwrap().to_string();
    assert!(err.contains("select_episodes needs keep_best"), "{err}");
    let mut bad = cfg;
    bad.log_std_final = Some(1.0);
    let err = TrainerState::new(bad).err().unwrap().to_string();
    assert!(err.contains("log_std_final must lie in"), "{err}");
}

#[test]
fn each_evaluation_records_how_the_policy_fails() {
    // Two rounds, each evaluated on 30 + 30 starts of the trainer's set.
    let mut cfg = easy(Algorithm::Ppo, 0);
    cfg.total_steps = 2 * cfg.batch_size() as u64;
    cfg.eval_every = 1;
    cfg.eval_episodes = 30;
    let dir = tempfile::tempdir().unwrap();
    train(TrainerState::new(cfg.clone()).unwrap(), dir.path(), false).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("metrics.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |row: &[&str], name: &str| {
        let i = header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{name}"));
        row[i].to_string()
    };
    let mut rows = 0;
    for line in lines {
        let row: Vec<&str> = line.split(',').collect();
        assert_eq!(row.len(), header.len(), "{line}");
        for set in ["local", "wide"] {
            let n = |what: &str| {
                col(&row, &format!("eval/{set}_{what}"))
                    .parse::<usize>()
                    .unwrap()
            };
            let success: f64 = col(&row, &format!("charts/eval_success_{set}"))
                .parse()
                .unwrap();
            let failed = n("shot_down") + n("left_map") + n("truncated");
            // Every episode is a success or one of the failures (no clearance in training).
            assert_eq!(
                failed,
                30 - (success * 30.0).round() as usize,
                "{set}: {line}"
            );
            // Each failure but a truncation names the UAV lost.
            let by_uav: usize = col(&row, &format!("eval/{set}_failed_by_uav"))
                .split(';')
                .map(|x| x.parse::<usize>().unwrap())
                .sum();
            assert_eq!(by_uav, n("shot_down") + n("left_map"), "{set}: {line}");
            assert!(n("hold_starts") <= 30);
            let rate = col(&row, &format!("eval/{set}_hold_success"));
            assert_eq!(rate.is_empty(), n("hold_starts") == 0, "{set}: {line}");
        }
        rows += 1;
    }
    assert_eq!(rows, 2);
}
