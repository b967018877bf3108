//! The transport layer: the accept loop and connections, the layers every answer
//! passes, the extractors and content negotiation, authentication, the handlers (one
//! file per resource) and the OpenAPI document.
//!
//! * [`server`] — the accept loop and connections: cap, header and idle timeouts,
//!   accept back-off, drain.
//! * [`layers`] — security headers; oversized bodies refused before they are read.
//! * [`auth`] — the middleware that checks bearer tokens.
//! * [`extract`] — JSON and query extractors whose rejections are `ApiError`s.
//! * [`negotiate`] — the answer's form (JSON, GeoJSON, SVG, PNG, ground-station files)
//!   from the query and the `Accept` header.
//! * [`dto`] — the wire types of the service's own resources (models, health); the
//!   plan's are in [`crate::api`].
//! * [`routes`] — the handlers, one file per resource (plan, scenarios, models,
//!   health, page).
//! * [`openapi`] — the OpenAPI document.

pub mod auth;
pub mod dto;
pub mod extract;
pub mod layers;
pub mod negotiate;
pub mod openapi;
pub mod routes;
pub mod server;
