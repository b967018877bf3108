//! The settings of policy improvement at the policy's own states ([`super`]), one
//! documented struct read from the run file's `[improve]` table.

use serde::{Deserialize, Serialize};

/// Settings of policy improvement at the policy's own states (off unless `every > 0`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImproveConfig {
    /// Run an improvement round every this many rounds (0 = off).
    pub every: usize,
    /// Fresh starts drawn per improvement round (from the environments' own
    /// randomisations); the deterministic policy flies each once.
    pub starts: usize,
    /// Rollouts improved per round at most, failures first (each costs
    /// `states × candidates` lockstep rollouts), so a round's cost is bounded.
    pub max_improved: usize,
    /// Slow successes improved per round on top of `max_improved` (0: only those
    /// `max_improved` leaves after the failures), so that labels that shorten missions
    /// keep coming while failures are many.
    pub max_slow: usize,
    /// A success is also improved when its mission is longer than this many times the
    /// physical lower bound (`sim::bound`); 0: failures only.
    pub slow_factor: f64,
    /// States of one rollout tried at most; they are spread evenly over it, at least
    /// `stride` steps apart.
    pub states: usize,
    /// With `f > 0`, a candidate is flown at most `⌈f · b⌉ + 10` steps, `b` the lower
    /// bound on the steps still needed from the state tried (`sim::bound`): a success
    /// later than that is no label worth its cost, and failed rollouts that wander to
    /// the step cap (fixed-wing orbits) otherwise cost up to 1000 steps per candidate.
    /// 0: to the end of the episode.
    pub horizon_factor: f64,
    /// Smallest step between two tried states of one rollout.
    pub stride: usize,
    /// Heading (or turn) offsets tried on each UAV, in action units (π rad for a
    /// heading), on top of the policy's mean.
    pub heading_offsets: Vec<f32>,
    /// Speed offsets tried on each UAV, in action units (±2 saturate at the limits).
    pub speed_offsets: Vec<f32>,
    /// For how many steps a candidate's offset is held before the policy flies on.
    /// A single step is the classic rollout improvement; longer holds let one label
    /// stand for a manoeuvre the policy cannot find one step at a time.
    pub holds: Vec<u32>,
    /// A success counts as an improvement on a slower one only when it is at least
    /// this many steps shorter.
    pub min_gain_steps: u32,
    /// How many steps of the winning candidate are labelled (at most its hold): the
    /// state tried and the ones its offset carries it through.
    pub label_steps: usize,
    /// Labels kept at most (a recent window: the oldest go first, since their states
    /// came from older policies).
    pub buffer: usize,
    /// λ of the imitation term inside the PPO loss (one optimiser and schedule,
    /// DAPG-style): `policy + vf·value + λ·Σ w·imitation / Σ w` per minibatch.
    pub coef: f64,
    /// Labelled rows drawn per PPO minibatch (0: the minibatch size).
    pub batch: usize,
    /// Failed starts kept for replay (0 = no replay): each round re-flies them and
    /// drops those the policy now wins.
    pub replay: usize,
    /// Share of training episodes started from the replayed failures (Jiang et al.
    /// 2021's prioritised level replay, with failure as the priority).
    pub replay_share: f64,
    /// Mid-episode states kept for resumed starts (0 = off): the states of the
    /// policy's own failed rollouts at which a candidate turned the failure into a
    /// success, newest first. Each is a point on a successful plan where the policy
    /// went wrong; a share of the training episodes starts there.
    pub resume_states: usize,
    /// Share of training episodes resumed from those states.
    pub resume_share: f64,
    /// A backward curriculum along those plans (0 = off: a resumed state stays where
    /// the failure was fixed). With `k > 0` each plan keeps its rollout's states every
    /// `k` steps back to the episode's start; every round the deterministic policy
    /// flies from each plan's current state, and where it now wins, that plan's
    /// resumed state moves `k` steps back, towards the start (Salimans & Chen 2018's
    /// starts moved back along a demonstration, the demonstration being the search's
    /// fix). A plan won from its first state is done and dropped, making room. The
    /// resets' turn through the plans then goes on across rounds, so every plan's point
    /// is practised (with `0` it restarts each round at the newest).
    pub backward_step: usize,
}

impl Default for ImproveConfig {
    fn default() -> Self {
        ImproveConfig {
            every: 0,
            starts: 32,
            max_improved: 8,
            max_slow: 0,
            slow_factor: 1.15,
            states: 12,
            stride: 3,
            horizon_factor: 0.0,
            heading_offsets: vec![-0.5, -0.2, 0.2, 0.5],
            speed_offsets: vec![-2.0, 2.0],
            holds: vec![1, 4, 16],
            min_gain_steps: 2,
            label_steps: 4,
            buffer: 20_000,
            coef: 1.0,
            batch: 0,
            replay: 256,
            replay_share: 0.25,
            resume_states: 0,
            resume_share: 0.1,
            backward_step: 0,
        }
    }
}

impl ImproveConfig {
    /// The problems of these settings, each named.
    pub fn problems(&self) -> Vec<&'static str> {
        let mut p = Vec::new();
        if self.every == 0 {
            return p;
        }
        if self.holds.is_empty() || self.holds.contains(&0) {
            p.push("improve.holds needs at least one hold, each of at least one step");
        }
        if self.heading_offsets.is_empty() && self.speed_offsets.is_empty() {
            p.push("improve needs heading_offsets or speed_offsets");
        }
        if self.states == 0 || self.stride == 0 || self.label_steps == 0 {
            p.push("improve.states, improve.stride and improve.label_steps must be positive");
        }
        if !(0.0..=1.0).contains(&self.replay_share) {
            p.push("improve.replay_share must lie in [0, 1]");
        }
        if !(0.0..=1.0).contains(&self.resume_share) || self.replay_share + self.resume_share > 1.0
        {
            p.push("improve.resume_share must lie in [0, 1], and with replay_share at most 1");
        }
        if self.backward_step > 0 && self.resume_states == 0 {
            p.push("improve.backward_step moves resumed states: it needs improve.resume_states");
        }
        if self.horizon_factor.is_nan() || self.horizon_factor < 0.0 {
            p.push("improve.horizon_factor must be at least 0");
        }
        if self.coef.is_nan() || self.coef < 0.0 {
            p.push("improve.coef must be at least 0");
        }
        p
    }
}
