//! Pieces every trainer shares: running statistics, Adam, gradient clipping, rollout
//! collection, GAE, and the per-sample policy-gradient loss.

// Index loops mirror the maths (sample i, feature k) in the numeric kernels.
#![allow(clippy::needless_range_loop)]

use serde::{Deserialize, Serialize};

use super::grad::{backward, forward, Tape};
use crate::policy::network::ActorCritic;
use crate::rng::Rng;
use crate::sim::{vec_env::EpisodeEnd, VecEnv};

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Running mean and variance (Chan et al.'s parallel update), for the observation
/// Z-score (eq. 17) and the value-target normalisation (eq. 19).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningStats {
    /// Per-feature mean.
    pub mean: Vec<f64>,
    /// Per-feature variance.
    pub var: Vec<f64>,
    /// Samples seen (starts at a tiny value so the first update dominates).
    pub count: f64,
}

impl RunningStats {
    /// Statistics of `dim` features.
    pub fn new(dim: usize) -> RunningStats {
        RunningStats {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
        }
    }

    /// Adds the rows of `xs` (`n × dim`).
    pub fn update(&mut self, xs: &[f32]) {
        let d = self.mean.len();
        let n = xs.len() / d;
        if n == 0 {
            return;
        }
        for k in 0..d {
            let col = (0..n).map(|i| xs[i * d + k] as f64);
            let bm = col.clone().sum::<f64>() / n as f64;
            let bv = col.map(|x| (x - bm).powi(2)).sum::<f64>() / n as f64;
            let delta = bm - self.mean[k];
            let tot = self.count + n as f64;
            self.mean[k] += delta * n as f64 / tot;
            let m2 = self.var[k] * self.count
                + bv * n as f64
                + delta * delta * self.count * n as f64 / tot;
            self.var[k] = m2 / tot;
        }
        self.count += n as f64;
    }

    /// Standard deviations with a floor, as f32.
    pub fn std_f32(&self) -> Vec<f32> {
        self.var
            .iter()
            .map(|v| (v + 1e-8).sqrt().max(1e-4) as f32)
            .collect()
    }

    /// Means as f32.
    pub fn mean_f32(&self) -> Vec<f32> {
        self.mean.iter().map(|&m| m as f32).collect()
    }
}

/// Adam (Kingma & Ba) over a network's parameter slices; plain Adam, no weight decay.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    /// First moments, per slice.
    pub m: Vec<Vec<f32>>,
    /// Second moments, per slice.
    pub v: Vec<Vec<f32>>,
    /// Steps taken.
    pub t: u64,
    /// ε (1e-5, as in the PPO implementations).
    pub eps: f32,
}

impl Adam {
    /// Moments shaped like `params`.
    pub fn new(params: &[&[f32]]) -> Adam {
        Adam {
            m: params.iter().map(|p| vec![0.0; p.len()]).collect(),
            v: params.iter().map(|p| vec![0.0; p.len()]).collect(),
            t: 0,
            eps: 1e-5,
        }
    }

    /// One step: `params -= lr · m̂ / (√v̂ + ε)`.
    pub fn step(&mut self, params: Vec<&mut [f32]>, grads: Vec<&[f32]>, lr: f64) {
        let (b1, b2) = (0.9f32, 0.999f32);
        self.t += 1;
        let c1 = 1.0 - b1.powi(self.t as i32);
        let c2 = 1.0 - b2.powi(self.t as i32);
        let lr = lr as f32;
        for (k, (p, g)) in params.into_iter().zip(grads).enumerate() {
            let (m, v) = (&mut self.m[k], &mut self.v[k]);
            for i in 0..p.len() {
                m[i] = b1 * m[i] + (1.0 - b1) * g[i];
                v[i] = b2 * v[i] + (1.0 - b2) * g[i] * g[i];
                p[i] -= lr * (m[i] / c1) / ((v[i] / c2).sqrt() + self.eps);
            }
        }
    }
}

/// Scales `grads` so that their global L2 norm is at most `max_norm`; returns the norm
/// before clipping.
pub fn clip_grad_norm(grads: &mut ActorCritic, max_norm: f64) -> f64 {
    let norm = grads
        .param_slices()
        .iter()
        .flat_map(|s| s.iter())
        .map(|&g| (g as f64).powi(2))
        .sum::<f64>()
        .sqrt();
    if norm > max_norm && norm > 0.0 {
        let s = (max_norm / norm) as f32;
        for p in grads.param_slices_mut() {
            p.iter_mut().for_each(|g| *g *= s);
        }
    }
    norm
}

/// The tail of every supervised update (cloning, search-guided training): the backward
/// pass of `tape` from the gradients of the policy mean `dmu` and the value `dv` (no
/// gradient on log σ), clipped to a global norm of `max_norm`, then one Adam step of
/// size `lr` on `net`.
pub fn supervised_step(
    net: &mut ActorCritic,
    adam: &mut Adam,
    tape: &Tape,
    dmu: &[f32],
    dv: &[f32],
    max_norm: f64,
    lr: f64,
) {
    let mut g = net.zeros_like();
    backward(net, tape, dmu, dv, &vec![0.0; net.act_dim], &mut g);
    clip_grad_norm(&mut g, max_norm);
    adam.step(net.param_slices_mut(), g.param_slices(), lr);
}

/// The floor of the policy's log standard deviations.
pub const LOG_STD_MIN: f32 = -5.0;

/// Keeps the policy's log standard deviations in [[`LOG_STD_MIN`], `max`] (the
/// config's `log_std_max`), after every update of every algorithm.
pub fn clamp_log_std(net: &mut ActorCritic, max: f32) {
    net.log_std
        .iter_mut()
        .for_each(|l| *l = l.clamp(LOG_STD_MIN, max));
}

/// log N(a; mu, σ) summed over action dimensions.
pub fn gaussian_logp(a: &[f32], mu: &[f32], log_std: &[f32]) -> f64 {
    let mut lp = 0.0;
    for k in 0..a.len() {
        let s = (log_std[k] as f64).exp();
        let z = (a[k] - mu[k]) as f64 / s;
        lp += -0.5 * z * z - log_std[k] as f64 - 0.5 * LN_2PI;
    }
    lp
}

/// Entropy of the diagonal Gaussian (state independent).
pub fn gaussian_entropy(log_std: &[f32]) -> f64 {
    log_std.iter().map(|&l| l as f64 + 0.5 + 0.5 * LN_2PI).sum()
}

/// Transitions of one round, time-major (`t × num_envs + e`).
#[derive(Clone, Debug, Default)]
pub struct Rollout {
    /// Environments.
    pub num_envs: usize,
    /// Steps per environment.
    pub num_steps: usize,
    /// Raw observations, `T·N × obs_dim`.
    pub obs: Vec<f32>,
    /// Sampled (unclipped) actions, `T·N × act_dim`.
    pub actions: Vec<f32>,
    /// log π_old(a|s).
    pub logp: Vec<f64>,
    /// V_old(s), in return units.
    pub values: Vec<f32>,
    /// Rewards.
    pub rewards: Vec<f32>,
    /// Terminal transitions.
    pub terminated: Vec<bool>,
    /// Truncated transitions.
    pub truncated: Vec<bool>,
    /// V(final observation) for truncated transitions (the bootstrap), else 0.
    pub bootstrap: Vec<f32>,
    /// V(s_T) of the observation after the last step.
    pub last_values: Vec<f32>,
    /// Episodes that ended during the round.
    pub ended: Vec<EpisodeEnd>,
}

/// Real-unit values of a tape.
pub fn tape_values(net: &ActorCritic, tape: &Tape) -> Vec<f32> {
    tape.v
        .iter()
        .map(|v| v * net.value_scale + net.value_offset)
        .collect()
}

/// Runs `num_steps` steps of every environment with actions sampled from `net`.
/// `obs` holds the current observations and is advanced.
pub fn collect(
    net: &ActorCritic,
    venv: &mut VecEnv,
    obs: &mut Vec<f32>,
    num_steps: usize,
    rng: &mut Rng,
) -> Rollout {
    let n = venv.len();
    let (d, a_dim) = (venv.obs_dim(), venv.act_dim());
    let mut r = Rollout {
        num_envs: n,
        num_steps,
        ..Rollout::default()
    };
    let std: Vec<f32> = net.log_std.iter().map(|l| l.exp()).collect();
    for _ in 0..num_steps {
        let tape = forward(net, obs);
        let values = tape_values(net, &tape);
        let mut actions = vec![0.0f32; n * a_dim];
        for e in 0..n {
            let mu = &tape.mu[e * a_dim..(e + 1) * a_dim];
            let a = &mut actions[e * a_dim..(e + 1) * a_dim];
            for k in 0..a_dim {
                a[k] = mu[k] + std[k] * rng.normal() as f32;
            }
            r.logp.push(gaussian_logp(a, mu, &net.log_std));
        }
        let step = venv
            .step(&actions)
            .expect("action length matches the environments");
        r.obs.extend_from_slice(obs);
        r.actions.extend_from_slice(&actions);
        r.values.extend_from_slice(&values);
        r.rewards.extend_from_slice(&step.rewards);
        r.terminated.extend_from_slice(&step.terminated);
        r.truncated.extend_from_slice(&step.truncated);
        let finals: Vec<(usize, &Vec<f32>)> = step
            .final_obs
            .iter()
            .enumerate()
            .filter_map(|(e, o)| o.as_ref().map(|o| (e, o)))
            .collect();
        let mut boot = vec![0.0f32; n];
        if !finals.is_empty() {
            let flat: Vec<f32> = finals.iter().flat_map(|(_, o)| o.iter().copied()).collect();
            let vt = forward(net, &flat);
            for ((e, _), v) in finals.iter().zip(tape_values(net, &vt)) {
                boot[*e] = v;
            }
        }
        r.bootstrap.extend_from_slice(&boot);
        r.ended.extend(step.ended);
        *obs = step.obs;
        debug_assert_eq!(obs.len(), n * d);
    }
    r.last_values = tape_values(net, &forward(net, obs));
    r
}

/// Generalised advantage estimation (eq. 11) with the truncation bootstrap: at a
/// truncated step the next value is V(final observation), at a terminal step 0, and
/// the recursion never crosses an episode boundary. Returns (advantages, returns).
pub fn gae(r: &Rollout, gamma: f64, lambda: f64) -> (Vec<f32>, Vec<f32>) {
    let (n, t_len) = (r.num_envs, r.num_steps);
    let mut adv = vec![0.0f32; n * t_len];
    let mut running = vec![0.0f64; n];
    for t in (0..t_len).rev() {
        for e in 0..n {
            let i = t * n + e;
            let mut next_v = if t + 1 == t_len {
                r.last_values[e]
            } else {
                r.values[(t + 1) * n + e]
            } as f64;
            if r.truncated[i] {
                next_v = r.bootstrap[i] as f64;
            }
            let nonterminal = if r.terminated[i] { 0.0 } else { 1.0 };
            let cont = if r.terminated[i] || r.truncated[i] {
                0.0
            } else {
                1.0
            };
            let delta = r.rewards[i] as f64 + gamma * next_v * nonterminal - r.values[i] as f64;
            running[e] = delta + gamma * lambda * cont * running[e];
            adv[i] = running[e] as f32;
        }
    }
    let ret = adv.iter().zip(&r.values).map(|(a, v)| a + v).collect();
    (adv, ret)
}

/// Normalises advantages to zero mean and unit variance (eq. 18).
pub fn normalise_advantages(adv: &mut [f32]) {
    let n = adv.len() as f64;
    if n < 2.0 {
        return;
    }
    let mean = adv.iter().map(|&a| a as f64).sum::<f64>() / n;
    let std = (adv.iter().map(|&a| (a as f64 - mean).powi(2)).sum::<f64>() / n).sqrt();
    adv.iter_mut()
        .for_each(|a| *a = ((*a as f64 - mean) / (std + 1e-8)) as f32);
}

/// The policy surrogate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surrogate {
    /// PPO's clipped ratio objective (eq. 10) with clip ε.
    Clipped(f64),
    /// The plain policy gradient −log π · A (A2C).
    Vanilla,
}

/// Diagnostics of one minibatch.
#[derive(Clone, Copy, Debug, Default)]
pub struct LossStats {
    /// Policy loss.
    pub policy_loss: f64,
    /// Value loss.
    pub value_loss: f64,
    /// Entropy.
    pub entropy: f64,
    /// Approximate KL(old ‖ new) ((r − 1) − log r estimator).
    pub approx_kl: f64,
    /// Fraction of samples whose ratio was clipped.
    pub clipfrac: f64,
}

/// Inputs of a minibatch loss.
pub struct Minibatch<'a> {
    /// Raw observations.
    pub obs: &'a [f32],
    /// Actions taken.
    pub actions: &'a [f32],
    /// Old log-probabilities.
    pub logp_old: &'a [f64],
    /// Advantages (already normalised if the trick is on).
    pub adv: &'a [f32],
    /// Value targets in the value head's units.
    pub targets: &'a [f32],
}

/// Loss coefficients.
pub struct Coefs {
    /// Value-loss coefficient.
    pub vf: f64,
    /// Entropy coefficient (0 when the trick is off).
    pub ent: f64,
}

/// Accumulates into `grads` the gradient of
/// `policy_loss + vf·mean((v − target)²) − ent·H` (eq. 16) over a minibatch.
pub fn loss_and_grad(
    net: &ActorCritic,
    mb: &Minibatch,
    surrogate: Surrogate,
    coefs: &Coefs,
    grads: &mut ActorCritic,
) -> LossStats {
    let tape = forward(net, mb.obs);
    let (n, a_dim) = (tape.n, net.act_dim);
    let inv_n = 1.0 / n as f64;
    let var: Vec<f64> = net
        .log_std
        .iter()
        .map(|&l| ((l as f64) * 2.0).exp())
        .collect();
    let mut dmu = vec![0.0f32; n * a_dim];
    let mut dv = vec![0.0f32; n];
    let mut dlog_std = vec![0.0f32; a_dim];
    let mut s = LossStats::default();
    for i in 0..n {
        let a = &mb.actions[i * a_dim..(i + 1) * a_dim];
        let mu = &tape.mu[i * a_dim..(i + 1) * a_dim];
        let logp = gaussian_logp(a, mu, &net.log_std);
        let adv = mb.adv[i] as f64;
        let log_ratio = logp - mb.logp_old[i];
        let ratio = log_ratio.exp();
        // d(loss)/d(logp) for this sample.
        let dlogp = match surrogate {
            Surrogate::Clipped(eps) => {
                let unclipped = ratio * adv;
                let clipped = ratio.clamp(1.0 - eps, 1.0 + eps) * adv;
                s.policy_loss -= unclipped.min(clipped) * inv_n;
                if (ratio - 1.0).abs() > eps {
                    s.clipfrac += inv_n;
                }
                if unclipped <= clipped {
                    -adv * ratio * inv_n
                } else {
                    0.0
                }
            }
            Surrogate::Vanilla => {
                s.policy_loss -= logp * adv * inv_n;
                -adv * inv_n
            }
        };
        s.approx_kl += ((ratio - 1.0) - log_ratio) * inv_n;
        if dlogp != 0.0 {
            for k in 0..a_dim {
                let diff = (a[k] - mu[k]) as f64;
                dmu[i * a_dim + k] = (dlogp * diff / var[k]) as f32;
                dlog_std[k] += (dlogp * (diff * diff / var[k] - 1.0)) as f32;
            }
        }
        let err = (tape.v[i] - mb.targets[i]) as f64;
        s.value_loss += err * err * inv_n;
        dv[i] = (coefs.vf * 2.0 * err * inv_n) as f32;
    }
    s.entropy = gaussian_entropy(&net.log_std);
    // −ent·H: dH/dlog σ_k = 1.
    dlog_std.iter_mut().for_each(|g| *g -= coefs.ent as f32);
    backward(net, &tape, &dmu, &dv, &dlog_std, grads);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rollout(
        rewards: &[f32],
        values: &[f32],
        term: &[bool],
        trunc: &[bool],
        boot: &[f32],
        last: f32,
    ) -> Rollout {
        Rollout {
            num_envs: 1,
            num_steps: rewards.len(),
            rewards: rewards.to_vec(),
            values: values.to_vec(),
            terminated: term.to_vec(),
            truncated: trunc.to_vec(),
            bootstrap: boot.to_vec(),
            last_values: vec![last],
            ..Rollout::default()
        }
    }

    #[test]
    fn gae_by_hand_with_termination_and_truncation() {
        let (g, l) = (0.9, 0.8);
        // Steps 0-1: episode 1 terminates at 1. Step 2: episode 2 truncates (bootstrap
        // 5.0). Step 3: episode 3 continues into V(s_T) = 2.0.
        let r = rollout(
            &[1.0, 2.0, 3.0, 4.0],
            &[0.5, 0.25, 1.0, 1.5],
            &[false, true, false, false],
            &[false, false, true, false],
            &[0.0, 0.0, 5.0, 0.0],
            2.0,
        );
        let (adv, ret) = gae(&r, g, l);
        let d3 = 4.0 + g * 2.0 - 1.5;
        let d2 = 3.0 + g * 5.0 - 1.0; // bootstrap, no recursion across the boundary
        let d1 = 2.0 - 0.25; // terminal: no next value
        let d0 = 1.0 + g * 0.25 - 0.5;
        let want = [d0 + g * l * d1, d1, d2, d3];
        for i in 0..4 {
            assert!(
                (adv[i] as f64 - want[i]).abs() < 1e-5,
                "{i}: {} vs {}",
                adv[i],
                want[i]
            );
            assert!((ret[i] - (adv[i] + r.values[i])).abs() < 1e-6);
        }
    }

    #[test]
    fn truncation_bootstraps_but_termination_does_not() {
        let base = |term, trunc| rollout(&[1.0], &[0.0], &[term], &[trunc], &[10.0], 10.0);
        assert!((gae(&base(false, true), 0.5, 1.0).0[0] - 6.0).abs() < 1e-6);
        assert!((gae(&base(true, false), 0.5, 1.0).0[0] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn advantage_normalisation_gives_zero_mean_unit_std() {
        let mut a = vec![1.0, 2.0, 3.0, 10.0];
        normalise_advantages(&mut a);
        let mean: f32 = a.iter().sum::<f32>() / 4.0;
        let var: f32 = a.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / 4.0;
        assert!(mean.abs() < 1e-6 && (var - 1.0).abs() < 1e-4);
    }

    #[test]
    fn clipped_loss_stops_gradient_outside_the_trust_region() {
        use crate::policy::network::NetShape;
        let mut rng = Rng::seed_from_u64(3);
        let net = ActorCritic::new(3, 2, &NetShape::default(), true, &mut rng);
        let obs = vec![0.1, 0.2, 0.3];
        let tape = forward(&net, &obs);
        let actions = vec![tape.mu[0] + 0.3, tape.mu[1] - 0.2];
        let logp = gaussian_logp(&actions, &tape.mu, &net.log_std);
        let coefs = Coefs { vf: 0.0, ent: 0.0 };
        let grad_norm = |logp_old: f64, adv: f32| {
            let mb = Minibatch {
                obs: &obs,
                actions: &actions,
                logp_old: &[logp_old],
                adv: &[adv],
                targets: &[0.0],
            };
            let mut g = net.zeros_like();
            let s = loss_and_grad(&net, &mb, Surrogate::Clipped(0.2), &coefs, &mut g);
            let norm: f64 = g
                .param_slices()
                .iter()
                .flat_map(|s| s.iter())
                .map(|&x| (x as f64).powi(2))
                .sum();
            (s, norm)
        };
        // ratio = 1: gradient flows, loss = −A.
        let (s, n) = grad_norm(logp, 1.0);
        assert!((s.policy_loss + 1.0).abs() < 1e-9 && n > 0.0);
        // ratio = e^0.5 > 1.2 with A > 0: clipped, no gradient, loss = −1.2·A.
        let (s, n) = grad_norm(logp - 0.5, 1.0);
        assert!((s.policy_loss + 1.2).abs() < 1e-9, "{}", s.policy_loss);
        assert_eq!(n, 0.0);
        assert!((s.clipfrac - 1.0).abs() < 1e-12);
        // ratio > 1.2 with A < 0: the unclipped term is the smaller one, gradient flows.
        let (_, n) = grad_norm(logp - 0.5, -1.0);
        assert!(n > 0.0);
    }

    /// Eq. 16 written out independently of [`loss_and_grad`]: the surrogate (clipped
    /// ratio or vanilla −log π·A) plus `vf`·mean((v − target)²) minus `ent`·H, from a
    /// plain forward pass, accumulated in f64.
    fn reference_loss(
        net: &ActorCritic,
        mb: &Minibatch,
        surrogate: Surrogate,
        coefs: &Coefs,
    ) -> f64 {
        let t = forward(net, mb.obs);
        let (n, a_dim) = (t.n, net.act_dim);
        let mut policy = 0.0;
        let mut value = 0.0;
        for i in 0..n {
            let logp = gaussian_logp(
                &mb.actions[i * a_dim..(i + 1) * a_dim],
                &t.mu[i * a_dim..(i + 1) * a_dim],
                &net.log_std,
            );
            let adv = mb.adv[i] as f64;
            let ratio = (logp - mb.logp_old[i]).exp();
            policy -= match surrogate {
                Surrogate::Clipped(eps) => {
                    (ratio * adv).min(ratio.clamp(1.0 - eps, 1.0 + eps) * adv)
                }
                Surrogate::Vanilla => logp * adv,
            };
            value += ((t.v[i] - mb.targets[i]) as f64).powi(2);
        }
        let entropy: f64 = net
            .log_std
            .iter()
            .map(|&l| l as f64 + 0.5 + 0.5 * LN_2PI)
            .sum();
        policy / n as f64 + coefs.vf * value / n as f64 - coefs.ent * entropy
    }

    #[test]
    fn whole_ppo_loss_gradient_matches_finite_differences() {
        use crate::policy::network::NetShape;
        // Old log-probabilities are set so that each sample has a chosen ratio π/π_old:
        // inside the clip range, above and below it, with both signs of advantage, so
        // that every branch of the clipped surrogate is taken (A > 0 with r > 1 + ε and
        // A < 0 with r < 1 − ε are clipped, no gradient; the other two outside cases
        // keep the unclipped term). Every ratio is ≥ 0.1 away from the kinks at 1 ± ε,
        // far beyond what the ±eps parameter bumps move it.
        const RATIOS: [f64; 8] = [0.55, 0.7, 0.93, 1.0, 1.07, 1.3, 1.45, 1.8];
        for shared in [true, false] {
            let mut rng = Rng::seed_from_u64(if shared { 21 } else { 22 });
            let (d, a_dim, n) = (4, 2, 2 * RATIOS.len());
            let shape = NetShape {
                hidden: vec![8, 6],
                shared,
            };
            let mut net = ActorCritic::new(d, a_dim, &shape, true, &mut rng);
            // Non-trivial everywhere: normalisation, a mean away from 0, a value head
            // that is not zero at initialisation, log σ different per dimension.
            net.obs_mean = (0..d).map(|_| rng.range(-0.3, 0.3) as f32).collect();
            net.obs_std = (0..d).map(|_| rng.range(0.5, 2.0) as f32).collect();
            net.mu_head.w.iter_mut().for_each(|w| *w *= 20.0);
            net.v_head
                .w
                .iter_mut()
                .for_each(|w| *w = rng.range(-1.0, 1.0) as f32);
            net.log_std = vec![-0.4, -0.9];
            let obs: Vec<f32> = (0..n * d).map(|_| rng.range(-1.5, 1.5) as f32).collect();
            let tape = forward(&net, &obs);
            let std: Vec<f32> = net.log_std.iter().map(|l| l.exp()).collect();
            let actions: Vec<f32> = (0..n * a_dim)
                .map(|j| tape.mu[j] + std[j % a_dim] * rng.normal() as f32)
                .collect();
            let adv: Vec<f32> = (0..n)
                .map(|i| {
                    let m = rng.range(0.5, 1.5) as f32;
                    if i % 2 == 0 {
                        m
                    } else {
                        -m
                    }
                })
                .collect();
            // Sample i has ratio RATIOS[i / 2] at the base parameters and advantage sign
            // (−1)^i: all eight ratios with both signs.
            let logp_old: Vec<f64> = (0..n)
                .map(|i| {
                    let lp = gaussian_logp(
                        &actions[i * a_dim..(i + 1) * a_dim],
                        &tape.mu[i * a_dim..(i + 1) * a_dim],
                        &net.log_std,
                    );
                    lp - RATIOS[i / 2].ln()
                })
                .collect();
            let targets: Vec<f32> = (0..n).map(|_| rng.range(-2.0, 2.0) as f32).collect();
            let mb = Minibatch {
                obs: &obs,
                actions: &actions,
                logp_old: &logp_old,
                adv: &adv,
                targets: &targets,
            };
            let coefs = Coefs { vf: 0.7, ent: 0.3 };
            for surrogate in [Surrogate::Clipped(0.2), Surrogate::Vanilla] {
                let what = format!("shared={shared} {surrogate:?}");
                let mut g = net.zeros_like();
                let s = loss_and_grad(&net, &mb, surrogate, &coefs, &mut g);
                // The statistics are the terms of the same loss.
                let from_stats = s.policy_loss + coefs.vf * s.value_loss - coefs.ent * s.entropy;
                let reference = reference_loss(&net, &mb, surrogate, &coefs);
                assert!(
                    (from_stats - reference).abs() < 1e-9,
                    "{what}: loss {from_stats} vs reference {reference}"
                );
                if let Surrogate::Clipped(_) = surrogate {
                    // 5 of the 8 ratios lie outside [0.8, 1.2], each with both signs.
                    assert!(
                        (s.clipfrac - 10.0 / 16.0).abs() < 1e-9,
                        "{what}: {}",
                        s.clipfrac
                    );
                }
                let analytic: Vec<f32> = g.param_slices().concat();
                let mut numeric = Vec::with_capacity(analytic.len());
                let n_params = analytic.len();
                for idx in 0..n_params {
                    let eps = 1e-3f32;
                    let bumped = |delta: f32| {
                        let mut m = net.clone();
                        let mut j = 0;
                        let mut actual = 0.0;
                        for p in m.param_slices_mut() {
                            if idx < j + p.len() {
                                let old = p[idx - j];
                                p[idx - j] = old + delta;
                                actual = (p[idx - j] - old) as f64;
                                break;
                            }
                            j += p.len();
                        }
                        (reference_loss(&m, &mb, surrogate, &coefs), actual)
                    };
                    let ((lp, dp), (lm, dm)) = (bumped(eps), bumped(-eps));
                    numeric.push((lp - lm) / (dp - dm));
                }
                // Per entry: |numeric − analytic| ≤ 1e-3 + 1e-2·|numeric|. f32 forward
                // passes make the central difference noisy at about 1e-5 here.
                let mut worst = (0.0f64, 0usize);
                for (idx, (&num, &ana)) in numeric.iter().zip(&analytic).enumerate() {
                    let err = (num - ana as f64).abs() / (1e-3 + 1e-2 * num.abs());
                    if err > worst.0 {
                        worst = (err, idx);
                    }
                }
                let (err, idx) = worst;
                assert!(
                    err <= 1.0,
                    "{what}: parameter {idx} of {n_params}: numeric {} vs analytic {} \
                     (error {err:.3} of the tolerance)",
                    numeric[idx],
                    analytic[idx]
                );
                // And not vacuously: the gradient reaches every tensor kind.
                let nonzero = |v: &[f32]| v.iter().any(|x| x.abs() > 1e-3);
                assert!(nonzero(&g.log_std), "{what}: log σ");
                assert!(
                    nonzero(&g.v_head.w) && nonzero(&g.mu_head.w),
                    "{what}: heads"
                );
                assert!(nonzero(&g.actor[0].w), "{what}: trunk");
                eprintln!("{what}: {n_params} parameters, worst {err:.4} of tolerance at {idx}");
            }
        }
    }

    #[test]
    fn running_stats_match_batch_statistics() {
        let mut s = RunningStats::new(1);
        let xs: Vec<f32> = (0..100).map(|i| i as f32).collect();
        s.update(&xs[..30]);
        s.update(&xs[30..]);
        assert!((s.mean[0] - 49.5).abs() < 1e-3);
        assert!((s.var[0] - 833.25).abs() < 0.5);
    }
}
