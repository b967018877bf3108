//! Adam, gradient clipping, the log-σ clamp after every update, and the tail of every
//! supervised update (cloning, search-guided training).

use serde::{Deserialize, Serialize};

use super::grad::{backward, Tape};
use crate::policy::network::ActorCritic;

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

/// One step of an exponential moving average of `net`'s weights with `beta` (0 = off:
/// `ema` is left alone): `ema ← β·ema + (1 − β)·net`, started at `net`.
pub fn ema_step(ema: &mut Option<ActorCritic>, net: &ActorCritic, beta: f64) {
    if beta <= 0.0 {
        return;
    }
    let Some(avg) = ema.as_mut() else {
        *ema = Some(net.clone());
        return;
    };
    let b = beta as f32;
    for (e, w) in avg.param_slices_mut().into_iter().zip(net.param_slices()) {
        for (e, &w) in e.iter_mut().zip(w) {
            *e = b * *e + (1.0 - b) * w;
        }
    }
}
