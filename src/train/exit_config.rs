//! The settings of search-guided training ([`super::exit`]), a part of the run
//! configuration.

use serde::{Deserialize, Serialize};

/// Settings of search-guided training.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExitConfig {
    /// Search for labels every this many rounds (0 = off, the paper's setting).
    pub every: usize,
    /// Starts drawn per search round; those the policy already wins cost one rollout.
    pub starts: usize,
    /// Search candidates per iteration.
    pub candidates: usize,
    /// Search iterations at most.
    pub iterations: usize,
    /// The search's temperature on the policy's own noise.
    pub temperature: f32,
    /// Search for the shortest success within the budget (`best`) instead of the first.
    pub best: bool,
    /// Also search from starts the policy wins, when its mission is longer than this
    /// many times the physical lower bound (0 = only failures).
    pub slow_factor: f64,
    /// Also label the plans the policy already wins with its own actions
    /// (self-imitation), so that the supervised steps hold what works instead of pulling
    /// the network towards the hard cases alone.
    pub anchor: bool,
    /// Where the policy fails, first search from its own plan rewound this many steps
    /// before the failure (in order; the policy's steps up to there are kept), so the
    /// labels correct the states the policy itself reaches; then, if none of those is
    /// solved, from the start. Empty: from the start only.
    pub rewind: Vec<usize>,
    /// Supervised minibatch steps on the buffer after every round.
    pub minibatches: usize,
    /// Labelled transitions kept at most (oldest dropped first).
    pub buffer: usize,
    /// Adam step size of the supervised steps.
    pub lr: f64,
}

impl Default for ExitConfig {
    fn default() -> Self {
        ExitConfig {
            every: 0,
            starts: 32,
            candidates: 64,
            iterations: 8,
            temperature: 3.0,
            best: false,
            slow_factor: 0.0,
            anchor: false,
            rewind: Vec::new(),
            minibatches: 8,
            buffer: 50_000,
            lr: 3e-4,
        }
    }
}
