//! Optional warm start (beyond the paper): behaviour cloning of the scripted tactic
//! before reinforcement learning. Demonstrations are collected on the training
//! environments (their own seed stream), the policy mean is regressed onto the scripted
//! actions and the value head onto the demonstrations' returns, then the configured
//! algorithm fine-tunes as usual. Off unless `bc_steps > 0`.
//!
//! Optionally DAgger rounds follow: the cloned policy flies, the expert labels the
//! states it reaches, and the policy is refitted on everything so far.
//!
//! The heading loss is periodic, (1 − cos πΔ)/π², because headings ±π are the same
//! direction: a squared error would average a target of +0.99 and −0.99 into 0, east.

use super::collect::{gae, Transitions};
use super::config::base_scenario;
use super::grad::forward;
use super::learner::Learner;
use super::optim::{supervised_step, Adam};
use crate::rng::Rng;
use crate::sim::tactic::scripted_action;
use crate::sim::ActionFrame;

/// Statistics of the warm start.
#[derive(Clone, Debug, Default)]
pub struct BcStats {
    /// Demonstration transitions.
    pub transitions: usize,
    /// Final mean policy loss.
    pub policy_loss: f64,
    /// Final mean value loss.
    pub value_loss: f64,
}

/// Demonstrations: observations, the expert's actions, and value targets.
#[derive(Default)]
struct Dataset {
    obs: Vec<f32>,
    actions: Vec<f32>,
    targets: Vec<f32>,
}

impl Dataset {
    fn len(&self, obs_dim: usize) -> usize {
        self.obs.len() / obs_dim
    }
}

/// Rolls `steps` steps on `venv` and labels every visited state with the scripted
/// action. The environments fly the expert's actions when `learner` is false
/// (demonstrations) and the current policy mean when it is true (DAgger: the states the
/// learner itself reaches, labelled by the expert). Returns the rollout (its `actions`
/// are the labels) and the Monte-Carlo returns of the flown actions (λ = 1, V = 0; the
/// unfinished tails are cut at the end).
fn label_rollout(
    st: &Learner<'_>,
    venv: &mut crate::sim::VecEnv,
    obs: &mut Vec<f32>,
    steps: usize,
    learner: bool,
) -> (Transitions, Vec<f32>) {
    let n = venv.len();
    let mut r = Transitions {
        num_envs: n,
        num_steps: steps,
        ..Transitions::default()
    };
    for _ in 0..steps {
        let labels: Vec<f32> = venv
            .envs()
            .iter()
            .flat_map(|e| scripted_action(e.scenario(), e.state()))
            .collect();
        let flown = if learner {
            forward(st.net, obs).mu
        } else {
            labels.clone()
        };
        let step = venv.step(&flown).expect("action length matches");
        r.obs.extend_from_slice(obs);
        r.actions.extend_from_slice(&labels);
        r.rewards.extend_from_slice(&step.rewards);
        r.terminated.extend_from_slice(&step.terminated);
        r.truncated.extend_from_slice(&step.truncated);
        r.bootstrap.extend(std::iter::repeat_n(0.0, n));
        r.values.extend(std::iter::repeat_n(0.0, n));
        *obs = step.obs;
    }
    r.last_values = vec![0.0; n];
    let (_, returns) = gae(&r, st.cfg.gamma, 1.0);
    (r, returns)
}

/// One sample's imitation loss of the policy mean `mu` on the label `target`, divided
/// by the minibatch size `m`, with its gradient written into `dmu`: periodic on headings
/// (the even components, when `frame`'s are angles), (1 − cos πΔ)/π², and squared on
/// speeds and turns, Δ²/2.
pub fn imitation_loss(
    frame: ActionFrame,
    mu: &[f32],
    target: &[f32],
    m: usize,
    dmu: &mut [f32],
) -> f64 {
    let pi = std::f32::consts::PI;
    let periodic = frame.heading_is_angle();
    let mut loss = 0.0;
    for k in 0..mu.len() {
        let delta = mu[k] - target[k];
        if periodic && k.is_multiple_of(2) {
            loss += ((1.0 - (pi * delta).cos()) / (pi * pi)) as f64 / m as f64;
            dmu[k] = (pi * delta).sin() / pi / m as f32;
        } else {
            loss += (0.5 * delta * delta) as f64 / m as f64;
            dmu[k] = delta / m as f32;
        }
    }
    loss
}

/// Value targets in the network's (possibly normalised) value scale.
fn value_targets(st: &Learner<'_>, returns: &[f32]) -> Vec<f32> {
    if st.cfg.tricks.value_norm {
        let (m, s) = (st.net.value_offset, st.net.value_scale);
        returns.iter().map(|x| (x - m) / s).collect()
    } else {
        returns.to_vec()
    }
}

/// `epochs` passes of minibatch regression of the policy mean onto the labels (periodic
/// loss on headings, squared on speeds) and of the value onto the targets.
fn fit(st: &mut Learner<'_>, data: &Dataset, epochs: usize, adam: &mut Adam, stats: &mut BcStats) {
    let cfg = st.cfg.clone();
    let (d, a_dim) = (st.net.obs_dim, st.net.act_dim);
    let mut idx: Vec<usize> = (0..data.len(d)).collect();
    for epoch in 0..epochs {
        st.rng.shuffle(&mut idx);
        let (mut pl, mut vl, mut batches) = (0.0, 0.0, 0.0);
        for chunk in idx.chunks(cfg.minibatch_size.max(1)) {
            let m = chunk.len();
            let mb_obs: Vec<f32> = chunk
                .iter()
                .flat_map(|&i| data.obs[i * d..(i + 1) * d].iter().copied())
                .collect();
            let tape = forward(st.net, &mb_obs);
            let mut dmu = vec![0.0f32; m * a_dim];
            let mut dv = vec![0.0f32; m];
            for (b, &i) in chunk.iter().enumerate() {
                let r = b * a_dim..(b + 1) * a_dim;
                pl += imitation_loss(
                    cfg.action_frame,
                    &tape.mu[r.clone()],
                    &data.actions[i * a_dim..(i + 1) * a_dim],
                    m,
                    &mut dmu[r],
                );
                let err = tape.v[b] - data.targets[i];
                vl += (err * err) as f64 / m as f64;
                dv[b] = (cfg.vf_coef as f32) * 2.0 * err / m as f32;
            }
            supervised_step(
                st.net,
                adam,
                &tape,
                &dmu,
                &dv,
                cfg.max_grad_norm,
                cfg.bc_lr.unwrap_or(cfg.lr * 3.0),
            );
            batches += 1.0;
        }
        stats.policy_loss = pl / batches;
        stats.value_loss = vl / batches;
        tracing::info!(
            epoch,
            transitions = data.len(d),
            policy_loss = stats.policy_loss,
            value_loss = stats.value_loss,
            "behaviour cloning"
        );
    }
}

/// Clones the scripted tactic into `st.net` (see the module docs), then runs the
/// configured DAgger rounds.
pub fn warm_start(st: &mut Learner<'_>, venv: &crate::sim::VecEnv) -> anyhow::Result<BcStats> {
    let cfg = st.cfg.clone();
    let _ = base_scenario(&cfg)?;
    let mut venv = venv.clone();
    let mut obs = venv.reset(Rng::derive(cfg.seed, 4).next_u64());
    let n = venv.len();
    let steps = (cfg.bc_steps as usize).div_ceil(n).max(1);
    let (r, returns) = label_rollout(st, &mut venv, &mut obs, steps, false);
    if cfg.tricks.obs_norm {
        st.obs_stats.update(&r.obs);
        st.net.obs_mean = st.obs_stats.mean_f32();
        st.net.obs_std = st.obs_stats.std_f32();
    }
    if cfg.tricks.value_norm {
        st.ret_stats.update(&returns);
        st.net.value_offset = st.ret_stats.mean[0] as f32;
        st.net.value_scale = st.ret_stats.std_f32()[0];
    }
    let mut data = Dataset {
        targets: value_targets(st, &returns),
        obs: r.obs,
        actions: r.actions,
    };
    let mut adam = Adam::new(&st.net.param_slices());
    let mut stats = BcStats::default();
    fit(st, &data, cfg.bc_epochs, &mut adam, &mut stats);
    // DAgger (Ross et al., 2011): fly the learner, label where it goes, refit. The
    // learner's own mistakes (drifting toward an edge, say) are states the expert never
    // visits, so plain cloning never learns to recover from them.
    let dagger_steps = (cfg.dagger_steps as usize).div_ceil(n).max(1);
    for round in 0..cfg.dagger_rounds {
        let (r, returns) = label_rollout(st, &mut venv, &mut obs, dagger_steps, true);
        let ends = r.terminated.iter().filter(|&&t| t).count();
        tracing::info!(round, episodes_ended = ends, "dagger");
        data.targets.extend(value_targets(st, &returns));
        data.obs.extend_from_slice(&r.obs);
        data.actions.extend_from_slice(&r.actions);
        fit(st, &data, cfg.dagger_epochs, &mut adam, &mut stats);
    }
    stats.transitions = data.len(st.net.obs_dim);
    st.net
        .log_std
        .iter_mut()
        .for_each(|l| *l = cfg.init_log_std);
    Ok(stats)
}
