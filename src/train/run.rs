//! The training loop shared by every algorithm: build the environments and network
//! from the config, then round after round collect a rollout, compute GAE, let the
//! algorithm update, refresh the normalisation statistics, log metrics (CleanRL names)
//! to CSV, report progress, evaluate, and checkpoint. Single-threaded, so a run is
//! bit-identical for a given config and seed.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

pub use super::best::{eval_score, keep_candidate, select, BestNet};
use super::collect::{collect, gae};
use super::config::base_scenario;
use super::config::{Algorithm, TrainConfig};
use super::envs::env_scenarios;
pub use super::envs::evaluate_net;
use super::exit::ExitState;
use super::improve::{improve_round, ImproveState};
use super::init::Source;
use super::learner::{frozen, Learner};
use super::loss::LossStats;
use super::metrics_csv::{Breakdown, Metrics};
use super::optim::{clamp_log_std, ema_step, Adam};
use super::stats::RunningStats;
use crate::evaluation::TRAINING_EVAL_SEED;
use crate::policy::network::{ActorCritic, NetShape};
use crate::rng::Rng;
use crate::sim::{Outcome, VecEnv};

/// Everything a run needs to continue: saved whole in checkpoints.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainerState {
    /// The run's configuration.
    pub cfg: TrainConfig,
    /// The network being trained.
    pub net: ActorCritic,
    /// Optimiser state.
    pub adam: Adam,
    /// Observation statistics (eq. 17).
    pub obs_stats: RunningStats,
    /// Return statistics (eq. 19).
    pub ret_stats: RunningStats,
    /// Action sampling and minibatch shuffling.
    pub rng: Rng,
    /// The environments.
    pub venv: VecEnv,
    /// Their current observations.
    pub obs: Vec<f32>,
    /// Rounds done.
    pub round: usize,
    /// Environment steps done.
    pub global_step: u64,
    /// Wall time spent so far over all sessions of the run, s.
    pub wall_time_s: f64,
    /// Whether the behaviour-cloning warm start has run.
    #[serde(default)]
    pub warm_started: bool,
    /// The best network on the in-training evaluation so far (with `keep_best`).
    #[serde(default)]
    pub best: Option<BestNet>,
    /// The `select_top` best networks on the in-training evaluation so far, best first
    /// (with `select_episodes > 0`), for the final selection on the larger set.
    #[serde(default)]
    pub candidates: Vec<BestNet>,
    /// Whether the final selection on `select_episodes` has run (it sets `best`).
    #[serde(default)]
    pub selected: bool,
    /// Search-guided training's buffer and counters (with `exit.every > 0`).
    #[serde(default)]
    pub exit: Option<ExitState>,
    /// Policy improvement's labels and counters (with `improve.every > 0`).
    #[serde(default)]
    pub improve: Option<ImproveState>,
    /// The moving average of the weights that is exported (with `ema > 0`).
    #[serde(default)]
    pub ema: Option<ActorCritic>,
}

/// The network and statistics a fine-tuning run starts from: the finished run in
/// `dir`, loaded and checked by [`super::init::initial_from`].
fn initial_from(
    cfg: &TrainConfig,
    dir: &Path,
    fresh: &ActorCritic,
) -> Result<(ActorCritic, RunningStats, RunningStats)> {
    let src = load_checkpoint(&RunDir(dir.to_path_buf()).checkpoint())
        .with_context(|| format!("init_from = {}", dir.display()))?;
    let source = Source {
        cfg: &src.cfg,
        finished: src.finished(),
        round: src.round,
        trained: &src.net,
        net: src.final_net(),
        obs_count: src.obs_stats.count,
        ret_count: src.ret_stats.count,
    };
    super::init::initial_from(cfg, &dir.display().to_string(), source, fresh)
}

impl TrainerState {
    /// A fresh run (or, with `init_from`, a fine-tuning run).
    pub fn new(cfg: TrainConfig) -> Result<TrainerState> {
        cfg.validate().map_err(anyhow::Error::msg)?;
        let base = base_scenario(&cfg)?;
        let mut venv = VecEnv::from_scenarios(&env_scenarios(&cfg, &base))?
            .with_rules(cfg.rules.clone())
            .with_gamma(cfg.gamma);
        let obs = venv.reset(Rng::derive(cfg.seed, 1).next_u64());
        let mut init_rng = Rng::derive(cfg.seed, 2);
        let shape = NetShape {
            hidden: cfg.hidden.clone(),
            shared: cfg.tricks.shared_trunk,
        };
        let mut net = ActorCritic::new(
            base.policy_obs_dim(),
            base.policy_act_dim(),
            &shape,
            cfg.tricks.orthogonal_init,
            &mut init_rng,
        );
        net.mean_head = cfg.mean_head;
        // Speeds are the odd action components.
        for b in net.mu_head.b.iter_mut().skip(1).step_by(2) {
            *b = cfg.init_speed;
        }
        let mut obs_stats = RunningStats::new(base.policy_obs_dim());
        let mut ret_stats = RunningStats::new(1);
        net.log_std.iter_mut().for_each(|l| *l = cfg.init_log_std);
        if let Some(dir) = &cfg.init_from {
            (net, obs_stats, ret_stats) = initial_from(&cfg, dir, &net)?;
            clamp_log_std(&mut net, cfg.log_std_max);
        }
        let adam = Adam::new(&net.param_slices());
        Ok(TrainerState {
            obs_stats,
            ret_stats,
            rng: Rng::derive(cfg.seed, 3),
            net,
            adam,
            venv,
            obs,
            round: 0,
            global_step: 0,
            wall_time_s: 0.0,
            warm_started: false,
            best: None,
            candidates: Vec::new(),
            selected: false,
            exit: None,
            improve: (cfg.improve.every > 0).then(|| ImproveState::new(cfg.seed)),
            ema: None,
            cfg,
        })
    }

    /// Whether the run has done all its rounds.
    pub fn finished(&self) -> bool {
        self.round >= self.cfg.num_rounds()
    }

    /// One round: rollout, GAE, update, statistics, and with `exit.every > 0` the
    /// search-guided steps. Returns its metrics.
    ///
    /// Long because it is the paper's Table 2 loop in its order, then the round's row of
    /// metrics, field by field.
    pub fn round(&mut self) -> Result<Metrics> {
        let t0 = Instant::now();
        let cfg = self.cfg.clone();
        let frac = 1.0 - self.round as f64 / cfg.num_rounds() as f64;
        if cfg.tricks.obs_norm {
            self.net.obs_mean = self.obs_stats.mean_f32();
            self.net.obs_std = self.obs_stats.std_f32();
        }
        let rollout = collect(
            &self.net,
            &mut self.venv,
            &mut self.obs,
            cfg.num_steps,
            &mut self.rng,
        );
        let (adv, ret) = gae(&rollout, cfg.gamma, cfg.gae_lambda);
        // Without the RL update the value head is not trained, so its scale stays put.
        let targets: Vec<f32> = if cfg.tricks.value_norm && cfg.rl {
            self.ret_stats.update(&ret);
            let (m, s) = (self.ret_stats.mean[0] as f32, self.ret_stats.std_f32()[0]);
            self.net.value_offset = m;
            self.net.value_scale = s;
            ret.iter().map(|r| (r - m) / s).collect()
        } else {
            ret.clone()
        };
        let mut imitation_loss = None;
        let stats: LossStats = match cfg.algorithm {
            _ if !cfg.rl => LossStats::default(),
            Algorithm::Ppo => {
                let mut improve = self.improve.take();
                let (s, loss) = super::ppo::update_imitating(
                    &mut self.learner().0,
                    (&rollout, &adv, &targets),
                    frac,
                    improve.as_mut(),
                );
                imitation_loss = loss;
                self.improve = improve;
                s
            }
            Algorithm::A2c => {
                super::a2c::update(&mut self.learner().0, &rollout, &adv, &targets, frac)
            }
            Algorithm::Trpo => {
                super::trpo::update(&mut self.learner().0, &rollout, &adv, &targets, frac)
            }
        };
        if cfg.tricks.obs_norm {
            self.obs_stats.update(&rollout.obs);
        }
        let (mut exit_round, mut exit_loss) = (None, None);
        if cfg.exit.every > 0 {
            let search_now = self.round.is_multiple_of(cfg.exit.every);
            let (mut learner, venv, exit) = self.learner();
            if search_now {
                exit_round = Some(super::exit::search_round(&mut learner, exit, venv)?);
            }
            exit_loss = super::exit::fit(&mut learner, exit);
        }
        let improve = if cfg.improve.every > 0 && self.round.is_multiple_of(cfg.improve.every) {
            let net = self.export_net();
            let state = self
                .improve
                .get_or_insert_with(|| ImproveState::new(cfg.seed));
            Some(improve_round(&cfg.improve, &net, state, &mut self.venv)?)
        } else {
            None
        };
        ema_step(&mut self.ema, &self.net, cfg.ema);
        self.round += 1;
        self.global_step += cfg.batch_size() as u64;
        let dt = t0.elapsed().as_secs_f64();
        self.wall_time_s += dt;
        let n_end = rollout.ended.len();
        let mean = |f: &dyn Fn(&crate::sim::vec_env::EpisodeEnd) -> f64| {
            (n_end > 0).then(|| rollout.ended.iter().map(f).sum::<f64>() / n_end as f64)
        };
        let exit_buffer = self.exit.as_ref().map(|e| e.len(self.net.obs_dim));
        Ok(Metrics {
            exit_searched: exit_round.map(|e| e.searched),
            exit_solved: exit_round.map(|e| e.solved),
            exit_buffer,
            exit_imitation_loss: exit_loss,
            improve,
            improve_buffer: self.improve.as_ref().map(|i| i.len()),
            improve_replayed: self
                .improve
                .as_ref()
                .map(|_| self.venv.replay().starts.len()),
            improve_imitation_loss: imitation_loss,
            global_step: self.global_step,
            round: self.round,
            policy_loss: stats.policy_loss,
            value_loss: stats.value_loss,
            entropy: stats.entropy,
            approx_kl: stats.approx_kl,
            clipfrac: stats.clipfrac,
            episodic_return: mean(&|e| e.ret),
            success_rate: mean(&|e| {
                if e.outcome == Outcome::Success {
                    1.0
                } else {
                    0.0
                }
            }),
            eval_success_local: None,
            eval_success_wide: None,
            eval_breakdown: [None, None],
            learning_rate: cfg.lr_at(frac),
            sps: cfg.batch_size() as f64 / dt.max(1e-9),
            wall_time_s: self.wall_time_s,
        })
    }

    /// The network to export: the best on the in-training evaluation with `keep_best`
    /// (when one was evaluated), else the current one.
    pub fn final_net(&self) -> ActorCritic {
        match (&self.best, self.cfg.keep_best) {
            (Some(b), true) => b.net.clone(),
            _ => self.export_net(),
        }
    }

    /// The network as it would be exported now (current normalisation frozen in).
    pub fn export_net(&self) -> ActorCritic {
        match (&self.ema, self.cfg.ema > 0.0) {
            (Some(ema), true) => frozen(&self.cfg, ema, &self.obs_stats),
            _ => frozen(&self.cfg, &self.net, &self.obs_stats),
        }
    }

    /// The behaviour-cloning warm start ([`super::bc::warm_start`]) on this run.
    pub fn warm_start(&mut self) -> Result<super::bc::BcStats> {
        let (mut learner, venv, _) = self.learner();
        let venv = venv.clone();
        super::bc::warm_start(&mut learner, &venv)
    }

    /// The parts an algorithm's update works on, and beside them the environments and
    /// the search-guided state (borrowed apart, so one call can take all three).
    pub fn learner(&mut self) -> (Learner<'_>, &VecEnv, &mut Option<ExitState>) {
        (
            Learner {
                cfg: &self.cfg,
                net: &mut self.net,
                adam: &mut self.adam,
                rng: &mut self.rng,
                obs_stats: &mut self.obs_stats,
                ret_stats: &mut self.ret_stats,
            },
            &self.venv,
            &mut self.exit,
        )
    }
}

/// Where a run keeps its files.
pub struct RunDir(pub PathBuf);

impl RunDir {
    /// `metrics.csv`.
    pub fn metrics(&self) -> PathBuf {
        self.0.join("metrics.csv")
    }
    /// `checkpoint.json`.
    pub fn checkpoint(&self) -> PathBuf {
        self.0.join("checkpoint.json")
    }
    /// `config.toml`.
    pub fn config(&self) -> PathBuf {
        self.0.join("config.toml")
    }
}

/// Writes a checkpoint atomically (temp file, then rename).
pub fn save_checkpoint(state: &TrainerState, path: &Path) -> Result<()> {
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, serde_json::to_vec(state)?)?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// Loads a checkpoint.
pub fn load_checkpoint(path: &Path) -> Result<TrainerState> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_slice(&bytes).with_context(|| format!("parsing checkpoint {}", path.display()))
}

/// Runs (or resumes) training in `dir` until the config's step budget; `progress`
/// prints a line every few seconds. Returns the final state.
pub fn train(state: TrainerState, dir: &Path, progress: bool) -> Result<TrainerState> {
    train_until(state, dir, progress, None)
}

/// As [`train`], but stops (with a checkpoint) after round `stop_at` if given, e.g. to
/// split a long run across sessions; `--resume` continues it exactly.
///
/// Long because it is the run's outer loop: its files, the warm start, then per round
/// the update, the in-training evaluation, progress and checkpoints, then the final
/// evaluation.
pub fn train_until(
    state: TrainerState,
    dir: &Path,
    progress: bool,
    stop_at: Option<usize>,
) -> Result<TrainerState> {
    let mut state = state;
    let run = RunDir(dir.to_path_buf());
    std::fs::create_dir_all(dir)?;
    std::fs::write(run.config(), toml::to_string_pretty(&state.cfg)?)?;
    let fresh = state.round == 0;
    let mut csv = super::metrics_csv::open(&run.metrics(), fresh)?;
    if state.cfg.bc_steps > 0 && !state.warm_started {
        let t0 = Instant::now();
        let bc = state.warm_start()?;
        state.warm_started = true;
        state.wall_time_s += t0.elapsed().as_secs_f64();
        if progress {
            eprintln!(
                "behaviour cloning: {} scripted transitions, policy loss {:.5}, value loss {:.5}, {:.1} s",
                bc.transitions,
                bc.policy_loss,
                bc.value_loss,
                t0.elapsed().as_secs_f64()
            );
        }
    }
    // A fine-tuning run's start is a candidate too: with `keep_best` it exports the
    // network it started from unless a round scores better on the same set.
    if fresh
        && state.cfg.init_from.is_some()
        && state.cfg.keep_best
        && state.cfg.eval_every > 0
        && state.cfg.eval_episodes > 0
        && state.best.is_none()
    {
        let net = state.export_net();
        let report = evaluate_net(
            &state.cfg,
            &net,
            state.cfg.eval_episodes,
            TRAINING_EVAL_SEED,
        )?;
        state.best = Some(BestNet {
            round: 0,
            score: eval_score(&report),
            net,
        });
    }
    let mut last_print = Instant::now();
    let rounds = state.cfg.num_rounds();
    while !state.finished() && stop_at.is_none_or(|r| state.round < r) {
        let mut m = state.round()?;
        let cfg = &state.cfg;
        let eval_now =
            cfg.eval_every > 0 && (state.round.is_multiple_of(cfg.eval_every) || state.finished());
        if eval_now && cfg.eval_episodes > 0 {
            let net = state.export_net();
            let report = evaluate_net(cfg, &net, cfg.eval_episodes, TRAINING_EVAL_SEED)?;
            m.eval_success_local = report.set("local").map(|s| s.success_rate);
            m.eval_success_wide = report.set("wide").map(|s| s.success_rate);
            m.eval_breakdown = ["local", "wide"].map(|n| report.set(n).map(Breakdown::of));
            if cfg.keep_best {
                let candidate = BestNet {
                    round: state.round,
                    score: eval_score(&report),
                    net,
                };
                if cfg.select_episodes > 0 {
                    keep_candidate(&mut state.candidates, candidate.clone(), cfg.select_top);
                }
                if state
                    .best
                    .as_ref()
                    .is_none_or(|b| candidate.score > b.score)
                {
                    state.best = Some(candidate);
                }
            }
        }
        writeln!(csv, "{}", m.csv())?;
        if progress && (last_print.elapsed().as_secs_f64() > 5.0 || state.finished() || eval_now) {
            last_print = Instant::now();
            let who = format!(
                "{} {} seed {}",
                cfg.algorithm.as_str(),
                cfg.scenario,
                cfg.seed
            );
            eprintln!("{}", m.progress_line(&who, rounds));
        }
        if cfg.checkpoint_every > 0 && state.round.is_multiple_of(cfg.checkpoint_every) {
            save_checkpoint(&state, &run.checkpoint())?;
        }
    }
    if state.finished() && state.cfg.select_episodes > 0 && !state.selected {
        let t0 = Instant::now();
        let cfg = &state.cfg;
        let rescore = |net: &ActorCritic| -> Result<(usize, f64)> {
            let report = evaluate_net(cfg, net, cfg.select_episodes, TRAINING_EVAL_SEED)?;
            Ok(eval_score(&report))
        };
        if let Some(best) = select(&state.candidates, rescore)? {
            if progress {
                eprintln!(
                    "selection on {} + {} starts: round {} of {} candidates ({} successes, {:.1} steps)",
                    state.cfg.select_episodes,
                    state.cfg.select_episodes,
                    best.round,
                    state.candidates.len(),
                    best.score.0,
                    -best.score.1
                );
            }
            state.best = Some(best);
        }
        state.selected = true;
        state.wall_time_s += t0.elapsed().as_secs_f64();
    }
    save_checkpoint(&state, &run.checkpoint())?;
    Ok(state)
}
