//! Shared state of the service: the model registry, readiness, limits, tokens, the
//! engine and its counts.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use tokio::sync::Semaphore;

use crate::api::plan::Limits;
use crate::service::app::registry::Registry;
use crate::service::app::tokens::TokenStore;
use crate::service::compute::tally::Stats;

/// Everything the handlers share.
#[derive(Clone)]
pub struct AppState {
    /// The models (read-only after start-up, so no lock).
    pub registry: Arc<Registry>,
    /// False before start-up completes and once draining begins; `/readyz` reports it.
    pub ready: Arc<AtomicBool>,
    /// Admission control: one permit per plan admitted (running or waiting for a
    /// worker). `try_acquire` failing means overload, answered 503 at once rather than
    /// queueing without bound.
    pub admission: Arc<Semaphore>,
    /// Admission by work: one permit per simulator step a plan may run at worst
    /// ([`Actions::worst_case_steps`](crate::planner::search::Actions::worst_case_steps),
    /// at most `work_capacity`), waited for in arrival order, so the work admitted at
    /// once is bounded and a few maximal searches queue instead of sharing the CPU until
    /// they all time out.
    pub work: Arc<Semaphore>,
    /// The permits of `work`: the most a single plan takes.
    pub work_capacity: u32,
    /// One permit per worker thread: caps the CPU tasks (pictures) running on the
    /// blocking pool. Plans run on the engine's threads, as many as there are workers.
    pub workers: Arc<Semaphore>,
    /// What a request may ask for: step cap, search and uncertainty budgets.
    pub limits: Limits,
    /// Admission limit (for messages).
    pub max_in_flight: usize,
    /// Bearer tokens (read again on SIGHUP); `None` = authentication off.
    pub tokens: Option<Arc<TokenStore>>,
    /// This service's own counts (the Prometheus metrics are process-wide).
    pub stats: Arc<Stats>,
    /// The planning engine: every plan's rollouts, batched across requests.
    pub engine: Arc<crate::service::compute::batch_engine::Engine>,
}

impl AppState {
    /// Whether the service should receive traffic.
    pub fn is_ready(&self) -> bool {
        self.ready.load(Ordering::SeqCst) && !self.registry.models.is_empty()
    }
}
