//! Checkpoint selection (`keep_best`): the network kept for scoring best on the
//! in-training evaluation set, and the score it is ranked by.

use serde::{Deserialize, Serialize};

use crate::evaluation::EvalReport;
use crate::policy::network::ActorCritic;

/// A network kept for scoring best on the in-training evaluation set.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BestNet {
    /// The round after which it was evaluated.
    pub round: usize,
    /// Its score: (successes over both sets, −mean steps of the successes).
    pub score: (usize, f64),
    /// The network, normalisation frozen in.
    pub net: ActorCritic,
}

/// The score [`BestNet`] ranks by, from an in-training evaluation.
pub fn eval_score(report: &EvalReport) -> (usize, f64) {
    let sets: Vec<&crate::evaluation::SetReport> = ["local", "wide"]
        .iter()
        .filter_map(|n| report.set(n))
        .collect();
    let success: usize = sets.iter().map(|s| s.success).sum();
    if success == 0 {
        // No mission to time: the lowest score (and never NaN, which compares false).
        return (0, f64::NEG_INFINITY);
    }
    let steps: f64 = sets
        .iter()
        .filter(|s| s.success > 0)
        .map(|s| s.mean_steps_to_success.unwrap_or(0.0) * s.success as f64)
        .sum::<f64>()
        / success as f64;
    (success, -steps)
}
