//! What policy improvement keeps between rounds ([`ImproveState`]: the labels, their
//! weights, the stream its starts come from, counters) and how the labels enter the
//! PPO loss ([`Imitation`], an [`AuxLoss`]).

use serde::{Deserialize, Serialize};

use super::params::ImproveConfig;
use crate::policy::network::ActorCritic;
use crate::rng::Rng;
use crate::sim::{ActionFrame, State};
use crate::train::bc::imitation_loss;
use crate::train::grad::{backward, forward};
use crate::train::loss::AuxLoss;

/// Labels of improved actions at the policy's own states, and the counters of the run
/// (saved in checkpoints).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ImproveState {
    /// Labelled observations, row by row.
    pub obs: Vec<f32>,
    /// The improved actions, in the network's output range.
    pub actions: Vec<f32>,
    /// Each label's weight: how much its action beat the policy's own (1 for a
    /// failure turned into a success, less for a faster success).
    pub weights: Vec<f32>,
    /// Where starts and minibatches come from.
    pub rng: Rng,
    /// Improvement rounds run.
    pub rounds: u64,
    /// Rollouts improved over the run.
    pub improved: u64,
    /// States at which a candidate beat the policy, over the run.
    pub labelled_states: u64,
    /// Of those, failures turned into successes.
    pub fixed: u64,
    /// The states resumed at a share of the training episodes, one per plan of
    /// `backward`, in its order: each plan's current point.
    #[serde(default)]
    pub resume: Vec<State>,
    /// The rollouts where a failure was turned into a success, newest first, at most
    /// `resume_states`, each with the point its resumed starts are at now.
    #[serde(default)]
    pub backward: Vec<BackwardPlan>,
    /// Plans the backward curriculum finished (won from their episode's start), over
    /// the run.
    #[serde(default)]
    pub mastered: u64,
}

/// One failed rollout of the policy that a candidate fixed, as the backward curriculum
/// walks it: the state where it was fixed, then states further back towards the
/// episode's start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BackwardPlan {
    /// The rollout's states, from the one where the failure was fixed back to its
    /// first, `backward_step` steps apart (only the first with the curriculum off).
    pub points: Vec<State>,
    /// The point resumed now (an index into `points`).
    pub at: usize,
}

impl BackwardPlan {
    /// The state resumed now.
    pub fn current(&self) -> &State {
        &self.points[self.at]
    }
}

impl ImproveState {
    /// An empty buffer, its stream drawn from the run's `seed`.
    pub fn new(seed: u64) -> ImproveState {
        ImproveState {
            obs: Vec::new(),
            actions: Vec::new(),
            weights: Vec::new(),
            rng: Rng::derive(seed, 6),
            rounds: 0,
            improved: 0,
            labelled_states: 0,
            fixed: 0,
            resume: Vec::new(),
            backward: Vec::new(),
            mastered: 0,
        }
    }

    /// Labelled rows held.
    pub fn len(&self) -> usize {
        self.weights.len()
    }

    /// Whether no label is held.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }

    /// Adds the label of one state: `rows` rows (one per UAV under the `unit` layout,
    /// else one), each with `weight`.
    pub fn push(&mut self, obs: &[f32], action: &[f32], weight: f32, rows: usize) {
        self.obs.extend_from_slice(obs);
        self.actions.extend_from_slice(action);
        self.weights.extend(std::iter::repeat_n(weight, rows));
    }

    /// Drops the oldest labels beyond `cap`.
    pub fn trim(&mut self, cap: usize) {
        let excess = self.len().saturating_sub(cap);
        if excess == 0 {
            return;
        }
        let d = self.obs.len() / self.len();
        let a = self.actions.len() / self.len();
        self.obs.drain(..excess * d);
        self.actions.drain(..excess * a);
        self.weights.drain(..excess);
    }
}

/// The imitation term of the PPO loss: `coef · Σ w·ℓ(μ(s), a*) / Σ w` over a random
/// draw of `batch` labels (ℓ the periodic heading loss and squared speed loss of
/// [`imitation_loss`]); the value head gets no gradient from it.
pub struct Imitation<'a> {
    /// The labels (and the stream the draws come from).
    pub state: &'a mut ImproveState,
    /// The settings (`coef`, `batch`).
    pub cfg: &'a ImproveConfig,
    /// How headings are compared.
    pub frame: ActionFrame,
    /// Rows per draw when `cfg.batch` is 0.
    pub default_batch: usize,
    /// Sum of the values returned, for the round's metrics.
    pub total: f64,
    /// Calls that drew labels.
    pub calls: usize,
}

impl AuxLoss for Imitation<'_> {
    fn add_grad(&mut self, net: &ActorCritic, grads: &mut ActorCritic) -> f64 {
        let n = self.state.len();
        if n == 0 || self.cfg.coef == 0.0 {
            return 0.0;
        }
        let m = if self.cfg.batch == 0 {
            self.default_batch
        } else {
            self.cfg.batch
        }
        .max(1);
        let (d, a_dim) = (net.obs_dim, net.act_dim);
        let rows: Vec<usize> = (0..m)
            .map(|_| (self.state.rng.next_u64() % n as u64) as usize)
            .collect();
        let mb: Vec<f32> = rows
            .iter()
            .flat_map(|&i| self.state.obs[i * d..(i + 1) * d].iter().copied())
            .collect();
        let tape = forward(net, &mb);
        let w_sum: f32 = rows.iter().map(|&i| self.state.weights[i]).sum();
        let mut dmu = vec![0.0f32; m * a_dim];
        let mut loss = 0.0;
        for (b, &i) in rows.iter().enumerate() {
            let r = b * a_dim..(b + 1) * a_dim;
            // imitation_loss averages over `m`; rescale that to the weighted mean.
            let scale = self.cfg.coef as f32 * self.state.weights[i] * m as f32 / w_sum.max(1e-12);
            let l = imitation_loss(
                self.frame,
                &tape.mu[r.clone()],
                &self.state.actions[i * a_dim..(i + 1) * a_dim],
                m,
                &mut dmu[r.clone()],
            );
            dmu[r].iter_mut().for_each(|g| *g *= scale);
            loss += l * scale as f64;
        }
        backward(net, &tape, &dmu, &vec![0.0; m], &vec![0.0; a_dim], grads);
        self.total += loss;
        self.calls += 1;
        loss
    }
}
