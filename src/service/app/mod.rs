//! The application layer: what the service holds and how a plan request becomes a
//! plan, between the HTTP handlers above and the engine below. Nothing here parses
//! HTTP; files import down this list.
//!
//! * [`tokens`] — the accepted bearer tokens.
//! * [`registry`] — the loaded models and each scenario's default.
//! * [`app_state`] — `AppState`, everything the handlers share.
//! * [`plan_job`] — `PlanJob`: a checked request with its model resolved.
//! * [`planning`] — admits a job, hands it to the engine, counts its plan; other CPU
//!   work on the blocking pool under the same limits.

pub mod app_state;
pub mod plan_job;
pub mod planning;
pub mod registry;
pub mod tokens;
