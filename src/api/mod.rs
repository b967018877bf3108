//! The product's JSON vocabulary: the wire types of a planning request and its answers,
//! with their OpenAPI schemas. Shared by the HTTP service (`POST /plan`) and the CLI
//! (`simulate --json` prints exactly the answer `POST /plan` gives), so neither can
//! drift from the other. The domain types (`sim`, `planner`) carry no wire annotations;
//! they are turned into these at the boundary, and every name (outcome status, failure
//! reason, event kind) comes from the one definition beside its enum in `sim`.
//!
//! # Layout
//! * [`plan`] — `PlanRequest` and `PlanResponse` (decisions, trajectory, events with
//!   their positions, waypoints), and the plan id.
//! * [`geojson`] — the plan as a typed RFC 7946 FeatureCollection.
//! * [`scenarios`] — scenarios as `GET /scenarios` describes them to front ends.

pub mod antimeridian;
pub mod geojson;
pub mod ground;
pub mod plan;
pub mod scenarios;

pub use geojson::PlanGeoJson;
pub use plan::{ModelRef, PlanRequest, PlanResponse};
