//! Batched forward, backward (reverse mode) and Jacobian-vector (forward mode) passes of
//! the [`ActorCritic`] for training. Hand-written for the fixed tanh MLP: measured
//! several times faster than a general autodiff library here, and builds in seconds.
//! `tests` keeps a finite-difference check of every gradient.

use crate::policy::network::{dot, ActorCritic, Dense, MeanHead};

/// Activations of a batch, kept for the backward pass.
#[derive(Clone, Debug, Default)]
pub struct Tape {
    /// Batch size.
    pub n: usize,
    /// Normalised observations, `n × obs_dim`.
    pub z: Vec<f32>,
    /// Output of each actor trunk layer (after tanh), `n × width`.
    pub actor: Vec<Vec<f32>>,
    /// Output of each critic trunk layer; empty when the trunk is shared.
    pub critic: Vec<Vec<f32>>,
    /// The Gaussian's mean after the mean head's activation ([`MeanHead`]), `n × act_dim`.
    pub mu: Vec<f32>,
    /// Value head output in the head's units (normalised when value normalisation is
    /// on), `n`.
    pub v: Vec<f32>,
}

fn layer_forward(l: &Dense, x: &[f32], n: usize, tanh: bool) -> Vec<f32> {
    let mut y = vec![0.0; n * l.n_out];
    for b in 0..n {
        let xb = &x[b * l.n_in..(b + 1) * l.n_in];
        let yb = &mut y[b * l.n_out..(b + 1) * l.n_out];
        for (o, yo) in yb.iter_mut().enumerate() {
            let pre = dot(&l.w[o * l.n_in..(o + 1) * l.n_in], xb) + l.b[o];
            *yo = if tanh { pre.tanh() } else { pre };
        }
    }
    y
}

/// Forward pass over `obs` (raw, `n × obs_dim`).
pub fn forward(net: &ActorCritic, obs: &[f32]) -> Tape {
    let d = net.obs_dim;
    let n = obs.len() / d;
    let mut z = vec![0.0; n * d];
    for b in 0..n {
        net.normalise(&obs[b * d..(b + 1) * d], &mut z[b * d..(b + 1) * d]);
    }
    let mut actor = Vec::with_capacity(net.actor.len());
    for (i, l) in net.actor.iter().enumerate() {
        let x = if i == 0 { &z } else { &actor[i - 1] };
        let y = layer_forward(l, x, n, true);
        actor.push(y);
    }
    let mut critic = Vec::new();
    if let Some(layers) = &net.critic {
        for (i, l) in layers.iter().enumerate() {
            let x = if i == 0 { &z } else { &critic[i - 1] };
            let y = layer_forward(l, x, n, true);
            critic.push(y);
        }
    }
    let ha = actor.last().unwrap_or(&z);
    let mut mu = layer_forward(&net.mu_head, ha, n, false);
    let head = net.mean_head;
    mu.iter_mut().for_each(|m| *m = head.mean(*m));
    let hc = if net.critic.is_some() {
        critic.last().unwrap_or(&z)
    } else {
        ha
    };
    let v = layer_forward(&net.v_head, hc, n, false);
    Tape {
        n,
        z,
        actor,
        critic,
        mu,
        v,
    }
}

/// Backward through one layer: accumulates dW, db into `g` and returns dX (unless
/// `need_dx` is false, for the first layer).
fn layer_backward(
    l: &Dense,
    x: &[f32],
    dy: &[f32],
    n: usize,
    g: &mut Dense,
    need_dx: bool,
) -> Vec<f32> {
    let mut dx = if need_dx {
        vec![0.0; n * l.n_in]
    } else {
        Vec::new()
    };
    for b in 0..n {
        let xb = &x[b * l.n_in..(b + 1) * l.n_in];
        for o in 0..l.n_out {
            let gy = dy[b * l.n_out + o];
            if gy == 0.0 {
                continue;
            }
            g.b[o] += gy;
            let gw = &mut g.w[o * l.n_in..(o + 1) * l.n_in];
            for (w, xi) in gw.iter_mut().zip(xb) {
                *w += gy * xi;
            }
            if need_dx {
                let row = &l.w[o * l.n_in..(o + 1) * l.n_in];
                let dxb = &mut dx[b * l.n_in..(b + 1) * l.n_in];
                for (d, w) in dxb.iter_mut().zip(row) {
                    *d += gy * w;
                }
            }
        }
    }
    dx
}

fn trunk_backward(
    layers: &[Dense],
    acts: &[Vec<f32>],
    z: &[f32],
    mut dh: Vec<f32>,
    n: usize,
    grads: &mut [Dense],
) {
    for i in (0..layers.len()).rev() {
        // Through tanh: d pre = d act · (1 − act²).
        for (d, a) in dh.iter_mut().zip(&acts[i]) {
            *d *= 1.0 - a * a;
        }
        let x = if i == 0 { z } else { &acts[i - 1] };
        dh = layer_backward(&layers[i], x, &dh, n, &mut grads[i], i > 0);
    }
}

/// Accumulates into `grads` the gradient of a loss whose derivatives with respect to
/// the tape's outputs are `dmu` (the Gaussian's mean, `n × act_dim`), `dv` (value head
/// output, `n`) and `dlog_std` (`act_dim`).
pub fn backward(
    net: &ActorCritic,
    tape: &Tape,
    dmu: &[f32],
    dv: &[f32],
    dlog_std: &[f32],
    grads: &mut ActorCritic,
) {
    let n = tape.n;
    let mut dmu_pre = dmu.to_vec();
    for (d, m) in dmu_pre.iter_mut().zip(&tape.mu) {
        *d *= net.mean_head.slope(*m);
    }
    let ha = tape.actor.last().unwrap_or(&tape.z);
    let need = !net.actor.is_empty();
    let mut dha = layer_backward(&net.mu_head, ha, &dmu_pre, n, &mut grads.mu_head, need);
    match (&net.critic, grads.critic.as_mut()) {
        (Some(layers), Some(gc)) => {
            let hc = tape.critic.last().unwrap_or(&tape.z);
            let dhc = layer_backward(
                &net.v_head,
                hc,
                dv,
                n,
                &mut grads.v_head,
                !layers.is_empty(),
            );
            if !layers.is_empty() {
                trunk_backward(layers, &tape.critic, &tape.z, dhc, n, gc);
            }
        }
        _ => {
            let dhc = layer_backward(&net.v_head, ha, dv, n, &mut grads.v_head, need);
            for (a, c) in dha.iter_mut().zip(&dhc) {
                *a += c;
            }
        }
    }
    if need {
        trunk_backward(&net.actor, &tape.actor, &tape.z, dha, n, &mut grads.actor);
    }
    for (g, d) in grads.log_std.iter_mut().zip(dlog_std) {
        *g += d;
    }
}

/// Forward-mode derivative of the policy mean: J·t for a tangent `t` of the same shape
/// as `net` (only its actor trunk and mean head are read). Returns `n × act_dim`.
pub fn jvp_mean(net: &ActorCritic, tape: &Tape, t: &ActorCritic) -> Vec<f32> {
    let n = tape.n;
    let mut x: &[f32] = &tape.z;
    let mut dx: Vec<f32> = vec![0.0; tape.z.len()];
    let layers: Vec<(&Dense, &Dense, &Vec<f32>, MeanHead)> = net
        .actor
        .iter()
        .zip(&t.actor)
        .zip(&tape.actor)
        .map(|((l, tl), a)| (l, tl, a, MeanHead::Tanh))
        .chain(std::iter::once((
            &net.mu_head,
            &t.mu_head,
            &tape.mu,
            net.mean_head,
        )))
        .collect();
    // Hidden layers are tanh; the last entry is the mean head with its own activation.
    for (l, tl, act, activation) in layers {
        let mut dy = vec![0.0; n * l.n_out];
        for b in 0..n {
            let xb = &x[b * l.n_in..(b + 1) * l.n_in];
            let dxb = &dx[b * l.n_in..(b + 1) * l.n_in];
            for o in 0..l.n_out {
                let w = &l.w[o * l.n_in..(o + 1) * l.n_in];
                let tw = &tl.w[o * l.n_in..(o + 1) * l.n_in];
                let dpre = dot(w, dxb) + dot(tw, xb) + tl.b[o];
                let a = act[b * l.n_out + o];
                dy[b * l.n_out + o] = dpre * activation.slope(a);
            }
        }
        dx = dy;
        x = act;
    }
    dx
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::network::NetShape;
    use crate::rng::Rng;

    fn loss(net: &ActorCritic, obs: &[f32], cmu: &[f32], cv: &[f32]) -> f64 {
        // A linear functional of the outputs plus a log-std term: its gradient is the
        // backward pass with dmu = cmu, dv = cv, dlog_std = 1.
        let t = forward(net, obs);
        let a: f64 = t.mu.iter().zip(cmu).map(|(m, c)| (m * c) as f64).sum();
        let b: f64 = t.v.iter().zip(cv).map(|(v, c)| (v * c) as f64).sum();
        a + b + net.log_std.iter().map(|&l| l as f64).sum::<f64>()
    }

    #[test]
    fn gradients_match_finite_differences_shared_and_separate() {
        for (shared, head) in [
            (true, MeanHead::Tanh),
            (false, MeanHead::Tanh),
            (true, MeanHead::Linear),
        ] {
            let mut rng = Rng::seed_from_u64(11);
            let shape = NetShape {
                hidden: vec![7, 5],
                shared,
            };
            let mut net = ActorCritic::new(4, 3, &shape, true, &mut rng);
            net.mean_head = head;
            net.mu_head.w.iter_mut().for_each(|w| *w *= 50.0);
            let n = 3;
            let obs: Vec<f32> = (0..n * 4).map(|_| rng.range(-1.0, 1.0) as f32).collect();
            let cmu: Vec<f32> = (0..n * 3).map(|_| rng.range(-1.0, 1.0) as f32).collect();
            let cv: Vec<f32> = (0..n).map(|_| rng.range(-1.0, 1.0) as f32).collect();
            let tape = forward(&net, &obs);
            let mut g = net.zeros_like();
            backward(&net, &tape, &cmu, &cv, &[1.0; 3], &mut g);
            let analytic: Vec<f32> = g.param_slices().concat();
            let mut k = 0;
            let mut worst = 0.0f64;
            let n_params = analytic.len();
            for idx in 0..n_params {
                let eps = 1e-2f32;
                let bump = |net: &mut ActorCritic, delta: f32| {
                    let mut j = 0;
                    for s in net.param_slices_mut() {
                        if idx < j + s.len() {
                            s[idx - j] += delta;
                            return;
                        }
                        j += s.len();
                    }
                };
                let mut plus = net.clone();
                bump(&mut plus, eps);
                let mut minus = net.clone();
                bump(&mut minus, -eps);
                let numeric = (loss(&plus, &obs, &cmu, &cv) - loss(&minus, &obs, &cmu, &cv))
                    / (2.0 * eps as f64);
                let err = (numeric - analytic[idx] as f64).abs() / (1.0 + numeric.abs());
                worst = worst.max(err);
                k += 1;
            }
            assert_eq!(k, n_params);
            assert!(
                worst < 2e-3,
                "shared={shared}, {head:?}: worst relative error {worst}"
            );
        }
    }

    #[test]
    fn jvp_matches_finite_differences() {
        for head in [MeanHead::Tanh, MeanHead::Linear] {
            jvp_matches_finite_differences_with(head);
        }
    }

    fn jvp_matches_finite_differences_with(head: MeanHead) {
        let mut rng = Rng::seed_from_u64(5);
        let shape = NetShape {
            hidden: vec![6, 6],
            shared: false,
        };
        let mut net = ActorCritic::new(4, 2, &shape, true, &mut rng);
        net.mean_head = head;
        net.mu_head.w.iter_mut().for_each(|w| *w *= 30.0);
        let obs: Vec<f32> = (0..5 * 4).map(|_| rng.range(-1.0, 1.0) as f32).collect();
        let mut t = net.zeros_like();
        for s in t.param_slices_mut() {
            s.iter_mut().for_each(|x| *x = rng.range(-1.0, 1.0) as f32);
        }
        let tape = forward(&net, &obs);
        let jv = jvp_mean(&net, &tape, &t);
        let eps = 1e-3f32;
        let shifted = |sign: f32| {
            let mut m = net.clone();
            for (p, d) in m.param_slices_mut().into_iter().zip(t.param_slices()) {
                p.iter_mut()
                    .zip(d)
                    .for_each(|(x, dx)| *x += sign * eps * dx);
            }
            forward(&m, &obs).mu
        };
        let (p, m) = (shifted(1.0), shifted(-1.0));
        for i in 0..jv.len() {
            let num = (p[i] - m[i]) / (2.0 * eps);
            assert!(
                (num - jv[i]).abs() < 2e-3 * (1.0 + num.abs()),
                "{head:?} {i}: {num} vs {}",
                jv[i]
            );
        }
    }
}
