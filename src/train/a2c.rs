//! A2C, the paper's first baseline: one plain policy-gradient step (eqs. 2–5 with the
//! GAE advantage) per short round, on the same network, losses and tricks as PPO but
//! without the ratio or its clipping.

use super::collect::Transitions;
use super::learner::Learner;
use super::loss::{LossStats, Surrogate};
use super::ppo::{minibatch_epochs, Pass};

/// One A2C update: a single gradient step on the whole round.
pub fn update(
    st: &mut Learner<'_>,
    r: &Transitions,
    adv: &[f32],
    targets: &[f32],
    frac: f64,
) -> LossStats {
    let pass = Pass {
        surrogate: Surrogate::Vanilla,
        epochs: 1,
        minibatch: adv.len(),
        lr: st.cfg.lr_at(frac),
        log_std_max: st.cfg.log_std_ceiling(frac),
    };
    minibatch_epochs(st, r, adv, targets, pass, None)
}
