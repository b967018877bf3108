//! A2C, the paper's first baseline: one plain policy-gradient step (eqs. 2–5 with the
//! GAE advantage) per short round, on the same network, losses and tricks as PPO but
//! without the ratio or its clipping.

use super::collect::Transitions;
use super::learner::Learner;
use super::loss::{Coefs, LossStats, Surrogate};
use super::ppo::minibatch_epochs;

/// One A2C update: a single gradient step on the whole round.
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
        Surrogate::Vanilla,
        &coefs,
        1,
        adv.len(),
        cfg.lr_at(frac),
    )
}
