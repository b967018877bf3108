//! The online planning service (cargo feature `serve`): axum on tokio, the checked
//! ONNX policies of `models/`, and the simulator, behind `POST /plan`.
//!
//! # Layout
//! Three floors, each importing only those below it (`scripts/module-cycles.py`
//! checks that no files import in a circle), and the composition root on top:
//! * [`startup`] — `Application::build` loads the models, starts the engine and binds
//!   the listener; `run` serves until the shutdown future resolves, then drains;
//!   `router` lays out the routes and layers. The only file that sees every floor.
//! * [`http`] — transport: the server loop, layers, extractors, negotiation,
//!   authentication, the handlers and the OpenAPI document.
//! * [`app`] — application: shared state, the model registry, tokens, the planning
//!   job and its admission.
//! * [`compute`] — the planning engine's threads and their counts.
//! * foundations every floor uses: [`settings`] (`ServeConfig`: CLI flags and `SEAD_*`
//!   environment variables), [`error`] (`ApiError`, the one error type of the HTTP
//!   boundary, as RFC 9457 problem details) and [`metrics`] (Prometheus).
//!
//! CPU work runs off the async threads: plans on the engine's `workers` threads, PNG
//! rasterising on tokio's blocking pool under a semaphore of `workers` permits; the
//! async threads only parse, validate and answer.

pub mod app;
pub mod compute;
pub mod error;
pub mod http;
pub mod metrics;
pub mod settings;
pub mod startup;

pub use settings::ServeConfig;
pub use startup::Application;
