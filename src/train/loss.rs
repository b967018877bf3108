//! The per-sample policy-gradient loss every algorithm minimises (eq. 16): the
//! diagonal Gaussian's log-probability and entropy (eq. 15), the clipped or vanilla
//! surrogate (eqs. 6–10), the value loss, and their gradient.

// Index loops mirror the maths (sample i, feature k) in the numeric kernels.
#![allow(clippy::needless_range_loop)]

use super::grad::{backward, forward};
use crate::policy::network::ActorCritic;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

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

/// A term added to every minibatch step of the policy-gradient loss (PPO's and A2C's),
/// e.g. the imitation of policy-improvement labels: its gradient goes into the same
/// gradient as the surrogate's, before the norm clip and the one Adam step.
pub trait AuxLoss {
    /// Accumulates the term's gradient at `net` into `grads`; returns its value.
    fn add_grad(&mut self, net: &ActorCritic, grads: &mut ActorCritic) -> f64;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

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
}
