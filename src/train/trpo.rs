//! TRPO, the paper's second baseline (Schulman et al. 2015): the natural-gradient
//! direction x ≈ F⁻¹g by conjugate gradient on the Fisher-vector product, the step
//! scaled to the KL radius δ and accepted by a backtracking line search that requires
//! surrogate improvement and mean KL ≤ δ. The critic is separate and fitted by Adam.
//!
//! Fisher-vector product for a Gaussian policy with state-independent σ:
//! F v = Jᵀ Σ⁻¹ J v / N for the mean parameters (J v exactly by forward mode,
//! Jᵀ(·) by one backward pass) plus 2·v on the log-σ block, plus damping.

use super::collect::{normalise_advantages, Transitions};
use super::grad::{backward, forward, jvp_mean, Tape};
use super::learner::Learner;
use super::loss::{
    gaussian_entropy, gaussian_logp, loss_and_grad, Coefs, LossStats, Minibatch, Surrogate,
};
use super::optim::{clamp_log_std, clip_grad_norm};
use crate::policy::network::ActorCritic;

/// The policy parameters as one vector (actor trunk, mean head, log-σ).
pub fn policy_vector(net: &ActorCritic) -> Vec<f32> {
    net.clone().policy_slices_mut().concat()
}

/// Writes a policy vector back into `net`.
pub fn set_policy_vector(net: &mut ActorCritic, v: &[f32]) {
    let mut k = 0;
    for s in net.policy_slices_mut() {
        s.copy_from_slice(&v[k..k + s.len()]);
        k += s.len();
    }
}

/// F·v at the tape's parameters (without damping).
pub fn fisher_vector_product(net: &ActorCritic, tape: &Tape, v: &[f32]) -> Vec<f32> {
    let mut t = net.zeros_like();
    set_policy_vector(&mut t, v);
    let jv = jvp_mean(net, tape, &t);
    let n = tape.n as f32;
    let a_dim = net.act_dim;
    let inv_var: Vec<f32> = net.log_std.iter().map(|l| (-2.0 * l).exp()).collect();
    let u: Vec<f32> = jv
        .iter()
        .enumerate()
        .map(|(i, x)| x * inv_var[i % a_dim] / n)
        .collect();
    let mut g = net.zeros_like();
    backward(net, tape, &u, &vec![0.0; tape.n], &vec![0.0; a_dim], &mut g);
    let mut fv = policy_vector(&g);
    let ls = fv.len() - a_dim;
    for k in 0..a_dim {
        fv[ls + k] = 2.0 * v[ls + k];
    }
    fv
}

/// Mean KL(old ‖ new) of diagonal Gaussians over a batch.
pub fn mean_kl(mu_old: &[f32], ls_old: &[f32], mu_new: &[f32], ls_new: &[f32]) -> f64 {
    let a_dim = ls_old.len();
    let n = mu_old.len() / a_dim;
    let mut kl = 0.0;
    for i in 0..n {
        for k in 0..a_dim {
            let (lo, ln) = (ls_old[k] as f64, ls_new[k] as f64);
            let d = (mu_old[i * a_dim + k] - mu_new[i * a_dim + k]) as f64;
            kl += ln - lo + ((2.0 * lo).exp() + d * d) / (2.0 * (2.0 * ln).exp()) - 0.5;
        }
    }
    kl / n as f64
}

fn dotf(a: &[f32], b: &[f32]) -> f64 {
    a.iter().zip(b).map(|(x, y)| *x as f64 * *y as f64).sum()
}

/// Solves F x = g by conjugate gradient.
fn conjugate_gradient(fvp: impl Fn(&[f32]) -> Vec<f32>, g: &[f32], iters: usize) -> Vec<f32> {
    let mut x = vec![0.0f32; g.len()];
    let mut r = g.to_vec();
    let mut p = g.to_vec();
    let mut rr = dotf(&r, &r);
    for _ in 0..iters {
        if rr < 1e-10 {
            break;
        }
        let fp = fvp(&p);
        let alpha = rr / dotf(&p, &fp).max(1e-12);
        for i in 0..x.len() {
            x[i] += (alpha * p[i] as f64) as f32;
            r[i] -= (alpha * fp[i] as f64) as f32;
        }
        let rr_new = dotf(&r, &r);
        let beta = rr_new / rr;
        for i in 0..p.len() {
            p[i] = r[i] + (beta * p[i] as f64) as f32;
        }
        rr = rr_new;
    }
    x
}

/// One TRPO update on a round: the natural-gradient policy step, then the critic fit.
/// `targets` are value targets in the value head's units; `frac` is the remaining
/// fraction of training (1 → 0) for the learning-rate schedule of the critic.
pub fn update(
    st: &mut Learner<'_>,
    r: &Transitions,
    adv: &[f32],
    targets: &[f32],
    frac: f64,
) -> LossStats {
    let mut stats = policy_step(st, r, adv, st.cfg.log_std_ceiling(frac));
    let lr = st.cfg.lr_at(frac);
    stats.value_loss = fit_critic(st, r, targets, lr);
    stats.entropy = gaussian_entropy(&st.net.log_std);
    stats
}

/// The policy half of the update: the surrogate's gradient at θ_old, the direction
/// x ≈ F⁻¹g by conjugate gradient, the step scaled to the KL radius and accepted by
/// the backtracking line search, then log σ clamped. Returns the surrogate's
/// statistics at θ_old with `approx_kl` the accepted step's mean KL (0 if none).
///
/// Kept whole: the steps share θ_old's tape and gradient, and read as the algorithm
/// in Schulman et al.'s order.
fn policy_step(st: &mut Learner<'_>, r: &Transitions, adv: &[f32], log_std_max: f32) -> LossStats {
    let cfg = st.cfg.clone();
    let ent = cfg.entropy_coef();
    let a_dim = st.net.act_dim;
    let mut a = adv.to_vec();
    if cfg.tricks.adv_norm {
        normalise_advantages(&mut a);
    }
    let tape = forward(st.net, &r.obs);
    let n = tape.n;
    let mu_old = tape.mu.clone();
    let ls_old = st.net.log_std.clone();
    let logp_old: Vec<f64> = (0..n)
        .map(|i| {
            gaussian_logp(
                &r.actions[i * a_dim..(i + 1) * a_dim],
                &mu_old[i * a_dim..(i + 1) * a_dim],
                &ls_old,
            )
        })
        .collect();
    let surrogate = |net: &ActorCritic, mu: &[f32]| -> f64 {
        let mut s = 0.0;
        for i in 0..n {
            let lp = gaussian_logp(
                &r.actions[i * a_dim..(i + 1) * a_dim],
                &mu[i * a_dim..(i + 1) * a_dim],
                &net.log_std,
            );
            s += (lp - logp_old[i]).exp() * a[i] as f64;
        }
        s / n as f64 + ent * gaussian_entropy(&net.log_std)
    };

    // Gradient of the surrogate at θ_old (the vanilla gradient equals it at ratio 1).
    let mut grads = st.net.zeros_like();
    let zero_targets = vec![0.0; n];
    let mb = Minibatch {
        obs: &r.obs,
        actions: &r.actions,
        logp_old: &logp_old,
        adv: &a,
        targets: &zero_targets,
    };
    let mut stats = loss_and_grad(
        st.net,
        &mb,
        Surrogate::Vanilla,
        &Coefs { vf: 0.0, ent },
        &mut grads,
    );
    let g: Vec<f32> = policy_vector(&grads).iter().map(|x| -x).collect();

    let damping = cfg.trpo.damping as f32;
    let net = st.net.clone();
    let fvp = |v: &[f32]| -> Vec<f32> {
        let mut f = fisher_vector_product(&net, &tape, v);
        f.iter_mut().zip(v).for_each(|(f, v)| *f += damping * v);
        f
    };
    let x = conjugate_gradient(fvp, &g, cfg.trpo.cg_iters);
    let xfx = dotf(&x, &fvp(&x)).max(1e-12);
    let scale = (2.0 * cfg.trpo.max_kl / xfx).sqrt();
    let theta_old = policy_vector(st.net);
    let l_old = surrogate(st.net, &mu_old);
    let mut accepted = false;
    let mut kl_final = 0.0;
    for k in 0..cfg.trpo.backtracks {
        let step = scale * 0.5f64.powi(k as i32);
        let theta: Vec<f32> = theta_old
            .iter()
            .zip(&x)
            .map(|(t, x)| t + (step * *x as f64) as f32)
            .collect();
        let mut cand = st.net.clone();
        set_policy_vector(&mut cand, &theta);
        let mu_new = forward(&cand, &r.obs).mu;
        let kl = mean_kl(&mu_old, &ls_old, &mu_new, &cand.log_std);
        if kl <= cfg.trpo.max_kl * 1.5 && surrogate(&cand, &mu_new) > l_old {
            *st.net = cand;
            accepted = true;
            kl_final = kl;
            break;
        }
    }
    if !accepted {
        tracing::debug!("trpo: line search found no acceptable step");
    }
    clamp_log_std(st.net, log_std_max);
    stats.approx_kl = kl_final;
    stats
}

/// The critic half of the update: `trpo.vf_epochs` epochs of shuffled minibatch Adam
/// steps at learning rate `lr` on the value loss alone (zero advantages give zero
/// policy gradient, and the policy gradients are cleared besides). Returns the mean
/// value loss over the minibatches (0 if there were none).
fn fit_critic(st: &mut Learner<'_>, r: &Transitions, targets: &[f32], lr: f64) -> f64 {
    let cfg = st.cfg.clone();
    let (d, a_dim) = (st.net.obs_dim, st.net.act_dim);
    let n = r.obs.len() / d;
    let mut idx: Vec<usize> = (0..n).collect();
    let mut value_loss = 0.0;
    let mut count = 0.0;
    for _ in 0..cfg.trpo.vf_epochs {
        st.rng.shuffle(&mut idx);
        for chunk in idx.chunks(cfg.minibatch_size.min(n)) {
            let obs: Vec<f32> = chunk
                .iter()
                .flat_map(|&i| r.obs[i * d..(i + 1) * d].iter().copied())
                .collect();
            let acts: Vec<f32> = chunk
                .iter()
                .flat_map(|&i| r.actions[i * a_dim..(i + 1) * a_dim].iter().copied())
                .collect();
            let t: Vec<f32> = chunk.iter().map(|&i| targets[i]).collect();
            let zeros = vec![0.0f32; chunk.len()];
            let lp = vec![0.0f64; chunk.len()];
            let mb = Minibatch {
                obs: &obs,
                actions: &acts,
                logp_old: &lp,
                adv: &zeros,
                targets: &t,
            };
            let mut g = st.net.zeros_like();
            let s = loss_and_grad(
                st.net,
                &mb,
                Surrogate::Vanilla,
                &Coefs {
                    vf: cfg.vf_coef,
                    ent: 0.0,
                },
                &mut g,
            );
            // Only the critic moves: clear every policy gradient.
            for p in g.policy_slices_mut() {
                p.fill(0.0);
            }
            clip_grad_norm(&mut g, cfg.max_grad_norm);
            st.adam
                .step(st.net.param_slices_mut(), g.param_slices(), lr);
            value_loss += s.value_loss;
            count += 1.0;
        }
    }
    if count > 0.0 {
        value_loss / count
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::network::NetShape;
    use crate::rng::Rng;

    #[test]
    fn fisher_vector_product_matches_the_kl_hessian_numerically() {
        // vᵀFv is the second derivative of KL(θ ‖ θ + εv) at ε = 0; the symmetric
        // estimate (KL(+ε) + KL(−ε)) / ε² cancels the third-order term.
        let mut rng = Rng::seed_from_u64(17);
        let shape = NetShape {
            hidden: vec![16, 16],
            shared: false,
        };
        let mut net = ActorCritic::new(5, 2, &shape, true, &mut rng);
        net.mu_head.w.iter_mut().for_each(|w| *w *= 20.0);
        let obs: Vec<f32> = (0..40 * 5).map(|_| rng.range(-1.0, 1.0) as f32).collect();
        let tape = forward(&net, &obs);
        let theta = policy_vector(&net);
        let kl_along = |v: &[f32], eps: f32| {
            let mut m = net.clone();
            let t: Vec<f32> = theta.iter().zip(v).map(|(a, b)| a + eps * b).collect();
            set_policy_vector(&mut m, &t);
            mean_kl(&tape.mu, &net.log_std, &forward(&m, &obs).mu, &m.log_std)
        };
        for trial in 0..3 {
            let v: Vec<f32> = (0..theta.len()).map(|_| rng.normal() as f32).collect();
            let fv = fisher_vector_product(&net, &tape, &v);
            let vfv = dotf(&v, &fv);
            let eps = 1e-2;
            let numeric = (kl_along(&v, eps) + kl_along(&v, -eps)) / (eps as f64).powi(2);
            let rel = (vfv - numeric).abs() / numeric.abs();
            assert!(
                rel < 5e-3,
                "trial {trial}: vᵀFv {vfv} vs numeric {numeric} (rel {rel})"
            );
        }
    }

    #[test]
    fn conjugate_gradient_solves_a_small_spd_system() {
        let a = [[4.0f32, 1.0], [1.0, 3.0]];
        let fvp = |v: &[f32]| {
            vec![
                a[0][0] * v[0] + a[0][1] * v[1],
                a[1][0] * v[0] + a[1][1] * v[1],
            ]
        };
        let x = conjugate_gradient(fvp, &[1.0, 2.0], 10);
        assert!(
            (x[0] - 1.0 / 11.0).abs() < 1e-5 && (x[1] - 7.0 / 11.0).abs() < 1e-5,
            "{x:?}"
        );
    }
}
