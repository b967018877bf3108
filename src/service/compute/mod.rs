//! The compute layer: the planning engine's threads, which step every request's
//! rollouts together with one batched inference per model per step, and the counts
//! they keep. Nothing here knows HTTP.
//!
//! * [`tally`] — this instance's counts of plans completed and cancelled.
//! * [`batch_engine`] — the engine (named apart from `sim::engine`, the simulator's).

pub mod batch_engine;
pub mod tally;
