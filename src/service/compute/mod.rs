//! The compute layer: the planning engine's threads, which step every request's
//! rollouts together with one batched inference per model per step, and the counts
//! they keep. Nothing here knows HTTP.
//!
//! * [`stats`] — this instance's counts of plans completed and cancelled.
//! * [`engine`] — the engine.

pub mod engine;
pub mod stats;
