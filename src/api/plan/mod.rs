//! `POST /plan`: the request, its one check, the plan id, the answer, and how a plan
//! becomes the answer.
//!
//! # Layout
//! Files import down this list, never up; this module only declares and re-exports.
//! * [`request`] — the request's wire types, as clients write them.
//! * [`units`] — the units as the request and the answer write them (roles,
//!   overrides, SAM ranges; the answer's package and strikes).
//! * [`mission_scenario`] — the scenario a request's units make
//!   ([`mission_scenario::mission_scenario`]).
//! * [`package_answer`] — the answer's `package` block (units as planned, strikes).
//! * [`answer`] — the answer's wire types (also `simulate --json`).
//! * [`project`] — a [`crate::planner::Plan`] projected into the answer, placed on the
//!   Earth and the clock ([`Placement`]).
//! * [`id`] — the plan id.
//! * [`place`] — units in km or degrees placed on the map; a state's times in steps.
//! * [`check`] — [`PlanRequest::check`], the one entrance: wire form to a
//!   [`CheckedPlan`] that cannot be invalid.

pub mod answer;
pub mod check;
pub mod id;
pub mod mission_scenario;
pub mod package_answer;
pub mod place;
pub mod project;
pub mod units;
// The schema bounds of a heading in radians must be literals (±2π written out), which
// clippy reads as an approximated constant.
#[allow(clippy::approx_constant)]
pub mod request;

pub use answer::{
    CommandDto, DecisionDto, EstimateDto, EventDto, ModelRef, Name, OutcomeDto, Placed,
    PlanResponse, RobustnessDto, RouteDto, SearchDto, TrackDto, TrackPoint, Waypoint, WinnerDto,
    PLAN_SCHEMA_VERSION,
};
pub use check::{CheckedPlan, Limits, ModelFacts};
pub use id::plan_id;
pub use project::Placement;
pub use request::{
    AltitudeDto, AnswerPart, GeoOriginDto, MissionStateDto, PlanRequest, PositionGeo, PositionKm,
    SamSpecDto, SamStartDto, SamStateDto, SearchRequest, SituationDto, UavSpecDto, UavStartDto,
    UavStateDto, UncertaintyDto, UnitPosition, DEFAULT_ALTITUDE_M, MAX_ALTITUDE_M, MIN_ALTITUDE_M,
};
