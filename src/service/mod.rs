//! The online planning service (cargo feature `serve`): axum on tokio, the checked
//! ONNX policies of `models/`, and the simulator, behind `POST /plan`.
//!
//! # Layout
//! * [`config`] — `ServeConfig`: CLI flags and `SEAD_*` environment variables.
//! * [`startup`] — `Application::build` loads the models and binds the listener;
//!   `run` serves until the shutdown future resolves, then drains.
//! * [`state`] — shared state: the model registry, limits, readiness, auth.
//! * [`error`] — `ApiError`, the one error type of the HTTP boundary, as RFC 9457
//!   problem details; and the layer that gives axum's own errors the same shape.
//! * [`dto`] — the wire types (requests, responses) and their OpenAPI schemas.
//! * [`routes`] — the handlers.
//! * [`openapi`] — the OpenAPI document.
//! * [`metrics`] — Prometheus metrics.
//! * [`page`] — the planning page at `/`, its assets compiled into the binary.
//!
//! CPU work (rollouts and ONNX inference) runs on tokio's blocking pool, bounded by a
//! semaphore of `workers` permits; the async threads only parse, validate and answer.

pub mod config;
pub mod dto;
pub mod error;
pub mod metrics;
pub mod openapi;
pub mod page;
pub mod routes;
pub mod startup;
pub mod state;

pub use config::ServeConfig;
pub use startup::Application;
