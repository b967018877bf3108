//! The wire form of a plan's answer: what `POST /plan` returns as JSON and
//! `simulate --json` prints. Built from a [`crate::planner::Plan`] by
//! [`super::project`].

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::request::GeoOriginDto;
use crate::planner::robust::{Estimate, Robustness, Uncertainty};
use crate::planner::search::{SearchMode, SearchReport};
use crate::policy::OnnxPolicy;
use crate::sim::Outcome;

/// The version of the answer's schema. 2: every point in mission time is `t_s`
/// (`decisions[].t_s`, `events[].t_s`, `start_t_s`; the request's `state.t_s`), a
/// decision's clock time is `time`, events carry `caption`, `label` and `milestone`,
/// outcomes a `caption`. Version 2 also carries `package` for the `strike` family: an
/// optional addition (absent from every answer of the paper's scenarios, which stay
/// byte for byte as they were), so readers of 2 keep reading.
pub const PLAN_SCHEMA_VERSION: u32 = 2;

/// A name from the vocabulary (a role, an outcome status, an event kind): borrowed
/// from its one definition when the server writes it, owned when a client's answer is
/// read back.
pub type Name = std::borrow::Cow<'static, str>;

/// The model that made a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ModelRef {
    /// Model name.
    pub name: String,
    /// Model version.
    pub version: String,
    /// SHA-256 of the ONNX file.
    pub sha256: String,
    /// Training algorithm.
    pub algorithm: String,
}

impl ModelRef {
    /// The reference of a loaded model.
    pub fn of(p: &OnnxPolicy) -> ModelRef {
        ModelRef {
            name: p.meta().model_name.clone(),
            version: p.meta().model_version.clone(),
            sha256: p.sha256().to_string(),
            algorithm: p.meta().algorithm.clone(),
        }
    }
}

/// How the mission ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OutcomeDto {
    /// `success`, `failure` or `truncated` (step cap reached).
    #[schema(example = "success")]
    #[schema(value_type = String)]
    pub status: Name,
    /// For failures: `shot_down`, `left_map` or `too_close` (within the request's
    /// `clearance_km` of a ready SAM's range).
    #[schema(value_type = Option<String>)]
    pub reason: Option<Name>,
    /// For failures: the UAV lost.
    pub uav: Option<usize>,
    /// For `shot_down`: the SAM that fired; for `too_close`: the SAM it came too close
    /// to.
    pub by_sam: Option<usize>,
    /// A human phrase for it: `success`, `failure: shot down`, `truncated at the step
    /// cap` (what pictures print).
    pub caption: String,
}

impl From<&Outcome> for OutcomeDto {
    fn from(o: &Outcome) -> Self {
        let failure = o.failure();
        OutcomeDto {
            status: Name::Borrowed(o.status().as_str()),
            reason: failure.map(|f| Name::Borrowed(f.reason().as_str())),
            uav: failure.and_then(|f| f.uav()),
            by_sam: failure.and_then(|f| f.by_sam()),
            caption: o.caption(),
        }
    }
}

/// One UAV's command for one step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CommandDto {
    /// UAV index.
    pub uav: usize,
    /// `fighter`, `jammer` or `decoy`.
    #[schema(value_type = String)]
    pub role: Name,
    /// Compass heading: degrees clockwise from north, [0, 360).
    pub heading_compass_deg: f64,
    /// Math heading: radians counter-clockwise from east (+x), (−π, π].
    pub heading_math_rad: f64,
    /// Ground speed, m/s.
    pub speed_mps: f64,
    /// Where the UAV is when the command starts: latitude, degrees, when the plan has
    /// an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat_deg: Option<f64>,
    /// Longitude there, degrees, when the plan has an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon_deg: Option<f64>,
}

/// The commands of one decision step, held for `dt_s` seconds from `t_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DecisionDto {
    /// Step, from 1.
    pub step: u32,
    /// Mission time at the start of the step, s.
    pub t_s: f64,
    /// The same time on the clock (RFC 3339, UTC), when the request gave a `start_time`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
    /// Commands of the UAVs alive at the start of the step.
    pub commands: Vec<CommandDto>,
}

/// A point of a plan placed on the Earth and the clock: latitude and longitude when the
/// plan has an origin, the clock time when the request gave a `start_time`. Flattened
/// into every point that has them (track points, waypoints, events).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Placed {
    /// Latitude, degrees, when the plan has an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat_deg: Option<f64>,
    /// Longitude, degrees, when the plan has an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon_deg: Option<f64>,
    /// The same time on the clock (RFC 3339, UTC), when the request gave a `start_time`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
}

/// A point of a track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TrackPoint {
    /// Time, s.
    pub t_s: f64,
    /// East, km.
    pub x_km: f64,
    /// North, km.
    pub y_km: f64,
    /// Where it is on the Earth and when on the clock, when the request placed the plan.
    #[serde(flatten)]
    pub placed: Placed,
}

/// A UAV's trajectory, one point per step while alive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TrackDto {
    /// UAV index.
    pub uav: usize,
    /// Role.
    #[schema(value_type = String)]
    pub role: Name,
    /// Points from t = 0.
    pub points: Vec<TrackPoint>,
}

/// A turn point for a controller: fly from the previous waypoint to this one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Waypoint {
    /// Time of arrival, s.
    pub t_s: f64,
    /// East, km.
    pub x_km: f64,
    /// North, km.
    pub y_km: f64,
    /// Speed on the leg that ends here, m/s; for the start, the first leg's.
    pub speed_mps: f64,
    /// Where it is on the Earth and when on the clock, when the request placed the plan.
    #[serde(flatten)]
    pub placed: Placed,
}

/// A UAV's route simplified to turn points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RouteDto {
    /// UAV index.
    pub uav: usize,
    /// Role.
    #[schema(value_type = String)]
    pub role: Name,
    /// Altitude to fly at, m above the start (the request's `altitude_m`).
    pub altitude_m: f64,
    /// Radius within which a waypoint counts as reached, m; flying the waypoints so
    /// stays within `fidelity_m` of the planned track.
    pub acceptance_radius_m: f64,
    /// Largest distance of such a flight from the planned track, m.
    pub fidelity_m: f64,
    /// Waypoints from the start to the last position.
    pub waypoints: Vec<Waypoint>,
}

/// Something that happened, with its time and place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EventDto {
    /// Step during which it happened (0 = at the start).
    pub step: u32,
    /// Mission time at the end of that step, s.
    pub t_s: f64,
    /// `jamming_on`, `jamming_off`, `sam_engaged`, `uav_destroyed`, `sam_ready`,
    /// `sam_destroyed`, `left_map`.
    #[schema(value_type = String)]
    pub kind: Name,
    /// A short caption, as pictures and GeoJSON print it: `jamming on`, `decoy lost`,
    /// `SAM destroyed`, …
    pub caption: String,
    /// A sentence naming the units: `SAM 0 destroyed by the fighter`, …
    pub label: String,
    /// Whether pictures and GeoJSON mark it on the map (jamming on, a unit lost, a SAM
    /// destroyed, leaving the map); the others are listed only.
    pub milestone: bool,
    /// The SAM concerned, if any (for `uav_destroyed`, the SAM that fired).
    pub sam: Option<usize>,
    /// The UAV concerned, if any (for `sam_destroyed`, the fighter that fired).
    pub uav: Option<usize>,
    /// Where it happened, east, km: jamming at the jammer, an engagement, a loss or
    /// leaving the map at the UAV, a reload or a destruction at the SAM.
    pub x_km: f64,
    /// Where it happened, north, km.
    pub y_km: f64,
    /// Where it happened on the Earth and when on the clock, when the request placed
    /// the plan.
    #[serde(flatten)]
    pub placed: Placed,
}

/// A planned mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "schema_version": 2,
    "plan_id": "4c8bb51076c6d82dd0efd902c96217df",
    "scenario": "fighter-jammer",
    "model": {"name": "fighter-jammer", "version": "1", "algorithm": "ppo+improve",
              "sha256": "973ad3307ba0cbeb564e4d39f80a2ec9ee093ab54d4f15bc82cc65fde88e76d7"},
    "deterministic": true,
    "outcome": {"status": "success", "reason": null, "uav": null, "by_sam": null, "caption": "success"},
    "steps": 40, "dt_s": 4.0, "mission_time_s": 160.0, "start_t_s": 0.0,
    "decisions": [{"step": 1, "t_s": 0.0, "commands": [
        {"uav": 0, "role": "fighter", "heading_compass_deg": 52.607, "heading_math_rad": 0.6526, "speed_mps": 151.12},
        {"uav": 1, "role": "jammer", "heading_compass_deg": 10.010, "heading_math_rad": 1.3961, "speed_mps": 246.57}]}],
    "trajectory": [{"uav": 0, "role": "fighter", "points": [{"t_s": 0.0, "x_km": 40.0, "y_km": 40.0}, {"t_s": 4.0, "x_km": 40.480, "y_km": 40.367}]}],
    "events": [{"step": 23, "t_s": 92.0, "kind": "jamming_on", "caption": "jamming on", "label": "jamming on (SAM 0)",
                "milestone": true, "sam": 0, "uav": null, "x_km": 40.638, "y_km": 49.916},
               {"step": 40, "t_s": 160.0, "kind": "sam_destroyed", "caption": "SAM destroyed", "label": "SAM 0 destroyed by the fighter",
                "milestone": true, "sam": 0, "uav": 0, "x_km": 80.0, "y_km": 80.0}],
    "search": {"mode": "auto", "searched": false, "candidates": 0, "iterations": 0, "succeeded": 0, "winner": null,
               "deterministic_outcome": {"status": "success", "reason": null, "uav": null, "by_sam": null, "caption": "success"},
               "deterministic_steps": 40, "cut_short": false, "compute_ms": 0.0},
    "waypoints": [{"uav": 0, "role": "fighter", "altitude_m": 1000.0, "acceptance_radius_m": 100.0, "fidelity_m": 200.0,
                   "waypoints": [
        {"t_s": 0.0, "x_km": 40.0, "y_km": 40.0, "speed_mps": 151.12},
        {"t_s": 4.0, "x_km": 40.480, "y_km": 40.367, "speed_mps": 151.12}]}]
}))]
pub struct PlanResponse {
    /// The version of this answer's schema ([`PLAN_SCHEMA_VERSION`]): a client reads
    /// the versions it knows and refuses others.
    pub schema_version: u32,
    /// Identifier of this plan: a hash of the request and the model, so the same input
    /// gives the same id.
    pub plan_id: String,
    /// Scenario.
    pub scenario: String,
    /// Model used.
    pub model: ModelRef,
    /// Whether actions were the policy mean.
    pub deterministic: bool,
    /// How it ended.
    pub outcome: OutcomeDto,
    /// The step the mission ended at (counted from t = 0, also for a re-plan).
    pub steps: u32,
    /// Seconds per step.
    pub dt_s: f64,
    /// Mission time at the end, s (from t = 0, also for a re-plan).
    pub mission_time_s: f64,
    /// Mission time this plan starts at, s: 0, or a re-plan's `state.t_s` (its
    /// decisions, trajectory and events go on from there).
    pub start_t_s: f64,
    /// The origin that places the map on the Earth: the request's, or the default
    /// chosen for units given in degrees. Absent without either.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<GeoOriginDto>,
    /// The mission's start (RFC 3339, UTC), when the request gave one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_time: Option<String>,
    /// The decision sequence (empty when the request's `omit` names it).
    pub decisions: Vec<DecisionDto>,
    /// The trajectory of every UAV (empty when omitted).
    pub trajectory: Vec<TrackDto>,
    /// Every event, with where it happened (empty when omitted).
    pub events: Vec<EventDto>,
    /// Turn points per UAV for a controller (empty when omitted).
    pub waypoints: Vec<RouteDto>,
    /// What the search did.
    pub search: SearchDto,
    /// The plan's estimated success probability under the request's uncertainty.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robustness: Option<RobustnessDto>,
    /// In the `strike` family: the package as planned and its strikes (which fighter
    /// struck which SAM, when). Absent for the paper's scenarios, whose answers are as
    /// they were.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub package: Option<super::package_answer::PackageDto>,
}

/// What planning by search did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SearchDto {
    /// `none`, `auto` or `best`.
    pub mode: SearchMode,
    /// Whether a search ran (`auto` searches only when the deterministic rollout fails).
    pub searched: bool,
    /// Candidates flown.
    pub candidates: usize,
    /// Iterations run.
    pub iterations: usize,
    /// Candidates that succeeded.
    pub succeeded: usize,
    /// The candidate the plan is (`null`: the deterministic rollout).
    pub winner: Option<WinnerDto>,
    /// How the policy's deterministic rollout ended.
    pub deterministic_outcome: OutcomeDto,
    /// After how many steps.
    pub deterministic_steps: u32,
    /// Whether the server's step budget (`SEAD_MAX_SEARCH_STEPS`) stopped the search
    /// before its iterations were done: the plan is then the best found within the
    /// budget. The budget counts simulator steps, not time, so identical requests are
    /// cut at the same place and get the same plan whatever the load.
    pub cut_short: bool,
    /// Time spent searching, ms (0 when no search ran; the only part of an answer that
    /// varies between identical requests).
    pub compute_ms: f64,
}

/// Which candidate won.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct WinnerDto {
    /// Iteration, from 0.
    pub iteration: usize,
    /// Candidate within the iteration, from 0.
    pub candidate: usize,
}

/// A success probability estimated by Monte Carlo.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EstimateDto {
    /// Samples that succeeded / samples.
    pub success_probability: f64,
    /// Lower end of the 95 % Wilson interval.
    pub ci95_low: f64,
    /// Upper end of the 95 % Wilson interval.
    pub ci95_high: f64,
    /// Samples that succeeded.
    pub successes: usize,
}

/// The plan under uncertain positions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RobustnessDto {
    /// Monte-Carlo samples of the true positions.
    pub samples: usize,
    /// Standard deviation of the SAMs' positions used, km.
    pub sam_pos_std_km: f64,
    /// Standard deviation of the UAVs' starts used, km.
    pub uav_pos_std_km: f64,
    /// The decision sequence flown as returned, then each UAV on along its last leg
    /// (its last heading and speed, what a vehicle does at a mission's end without
    /// an end item) up to the step cap.
    pub open_loop: EstimateDto,
    /// The policy flown closed-loop from each sample.
    pub closed_loop: EstimateDto,
}

impl From<Estimate> for EstimateDto {
    fn from(e: Estimate) -> Self {
        EstimateDto {
            success_probability: e.p,
            ci95_low: e.ci95.0,
            ci95_high: e.ci95.1,
            successes: e.successes,
        }
    }
}

impl RobustnessDto {
    /// The estimates of `r` under `u`.
    pub fn new(r: &Robustness, u: &Uncertainty) -> RobustnessDto {
        RobustnessDto {
            samples: u.samples,
            sam_pos_std_km: u.sam_pos_std_km,
            uav_pos_std_km: u.uav_pos_std_km,
            open_loop: r.open_loop.into(),
            closed_loop: r.closed_loop.into(),
        }
    }
}

impl From<&SearchReport> for SearchDto {
    fn from(r: &SearchReport) -> Self {
        SearchDto {
            mode: r.mode,
            searched: r.searched,
            candidates: r.candidates,
            iterations: r.iterations,
            succeeded: r.succeeded,
            winner: r.winner.map(|w| WinnerDto {
                iteration: w.iteration,
                candidate: w.candidate,
            }),
            deterministic_outcome: (&r.deterministic.0).into(),
            deterministic_steps: r.deterministic.1,
            cut_short: r.cut_short,
            compute_ms: r.compute.as_secs_f64() * 1e3,
        }
    }
}
