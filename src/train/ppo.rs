//! PPO-clip (paper §3.3, eqs. 10–11, Table 2): several epochs of minibatch Adam steps
//! on the clipped surrogate plus value loss and entropy bonus (eq. 16), with the
//! learning rate and the clip range decaying linearly (eqs. 20, 21) when those tricks
//! are on.

use super::collect::{normalise_advantages, Transitions};
use super::improve::{Imitation, ImproveState};
use super::learner::Learner;
use super::loss::{loss_and_grad, AuxLoss, Coefs, LossStats, Minibatch, Surrogate};
use super::optim::{clamp_log_std, clip_grad_norm};

/// One PPO update on a round. `targets` are value targets in the value head's units;
/// `frac` is the remaining fraction of training (1 → 0) for the schedules; `aux`, if
/// given, adds its term to every minibatch step.
pub fn update(
    st: &mut Learner<'_>,
    r: &Transitions,
    adv: &[f32],
    targets: &[f32],
    frac: f64,
    aux: Option<&mut dyn AuxLoss>,
) -> LossStats {
    let cfg = st.cfg;
    let pass = Pass {
        surrogate: Surrogate::Clipped(cfg.clip_at(frac)),
        epochs: cfg.epochs,
        minibatch: cfg.minibatch_size,
        lr: cfg.lr_at(frac),
        log_std_max: cfg.log_std_ceiling(frac),
    };
    minibatch_epochs(st, r, adv, targets, pass, aux)
}

/// [`update`] with the imitation term of policy improvement's labels (when `labels`
/// is given) in every minibatch step; returns the update's statistics and the term's
/// mean over the steps that drew labels.
pub fn update_imitating(
    st: &mut Learner<'_>,
    (r, adv, targets): (&Transitions, &[f32], &[f32]),
    frac: f64,
    labels: Option<&mut ImproveState>,
) -> (LossStats, Option<f64>) {
    let (improve, frame, batch) = (&st.cfg.improve, st.cfg.action_frame, st.cfg.minibatch_size);
    let mut imitation = labels.map(|state| Imitation {
        state,
        cfg: improve,
        frame,
        default_batch: batch,
        total: 0.0,
        calls: 0,
    });
    let aux = imitation.as_mut().map(|i| i as &mut dyn AuxLoss);
    let stats = update(st, r, adv, targets, frac, aux);
    let loss = imitation
        .filter(|i| i.calls > 0)
        .map(|i| i.total / i.calls as f64);
    (stats, loss)
}

/// How [`minibatch_epochs`] passes over a round: the one difference between PPO (the
/// clipped surrogate, several epochs of minibatches) and A2C (the vanilla surrogate, one
/// step on the whole round).
pub struct Pass {
    /// The policy surrogate.
    pub surrogate: Surrogate,
    /// Passes over the round.
    pub epochs: usize,
    /// Samples per gradient step.
    pub minibatch: usize,
    /// Learning rate of every step.
    pub lr: f64,
    /// The ceiling log σ is clamped to after every step (the config's, annealed).
    pub log_std_max: f32,
}

/// Epochs of shuffled minibatch gradient steps on the loss of eq. 16 (value and
/// entropy coefficients from the config), plus `aux`'s term when given; shared by PPO
/// and A2C, which differ only in their [`Pass`].
pub fn minibatch_epochs(
    st: &mut Learner<'_>,
    r: &Transitions,
    adv: &[f32],
    targets: &[f32],
    pass: Pass,
    mut aux: Option<&mut dyn AuxLoss>,
) -> LossStats {
    let Pass {
        surrogate,
        epochs,
        minibatch,
        lr,
        log_std_max,
    } = pass;
    let coefs = &Coefs {
        vf: st.cfg.vf_coef,
        ent: st.cfg.entropy_coef(),
    };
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
            if let Some(aux) = aux.as_deref_mut() {
                aux.add_grad(st.net, &mut grads);
            }
            clip_grad_norm(&mut grads, st.cfg.max_grad_norm);
            st.adam
                .step(st.net.param_slices_mut(), grads.param_slices(), lr);
            clamp_log_std(st.net, log_std_max);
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
