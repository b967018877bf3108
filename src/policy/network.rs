//! The actor-critic network every policy is: observation Z-score (eq. 17, with the
//! statistics frozen into the model) and clipping, tanh hidden layers, a mean head
//! ([`MeanHead`]: tanh, or linear with the action clipped; either way the deterministic
//! action lies in [-1, 1]) and a linear value head. The trunk is either
//! shared by actor and critic (paper §4.3.3) or separate (the ablation).
//!
//! This forward pass is the reference the ONNX export must reproduce; the trainers
//! add their own backward pass on the same parameters.

// Index loops mirror the maths (sample i, feature k) in the numeric kernels.
#![allow(clippy::needless_range_loop)]

use serde::{Deserialize, Serialize};

use crate::rng::Rng;

/// Dot product with eight independent partial sums, so that the compiler can keep them
/// in SIMD lanes (a single running sum is a serial dependency chain).
#[inline]
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// A fully connected layer `y = W x + b`, `W` stored row-major as `[n_out][n_in]`
/// (the layout of ONNX `Gemm` with `transB = 1`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dense {
    /// Inputs.
    pub n_in: usize,
    /// Outputs.
    pub n_out: usize,
    /// Weights, `n_out × n_in`, row-major.
    pub w: Vec<f32>,
    /// Biases, `n_out`.
    pub b: Vec<f32>,
}

impl Dense {
    /// A zero layer.
    pub fn zeros(n_in: usize, n_out: usize) -> Dense {
        Dense {
            n_in,
            n_out,
            w: vec![0.0; n_in * n_out],
            b: vec![0.0; n_out],
        }
    }

    /// Orthogonal initialisation with gain `gain` and zero bias (paper §5.1, the
    /// "layer orthogonal initialisation" of the ablation): rows (or columns) of a
    /// Gaussian matrix orthonormalised by modified Gram–Schmidt.
    pub fn orthogonal(n_in: usize, n_out: usize, gain: f32, rng: &mut Rng) -> Dense {
        // Orthonormalise the shorter side: k vectors of length m, k ≤ m.
        let (k, m) = if n_out <= n_in {
            (n_out, n_in)
        } else {
            (n_in, n_out)
        };
        let mut q: Vec<Vec<f64>> = Vec::with_capacity(k);
        while q.len() < k {
            let mut v: Vec<f64> = (0..m).map(|_| rng.normal()).collect();
            for u in &q {
                let dot: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
                v.iter_mut().zip(u).for_each(|(a, b)| *a -= dot * b);
            }
            let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            if norm > 1e-6 {
                v.iter_mut().for_each(|a| *a /= norm);
                q.push(v);
            }
        }
        let mut d = Dense::zeros(n_in, n_out);
        for o in 0..n_out {
            for i in 0..n_in {
                let x = if n_out <= n_in { q[o][i] } else { q[i][o] };
                d.w[o * n_in + i] = gain * x as f32;
            }
        }
        d
    }

    /// Default PyTorch-style uniform initialisation U(±1/√n_in) (used when orthogonal
    /// initialisation is ablated).
    pub fn uniform(n_in: usize, n_out: usize, rng: &mut Rng) -> Dense {
        let bound = 1.0 / (n_in as f64).sqrt();
        let mut d = Dense::zeros(n_in, n_out);
        d.w.iter_mut()
            .for_each(|w| *w = rng.range(-bound, bound) as f32);
        d.b.iter_mut()
            .for_each(|b| *b = rng.range(-bound, bound) as f32);
        d
    }

    /// `out = W x + b`.
    pub fn forward(&self, x: &[f32], out: &mut [f32]) {
        debug_assert_eq!(x.len(), self.n_in);
        for (o, y) in out.iter_mut().enumerate().take(self.n_out) {
            *y = dot(&self.w[o * self.n_in..(o + 1) * self.n_in], x) + self.b[o];
        }
    }
}

/// Shape of a network: hidden widths and whether actor and critic share them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NetShape {
    /// Hidden layer widths (the paper: two fully connected layers).
    pub hidden: Vec<usize>,
    /// One trunk for actor and critic (paper §4.3.3) or two.
    pub shared: bool,
}

impl Default for NetShape {
    fn default() -> Self {
        NetShape {
            hidden: vec![64, 64],
            shared: true,
        }
    }
}

/// How the mean head's pre-activation becomes the Gaussian's mean and the
/// deterministic action.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeanHead {
    /// μ = tanh(pre), the deterministic action μ (the paper's). Its gradient, ∝ 1 − μ²,
    /// vanishes at the bounds, where full speed and "straight at the SAM" are.
    #[default]
    Tanh,
    /// μ = pre, unbounded; the deterministic action is μ clipped to [-1, 1], as the
    /// environment clips a sampled action. The gradient never vanishes (issue 25).
    Linear,
}

impl MeanHead {
    /// The name a config file gives it.
    pub fn as_str(self) -> &'static str {
        match self {
            MeanHead::Tanh => "tanh",
            MeanHead::Linear => "linear",
        }
    }

    /// The Gaussian's mean from the head's pre-activation.
    #[inline]
    pub fn mean(self, pre: f32) -> f32 {
        match self {
            MeanHead::Tanh => pre.tanh(),
            MeanHead::Linear => pre,
        }
    }

    /// The deterministic action from the Gaussian's mean.
    #[inline]
    pub fn action(self, mean: f32) -> f32 {
        match self {
            MeanHead::Tanh => mean,
            MeanHead::Linear => mean.clamp(-1.0, 1.0),
        }
    }

    /// d mean / d pre, written in terms of the mean.
    #[inline]
    pub fn slope(self, mean: f32) -> f32 {
        match self {
            MeanHead::Tanh => 1.0 - mean * mean,
            MeanHead::Linear => 1.0,
        }
    }
}

/// Gaussian-policy actor-critic: the parameters of one policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActorCritic {
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub act_dim: usize,
    /// Z-score mean per feature (eq. 17), frozen at export.
    pub obs_mean: Vec<f32>,
    /// Z-score standard deviation per feature (never below a small floor).
    pub obs_std: Vec<f32>,
    /// Normalised observations are clipped to ±this.
    pub obs_clip: f32,
    /// Actor trunk (or the shared trunk).
    pub actor: Vec<Dense>,
    /// Critic trunk; `None` when the trunk is shared.
    pub critic: Option<Vec<Dense>>,
    /// Mean head; see `mean_head` for what its output means.
    pub mu_head: Dense,
    /// The mean head's activation (absent in files written before issue 25: tanh).
    #[serde(default)]
    pub mean_head: MeanHead,
    /// Value head (in normalised value units when value normalisation is on).
    pub v_head: Dense,
    /// State-independent log standard deviation of the Gaussian policy.
    pub log_std: Vec<f32>,
    /// Value de-normalisation: value = head · scale + offset.
    pub value_scale: f32,
    /// See `value_scale`.
    pub value_offset: f32,
}

/// The output of a forward pass over a batch.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyOutput {
    /// Deterministic actions, `n × act_dim`, in [-1, 1].
    pub action: Vec<f32>,
    /// State values, `n`.
    pub value: Vec<f32>,
}

impl ActorCritic {
    /// A freshly initialised network. `orthogonal` selects orthogonal initialisation
    /// (gains √2 hidden, 0.01 policy head, 1 value head, as in the PPO literature).
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        shape: &NetShape,
        orthogonal: bool,
        rng: &mut Rng,
    ) -> ActorCritic {
        let mut make = |n_in: usize, n_out: usize, gain: f32| {
            if orthogonal {
                Dense::orthogonal(n_in, n_out, gain, rng)
            } else {
                Dense::uniform(n_in, n_out, rng)
            }
        };
        let trunk = |make: &mut dyn FnMut(usize, usize, f32) -> Dense| {
            let mut layers = Vec::new();
            let mut n = obs_dim;
            for &h in &shape.hidden {
                layers.push(make(n, h, std::f32::consts::SQRT_2));
                n = h;
            }
            layers
        };
        let actor = trunk(&mut make);
        let critic = if shape.shared {
            None
        } else {
            Some(trunk(&mut make))
        };
        let last = shape.hidden.last().copied().unwrap_or(obs_dim);
        let mu_head = make(last, act_dim, 0.01);
        let v_head = make(last, 1, 1.0);
        ActorCritic {
            obs_dim,
            act_dim,
            obs_mean: vec![0.0; obs_dim],
            obs_std: vec![1.0; obs_dim],
            obs_clip: 10.0,
            actor,
            critic,
            mu_head,
            mean_head: MeanHead::Tanh,
            v_head,
            log_std: vec![-0.5; act_dim],
            value_scale: 1.0,
            value_offset: 0.0,
        }
    }

    /// Every trainable parameter slice, in a fixed order: actor trunk (w, b per layer),
    /// critic trunk, mean head, value head, log-std.
    pub fn param_slices(&self) -> Vec<&[f32]> {
        let mut v: Vec<&[f32]> = Vec::new();
        let layers = self.actor.iter().chain(self.critic.iter().flatten());
        for l in layers.chain([&self.mu_head, &self.v_head]) {
            v.push(&l.w);
            v.push(&l.b);
        }
        v.push(&self.log_std);
        v
    }

    /// Mutable form of [`ActorCritic::param_slices`], same order.
    pub fn param_slices_mut(&mut self) -> Vec<&mut [f32]> {
        let mut v: Vec<&mut [f32]> = Vec::new();
        let layers = self
            .actor
            .iter_mut()
            .chain(self.critic.iter_mut().flatten());
        for l in layers.chain([&mut self.mu_head, &mut self.v_head]) {
            v.push(&mut l.w);
            v.push(&mut l.b);
        }
        v.push(&mut self.log_std);
        v
    }

    /// The policy's parameters only (actor trunk, mean head, log-std), for TRPO; with a
    /// shared trunk the trunk counts as policy.
    pub fn policy_slices_mut(&mut self) -> Vec<&mut [f32]> {
        let mut v: Vec<&mut [f32]> = Vec::new();
        for l in self.actor.iter_mut().chain([&mut self.mu_head]) {
            v.push(&mut l.w);
            v.push(&mut l.b);
        }
        v.push(&mut self.log_std);
        v
    }

    /// A network of the same shape with every parameter zero (a gradient buffer).
    pub fn zeros_like(&self) -> ActorCritic {
        let mut z = self.clone();
        for p in z.param_slices_mut() {
            p.fill(0.0);
        }
        z
    }

    /// The same function with wider hidden layers (Chen et al., 2016, "Net2Net":
    /// Net2WiderNet): each new unit of a layer copies an existing one (unit `j` copies
    /// `j mod width`), and the next layer's weights out of a copied unit are split among
    /// its copies in random positive shares that sum to one, so the outputs are unchanged
    /// (up to rounding) while the copies, weighted differently, learn apart. `hidden`
    /// must have this network's depth and no narrower layer.
    pub fn widened(&self, hidden: &[usize], rng: &mut Rng) -> Result<ActorCritic, String> {
        let old: Vec<usize> = self.actor.iter().map(|d| d.n_out).collect();
        if hidden.len() != old.len() || hidden.iter().zip(&old).any(|(n, o)| n < o) {
            return Err(format!(
                "hidden layers {old:?} cannot grow to {hidden:?}: the depth must match and no layer may be narrower"
            ));
        }
        let mut net = self.clone();
        let mut widen = |layers: &mut Vec<Dense>, head_ins: &mut [&mut Dense]| {
            for (i, &h) in hidden.iter().enumerate() {
                let w0 = layers[i].n_out;
                if h == w0 {
                    continue;
                }
                let src = |j: usize| j % w0;
                // Shares of each new unit in its original's outgoing weights.
                let raw: Vec<f64> = (0..h).map(|_| rng.range(0.5, 1.5)).collect();
                let mut total = vec![0.0f64; w0];
                (0..h).for_each(|j| total[src(j)] += raw[j]);
                let share: Vec<f32> = (0..h).map(|j| (raw[j] / total[src(j)]) as f32).collect();
                let l = &layers[i];
                let mut wide = Dense::zeros(l.n_in, h);
                for j in 0..h {
                    let s = src(j);
                    wide.w[j * l.n_in..(j + 1) * l.n_in]
                        .copy_from_slice(&l.w[s * l.n_in..(s + 1) * l.n_in]);
                    wide.b[j] = l.b[s];
                }
                layers[i] = wide;
                let split = |next: &Dense| {
                    let mut d = Dense::zeros(h, next.n_out);
                    d.b.copy_from_slice(&next.b);
                    for o in 0..next.n_out {
                        for j in 0..h {
                            d.w[o * h + j] = next.w[o * w0 + src(j)] * share[j];
                        }
                    }
                    d
                };
                if i + 1 < layers.len() {
                    layers[i + 1] = split(&layers[i + 1]);
                } else {
                    for head in head_ins.iter_mut() {
                        **head = split(head);
                    }
                }
            }
        };
        match &mut net.critic {
            None => widen(&mut net.actor, &mut [&mut net.mu_head, &mut net.v_head]),
            Some(critic) => {
                widen(&mut net.actor, &mut [&mut net.mu_head]);
                widen(critic, &mut [&mut net.v_head]);
            }
        }
        Ok(net)
    }

    /// Hidden widths and sharing of this network.
    pub fn shape(&self) -> NetShape {
        NetShape {
            hidden: self.actor.iter().map(|d| d.n_out).collect(),
            shared: self.critic.is_none(),
        }
    }

    /// Z-score and clip one observation.
    pub fn normalise(&self, obs: &[f32], out: &mut [f32]) {
        for (i, o) in out.iter_mut().enumerate() {
            let z = (obs[i] - self.obs_mean[i]) / self.obs_std[i];
            *o = z.clamp(-self.obs_clip, self.obs_clip);
        }
    }

    fn trunk(layers: &[Dense], x: &[f32]) -> Vec<f32> {
        let width = layers
            .iter()
            .map(|l| l.n_out)
            .max()
            .unwrap_or(0)
            .max(x.len());
        let (mut h, mut y) = (Vec::with_capacity(width), vec![0.0; width]);
        h.extend_from_slice(x);
        for l in layers {
            l.forward(&h, &mut y[..l.n_out]);
            h.clear();
            h.extend(y[..l.n_out].iter().map(|v| v.tanh()));
        }
        h
    }

    /// Deterministic action and value for one observation.
    pub fn forward_one(&self, obs: &[f32]) -> (Vec<f32>, f32) {
        let mut z = vec![0.0; self.obs_dim];
        self.normalise(obs, &mut z);
        let ha = Self::trunk(&self.actor, &z);
        let mut mu = vec![0.0; self.act_dim];
        self.mu_head.forward(&ha, &mut mu);
        let head = self.mean_head;
        mu.iter_mut().for_each(|v| *v = head.action(head.mean(*v)));
        let hc = match &self.critic {
            Some(c) => Self::trunk(c, &z),
            None => ha,
        };
        let mut v = [0.0f32];
        self.v_head.forward(&hc, &mut v);
        (mu, v[0] * self.value_scale + self.value_offset)
    }

    /// Deterministic actions and values for `obs.len() / obs_dim` observations.
    pub fn forward(&self, obs: &[f32]) -> PolicyOutput {
        let n = obs.len() / self.obs_dim;
        let mut out = PolicyOutput {
            action: Vec::with_capacity(n * self.act_dim),
            value: Vec::with_capacity(n),
        };
        for row in obs.chunks_exact(self.obs_dim) {
            let (a, v) = self.forward_one(row);
            out.action.extend(a);
            out.value.push(v);
        }
        out
    }
}
