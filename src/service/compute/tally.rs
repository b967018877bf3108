//! This service's own counts of its plans (the Prometheus metrics are process-wide):
//! what the engine completed or cancelled, and its largest batch.

use std::sync::atomic::Ordering;

use crate::planner::PlanError;

/// Counts of one service instance, for tests and diagnostics.
#[derive(Debug, Default)]
pub struct Stats {
    /// Rollouts that ran to the end of their episode.
    pub plans_completed: std::sync::atomic::AtomicU64,
    /// Rollouts stopped early because their request was gone.
    pub plans_cancelled: std::sync::atomic::AtomicU64,
    /// The most rows the engine has put in one inference call.
    pub largest_batch: std::sync::atomic::AtomicUsize,
}

/// What planning counted: a rollout stopped because its request was gone (the engine
/// calls it), or finished.
pub fn count_outcome(stats: &Stats, out: &Result<(), &PlanError>) {
    match out {
        Err(PlanError::Cancelled { steps }) => {
            stats.plans_cancelled.fetch_add(1, Ordering::Relaxed);
            metrics::counter!("sead_plans_cancelled_total").increment(1);
            metrics::counter!("sead_steps_simulated_total").increment(*steps as u64);
        }
        Ok(()) => {
            stats.plans_completed.fetch_add(1, Ordering::Relaxed);
        }
        Err(_) => {}
    }
}
