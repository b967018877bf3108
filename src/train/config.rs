//! Training configuration: one documented struct, defaults from the paper's Table 5
//! (lr 3e-4, clip 0.2, γ 0.995, λ 0.95, 1000-ish steps per round, loss = policy +
//! 0.5·value + 0.01·entropy, minibatch 64, 3 seeds), read from TOML run files.

use serde::{Deserialize, Serialize};

pub use super::exit_config::ExitConfig;
pub use super::improve::params::ImproveConfig;
use crate::policy::network::MeanHead;
use crate::sim::{vec_env::TrainingRules, ActionFrame, ObsLayout, RewardKind};

/// Which algorithm trains the policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// PPO-clip (eqs. 10, 11), the paper's method.
    Ppo,
    /// Advantage actor-critic: one plain policy-gradient step per rollout.
    A2c,
    /// Trust-region policy optimisation: natural gradient by conjugate gradient on the
    /// Fisher-vector product, line search on the KL constraint.
    Trpo,
}

impl Algorithm {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Algorithm::Ppo => "ppo",
            Algorithm::A2c => "a2c",
            Algorithm::Trpo => "trpo",
        }
    }
}

/// Start randomisation during training (paper eq. 14).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrainRandomisation {
    /// Nominal start only (domain randomisation ablated).
    None,
    /// Nominal ± `local_radius_km`.
    Local,
    /// Anywhere on the map.
    Wide,
    /// Half the environments `local`, half `wide`.
    Mixed,
}

/// The paper's training tricks, each switchable for the ablation (Fig. 14).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tricks {
    /// §4.3.3 / eq. 16: actor and critic share the hidden layers.
    pub shared_trunk: bool,
    /// §4.3.2 / eq. 15: entropy bonus with `ent_coef`.
    pub entropy: bool,
    /// §4.3.1 / eq. 14: randomised starts (`randomisation`); off = nominal only.
    pub domain_randomisation: bool,
    /// Eq. 17: observation Z-score with running statistics.
    pub obs_norm: bool,
    /// Eq. 18: advantages normalised per minibatch.
    pub adv_norm: bool,
    /// Eq. 19: value targets normalised by running return statistics.
    pub value_norm: bool,
    /// §5.1: orthogonal initialisation (else uniform ±1/√fan_in).
    pub orthogonal_init: bool,
    /// Eq. 20: learning rate decays linearly to 0.
    pub lr_decay: bool,
    /// Eq. 21: clip range decays linearly to 0.
    pub clip_decay: bool,
}

impl Default for Tricks {
    fn default() -> Self {
        Tricks {
            shared_trunk: true,
            entropy: true,
            domain_randomisation: true,
            obs_norm: true,
            adv_norm: true,
            value_norm: true,
            orthogonal_init: true,
            lr_decay: true,
            clip_decay: true,
        }
    }
}

/// TRPO's own settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrpoConfig {
    /// KL constraint δ on the mean KL(old ‖ new).
    pub max_kl: f64,
    /// Conjugate-gradient iterations.
    pub cg_iters: usize,
    /// Damping added to the Fisher matrix.
    pub damping: f64,
    /// Line-search halvings.
    pub backtracks: usize,
    /// Value-function epochs per update (Adam, minibatches of `minibatch_size`).
    pub vf_epochs: usize,
}

impl Default for TrpoConfig {
    fn default() -> Self {
        TrpoConfig {
            max_kl: 0.01,
            cg_iters: 10,
            damping: 0.1,
            backtracks: 10,
            vf_epochs: 5,
        }
    }
}

/// A training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Algorithm.
    pub algorithm: Algorithm,
    /// Scenario name.
    pub scenario: String,
    /// A `strike` scenario's package (default: the built-in 4v2): the stage of a
    /// curriculum over package sizes, one network for all (the `unit` layout).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub package: Option<crate::sim::Package>,
    /// A `strike` scenario's map side, km (default 200).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map_size_km: Option<f64>,
    /// Seed of everything random in the run (initialisation, starts, actions).
    pub seed: u64,
    /// Environment steps to train for.
    pub total_steps: u64,
    /// Environments stepped together.
    pub num_envs: usize,
    /// Steps per environment per round; a round is `num_envs × num_steps` transitions.
    pub num_steps: usize,
    /// Adam learning rate (Table 5: 3e-4).
    pub lr: f64,
    /// Discount γ (Table 5: 0.995).
    pub gamma: f64,
    /// GAE λ (Table 5: 0.95).
    pub gae_lambda: f64,
    /// PPO clip ε (Table 5: 0.2).
    pub clip: f64,
    /// PPO epochs per round.
    pub epochs: usize,
    /// Minibatch size (Table 5: 64).
    pub minibatch_size: usize,
    /// Value-loss coefficient (eq. 16: 0.5).
    pub vf_coef: f64,
    /// Entropy coefficient (eq. 16: 0.01).
    pub ent_coef: f64,
    /// Global gradient-norm clip.
    pub max_grad_norm: f64,
    /// Hidden widths (the paper: two layers).
    pub hidden: Vec<usize>,
    /// Initial log standard deviation of the policy. The paper's setting, −0.5 on a
    /// heading of π·a, is about 110° of heading noise: too much to ever stumble on the
    /// fighter–decoy timing (issue 12's review).
    pub init_log_std: f32,
    /// The ceiling the log standard deviations are clamped to after every step (0.5 in
    /// the paper's setting). A noisy policy can survive to the step cap while its mean
    /// flies off the map, so a low ceiling keeps the noise from growing into that trap.
    pub log_std_max: f32,
    /// Beyond the paper: over the last `log_std_anneal` of training, the ceiling on log σ
    /// falls linearly from `log_std_max` to this value (unset: no annealing). The
    /// trainer scores a noisy policy and the bar its mean; a late, small σ lets the
    /// policy keep the tighter margins its mean can afford (issue 25).
    pub log_std_final: Option<f32>,
    /// The fraction of training, at its end, over which `log_std_final` is reached.
    pub log_std_anneal: f64,
    /// The initial bias of every speed output's mean head (0: mid speed, the paper's
    /// initialisation). With `mean_head = "linear"` it is the initial mean speed action
    /// itself (1: full speed); with `"tanh"` it is the pre-activation, so 1 starts at
    /// tanh(1) ≈ 0.76 of the action range (what issue 25's shipped recipes used). A
    /// policy that starts fast has to learn where to slow down, instead of learning to
    /// speed up from a weak pull.
    pub init_speed: f32,
    /// Beyond the paper: the mean head's activation. `tanh` (the paper's) saturates
    /// where the fast tactic flies; `linear` keeps its gradient there and clips the
    /// deterministic action (the exported graph ends in `Clip`, the contract unchanged).
    pub mean_head: MeanHead,
    /// Reward function.
    pub reward: RewardKind,
    /// Observation layout.
    pub observation: ObsLayout,
    /// What the heading output is measured from (`absolute`, the paper's, or
    /// `sam_relative`); recorded in the model's action layout.
    pub action_frame: ActionFrame,
    /// Training-only rules of the environments (off: the paper's episodes).
    pub rules: TrainingRules,
    /// The learning rate's decay (eq. 20) stops at this fraction of `lr` instead of 0.
    pub lr_floor: f64,
    /// The clip range's decay (eq. 21) stops at this fraction of `clip` instead of 0.
    pub clip_floor: f64,
    /// Start randomisation when `tricks.domain_randomisation` is on.
    pub randomisation: TrainRandomisation,
    /// Half-width of `local` randomisation, km.
    pub local_radius_km: f64,
    /// Switchable tricks.
    pub tricks: Tricks,
    /// TRPO settings.
    pub trpo: TrpoConfig,
    /// Evaluate on the small in-training set every this many rounds (0 = never).
    pub eval_every: usize,
    /// Situations per set (local, wide) in the in-training evaluation.
    pub eval_episodes: usize,
    /// Keep the network that scored best on the in-training evaluation (successes over
    /// both sets, then the shorter mean mission) and export it instead of the last one:
    /// checkpoint selection on the trainer's own evaluation set, never the held-out one.
    pub keep_best: bool,
    /// Beyond the paper: with `keep_best`, the `select_top` best networks of the
    /// in-training evaluations are kept and, at the end, scored again on this many
    /// starts per set of the same trainer's set; the best of them is exported (0 = off:
    /// the best on `eval_episodes`). A best of ~200 evaluations on a small set is partly
    /// luck; the larger set takes most of it out (issue 25).
    pub select_episodes: usize,
    /// Networks kept for the final selection on `select_episodes`.
    pub select_top: usize,
    /// Write a checkpoint every this many rounds (0 = only at the end).
    pub checkpoint_every: usize,
    /// Beyond the paper: transitions of scripted-tactic demonstrations to clone before
    /// reinforcement learning (0 = off, the paper's setting).
    pub bc_steps: u64,
    /// Epochs of behaviour cloning over the demonstrations.
    pub bc_epochs: usize,
    /// Adam step size of behaviour cloning and DAgger; unset = 3 × `lr` (so a gentle
    /// fine-tuning `lr` does not also starve the cloning).
    pub bc_lr: Option<f64>,
    /// Beyond the paper: DAgger rounds after cloning (0 = off). Each flies the current
    /// policy mean for `dagger_steps` transitions, labels every state it reaches with the
    /// scripted action, adds them to the demonstrations and refits for `dagger_epochs`.
    pub dagger_rounds: usize,
    /// Transitions flown by the learner per DAgger round.
    pub dagger_steps: u64,
    /// Epochs over the aggregated demonstrations after each DAgger round.
    pub dagger_epochs: usize,
    /// Beyond the paper: search-guided training (expert iteration), off unless
    /// `exit.every > 0`; see [`super::exit`].
    pub exit: ExitConfig,
    /// Beyond the paper: policy improvement at the policy's own states, off unless
    /// `improve.every > 0`; see [`super::improve`].
    pub improve: ImproveConfig,
    /// Beyond the paper: the exported (and evaluated) network is an exponential moving
    /// average of the trained one's weights, `ema ← ema·β + net·(1 − β)` after every
    /// round with β = `ema` (0 = off: the trained network itself). Averaging damps the
    /// last updates' noise, which a deterministic evaluation otherwise inherits.
    pub ema: f64,
    /// Beyond the paper: fine-tuning. A finished run directory whose exported network
    /// (the best one, with its `keep_best`) and normalisation statistics this run starts
    /// from, instead of a fresh initialisation; its noise is the source's (at most
    /// `log_std_max`), its optimiser, schedules and search buffer start afresh. The
    /// source must have this run's scenario, layouts, normalisation tricks, trunk
    /// sharing and depth; wider layers are grown from it without changing what it
    /// computes (`ActorCritic::widened`).
    pub init_from: Option<std::path::PathBuf>,
    /// Run the algorithm's own update every round (off: only the search-guided steps
    /// learn, a pure distillation of the search; needs `exit.every > 0`). The rollouts
    /// still run, for the normalisation statistics and the training metrics.
    pub rl: bool,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            algorithm: Algorithm::Ppo,
            scenario: "fighter-jammer".into(),
            package: None,
            map_size_km: None,
            seed: 1,
            total_steps: 2_000_000,
            num_envs: 8,
            num_steps: 128,
            lr: 3e-4,
            gamma: 0.995,
            gae_lambda: 0.95,
            clip: 0.2,
            epochs: 10,
            minibatch_size: 64,
            vf_coef: 0.5,
            ent_coef: 0.01,
            max_grad_norm: 0.5,
            hidden: vec![64, 64],
            init_log_std: -0.5,
            log_std_max: 0.5,
            log_std_final: None,
            log_std_anneal: 0.3,
            init_speed: 0.0,
            mean_head: MeanHead::Tanh,
            reward: RewardKind::Shaped,
            observation: ObsLayout::Markov,
            action_frame: ActionFrame::Absolute,
            rules: TrainingRules::default(),
            lr_floor: 0.0,
            clip_floor: 0.0,
            randomisation: TrainRandomisation::Mixed,
            local_radius_km: 10.0,
            tricks: Tricks::default(),
            trpo: TrpoConfig::default(),
            eval_every: 10,
            eval_episodes: 100,
            checkpoint_every: 50,
            keep_best: false,
            select_episodes: 0,
            select_top: 5,
            bc_steps: 0,
            bc_epochs: 10,
            bc_lr: None,
            dagger_rounds: 0,
            dagger_steps: 100_000,
            dagger_epochs: 3,
            exit: ExitConfig::default(),
            improve: ImproveConfig::default(),
            ema: 0.0,
            init_from: None,
            rl: true,
        }
    }
}

impl TrainConfig {
    /// Defaults for `algorithm` (A2C: short rounds and one step per round; TRPO:
    /// separate actor and critic, as its natural gradient is for the policy alone).
    pub fn for_algorithm(algorithm: Algorithm) -> TrainConfig {
        let mut c = TrainConfig {
            algorithm,
            ..TrainConfig::default()
        };
        match algorithm {
            Algorithm::Ppo => {}
            Algorithm::A2c => {
                c.num_steps = 16;
                c.epochs = 1;
                c.lr = 7e-4;
                c.eval_every = 80;
                c.checkpoint_every = 400;
            }
            Algorithm::Trpo => {
                c.tricks.shared_trunk = false;
                c.epochs = 1;
            }
        }
        c
    }

    /// Transitions per round.
    pub fn batch_size(&self) -> usize {
        self.num_envs * self.num_steps
    }

    /// Rounds in the run.
    pub fn num_rounds(&self) -> usize {
        (self.total_steps as usize)
            .div_ceil(self.batch_size())
            .max(1)
    }

    /// The Adam learning rate at `frac`, the remaining fraction of training (1 at the
    /// first round, falling linearly towards 0 at the last): `lr · max(frac, lr_floor)`
    /// when `tricks.lr_decay` is on (eq. 20), else the constant `lr`.
    pub fn lr_at(&self, frac: f64) -> f64 {
        if self.tricks.lr_decay {
            self.lr * frac.max(self.lr_floor)
        } else {
            self.lr
        }
    }

    /// PPO's clip range ε at `frac`, the remaining fraction of training (1 → 0):
    /// `clip · max(frac, clip_floor)` when `tricks.clip_decay` is on (eq. 21), else the
    /// constant `clip`.
    pub fn clip_at(&self, frac: f64) -> f64 {
        if self.tricks.clip_decay {
            self.clip * frac.max(self.clip_floor)
        } else {
            self.clip
        }
    }

    /// The ceiling on log σ at `frac`, the remaining fraction of training (1 → 0):
    /// `log_std_max` until `frac` falls below `log_std_anneal`, then linearly down to
    /// `log_std_final` at the end (when set).
    pub fn log_std_ceiling(&self, frac: f64) -> f32 {
        match self.log_std_final {
            Some(last) if frac < self.log_std_anneal => {
                let t = (frac / self.log_std_anneal) as f32;
                last + (self.log_std_max - last) * t
            }
            _ => self.log_std_max,
        }
    }

    /// The entropy-bonus coefficient of the loss (eq. 16): `ent_coef` when
    /// `tricks.entropy` is on (eq. 15), else 0.
    pub fn entropy_coef(&self) -> f64 {
        if self.tricks.entropy {
            self.ent_coef
        } else {
            0.0
        }
    }

    /// Checks the settings; each problem is named.
    pub fn validate(&self) -> Result<(), String> {
        let mut p = Vec::new();
        if self.num_envs == 0 || self.num_steps == 0 {
            p.push("num_envs and num_steps must be positive");
        }
        if self.minibatch_size == 0 {
            p.push("minibatch_size must be positive");
        }
        if !(0.0..=1.0).contains(&self.gamma) || !(0.0..=1.0).contains(&self.gae_lambda) {
            p.push("gamma and gae_lambda must lie in [0, 1]");
        }
        if self.lr <= 0.0 || self.lr.is_nan() {
            p.push("lr must be positive");
        }
        if !(0.0..=1.0).contains(&self.lr_floor) || !(0.0..=1.0).contains(&self.clip_floor) {
            p.push("lr_floor and clip_floor must lie in [0, 1]");
        }
        if self.log_std_max.is_nan()
            || self.log_std_max < -5.0
            || self.init_log_std > self.log_std_max
        {
            p.push("log_std_max must be at least -5 and at least init_log_std");
        }
        if let Some(last) = self.log_std_final {
            if !(-5.0..=self.log_std_max).contains(&last) {
                p.push("log_std_final must lie in [-5, log_std_max]");
            }
        }
        if !(self.log_std_anneal > 0.0 && self.log_std_anneal <= 1.0) {
            p.push("log_std_anneal must lie in (0, 1]");
        }
        if self.select_episodes > 0 && (!self.keep_best || self.select_top == 0) {
            p.push("select_episodes needs keep_best = true and select_top > 0");
        }
        if !(-1.0..=1.0).contains(&self.init_speed) {
            p.push("init_speed must lie in [-1, 1]");
        }
        if self.hidden.is_empty() {
            p.push("hidden needs at least one layer");
        }
        if !self.rl && self.exit.every == 0 {
            p.push("rl = false needs exit.every > 0 (only search-guided training would be left to learn after the warm start)");
        }
        p.extend(self.improve.problems());
        if !(0.0..1.0).contains(&self.ema) {
            p.push("ema must lie in [0, 1)");
        }
        if self.improve.every > 0 && self.algorithm != Algorithm::Ppo {
            p.push("improve needs algorithm = \"ppo\" (its labels enter PPO's loss)");
        }
        if self.algorithm == Algorithm::Trpo && self.tricks.shared_trunk {
            p.push("trpo needs tricks.shared_trunk = false (its natural gradient is for the policy alone)");
        }
        if p.is_empty() {
            Ok(())
        } else {
            Err(p.join("; "))
        }
    }
}

/// The scenario of `cfg` with its reward and observation.
pub fn base_scenario(cfg: &TrainConfig) -> anyhow::Result<crate::sim::Scenario> {
    use anyhow::Context;
    let mut sc = crate::sim::Scenario::by_name(&cfg.scenario)
        .with_context(|| format!("unknown scenario `{}`", cfg.scenario))?;
    if cfg.package.is_some() || cfg.map_size_km.is_some() {
        anyhow::ensure!(
            sc.family == crate::sim::Family::Strike,
            "package and map_size_km are for the strike family, not `{}`",
            cfg.scenario
        );
        let mut p = crate::sim::Scenario::strike(
            cfg.package.unwrap_or(crate::sim::Package::DEFAULT),
            cfg.map_size_km
                .unwrap_or(crate::sim::package::STRIKE_MAP_KM),
        );
        p.name = sc.name.clone();
        p.flight = sc.flight;
        p.start_margin_km = sc.start_margin_km;
        sc = p;
    }
    sc.reward = cfg.reward;
    sc.observation = cfg.observation;
    sc.action_frame = cfg.action_frame;
    Ok(sc)
}
