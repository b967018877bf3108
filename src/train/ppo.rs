//! PPO-clip (paper §3.3, eqs. 10–11, Table 2): several epochs of minibatch Adam steps
//! on the clipped surrogate plus value loss and entropy bonus (eq. 16), with the
//! learning rate and the clip range decaying linearly (eqs. 20, 21) when those tricks
//! are on.

use super::collect::{normalise_advantages, Transitions};
use super::learner::Learner;
use super::loss::{loss_and_grad, Coefs, LossStats, Minibatch, Surrogate};
use super::optim::{clamp_log_std, clip_grad_norm};

/// One PPO update on a round. `targets` are value targets in the value head's units;
/// `frac` is the remaining fraction of training (1 → 0) for the schedules.
pub fn update(
    st: &mut Learner<'_>,
    r: &Transitions,
    adv: &[f32],
    targets: &[f32],
    frac: f64,
) -> LossStats {
    let cfg = st.cfg.clone();
    let coefs = Coefs {
        vf: cfg.vf_coef,
        ent: cfg.entropy_coef(),
    };
    minibatch_epochs(
        st,
        r,
        adv,
        targets,
        Surrogate::Clipped(cfg.clip_at(frac)),
        &coefs,
        cfg.epochs,
        cfg.minibatch_size,
        cfg.lr_at(frac),
    )
}

/// Epochs of shuffled minibatch gradient steps; shared by PPO and A2C (which uses one
/// epoch of one minibatch with the vanilla surrogate).
#[allow(clippy::too_many_arguments)]
pub fn minibatch_epochs(
    st: &mut Learner<'_>,
    r: &Transitions,
    adv: &[f32],
    targets: &[f32],
    surrogate: Surrogate,
    coefs: &Coefs,
    epochs: usize,
    minibatch: usize,
    lr: f64,
) -> LossStats {
    let (d, a_dim) = (st.net.obs_dim, st.net.act_dim);
    let n = adv.len();
    let mut idx: Vec<usize> = (0..n).collect();
    let mut total = LossStats::default();
    let mut count = 0.0;
    for _ in 0..epochs {
        st.rng.shuffle(&mut idx);
        for chunk in idx.chunks(minibatch.min(n)) {
            let mut obs = Vec::with_capacity(chunk.len() * d);
            let mut actions = Vec::with_capacity(chunk.len() * a_dim);
            let (mut logp, mut a, mut t) = (Vec::new(), Vec::new(), Vec::new());
            for &i in chunk {
                obs.extend_from_slice(&r.obs[i * d..(i + 1) * d]);
                actions.extend_from_slice(&r.actions[i * a_dim..(i + 1) * a_dim]);
                logp.push(r.logp[i]);
                a.push(adv[i]);
                t.push(targets[i]);
            }
            if st.cfg.tricks.adv_norm {
                normalise_advantages(&mut a);
            }
            let mb = Minibatch {
                obs: &obs,
                actions: &actions,
                logp_old: &logp,
                adv: &a,
                targets: &t,
            };
            let mut grads = st.net.zeros_like();
            let s = loss_and_grad(st.net, &mb, surrogate, coefs, &mut grads);
            clip_grad_norm(&mut grads, st.cfg.max_grad_norm);
            st.adam
                .step(st.net.param_slices_mut(), grads.param_slices(), lr);
            clamp_log_std(st.net, st.cfg.log_std_max);
            total.policy_loss += s.policy_loss;
            total.value_loss += s.value_loss;
            total.entropy += s.entropy;
            total.approx_kl += s.approx_kl;
            total.clipfrac += s.clipfrac;
            count += 1.0;
        }
    }
    if count > 0.0 {
        total.policy_loss /= count;
        total.value_loss /= count;
        total.entropy /= count;
        total.approx_kl /= count;
        total.clipfrac /= count;
    }
    total
}
