//! The wire form of a `POST /plan` request, as clients write it: units in km or
//! degrees, a start or a mission under way, and the options. Nothing here is checked:
//! [`super::check`] turns it into a [`super::CheckedPlan`], once.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::units::whole;
pub use super::units::{
    PositionGeo, PositionKm, SamSpecDto, SamStartDto, SituationDto, UavSpecDto, UavStartDto,
    UnitPosition,
};
use crate::geo::GeoOrigin;
use crate::planner::search::SearchMode;
use crate::sim::{Scenario, Situation, UavRole};

/// A mission under way, for re-planning the rest of it (instead of `situation`): the
/// elapsed time and every unit's state, as the front end knows it now.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "t_s": 80.0,
    "uavs": [
        {"position": {"x_km": 52.1, "y_km": 49.8}, "heading_compass_deg": 45.0, "speed_mps": 180.0},
        {"position": {"x_km": 44.0, "y_km": 41.5}, "heading_compass_deg": 50.0, "speed_mps": 150.0}
    ],
    "sams": [{"position": {"x_km": 85.0, "y_km": 78.0}, "cooldown_s": 0.0}]
}))]
pub struct MissionStateDto {
    /// Mission time now, s: a whole number of steps (`dt_s`, 4 s), below the step cap.
    #[schema(example = 80.0, minimum = 0.0, multiple_of = 4.0)]
    pub t_s: f64,
    /// Every UAV, in the scenario's order (lost ones too, with `alive: false`): two in
    /// the paper's scenarios; in the `strike` family the package, each with its `role`
    /// (and overrides, as in `situation`).
    #[schema(min_items = 1)]
    pub uavs: Vec<UavStateDto>,
    /// Every SAM, in the scenario's order (destroyed ones too): one in the paper's
    /// scenarios, the package's in the `strike` family.
    #[schema(min_items = 1)]
    pub sams: Vec<SamStateDto>,
    /// The map's side, km (`strike` only, as in `situation`).
    #[schema(example = 200.0, minimum = 50.0, maximum = 500.0)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map_size_km: Option<f64>,
}

/// One UAV of a mission under way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct UavStateDto {
    /// Where it is now, in km or in latitude and longitude.
    pub position: UnitPosition,
    /// Heading flown now, compass degrees (clockwise from north; −360 to 360, taken
    /// modulo a turn). Give this or `heading_math_rad`; needed under flight limits (a
    /// UAV turns from there; for a lost UAV, the heading it last flew, which the
    /// fixed-wing policies still see).
    #[schema(example = 45.0, minimum = -360.0, maximum = 360.0)]
    pub heading_compass_deg: Option<f64>,
    /// Heading flown now, math radians (counter-clockwise from east; −2π to 2π): what
    /// the plan's decisions report, so that a state read off a plan re-plans exactly.
    #[schema(minimum = -6.283185307179586, maximum = 6.283185307179586)]
    pub heading_math_rad: Option<f64>,
    /// Speed flown now, m/s; needed under flight limits (for a lost UAV, the speed it
    /// last flew).
    #[schema(example = 180.0, minimum = 0.0)]
    pub speed_mps: Option<f64>,
    /// Not destroyed (default true). A lost fighter or jammer has failed the mission.
    pub alive: Option<bool>,
    /// Its role (required in the `strike` family, as in `situation`).
    #[schema(value_type = Option<String>, example = "fighter")]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub role: Option<UavRole>,
    /// Its attack or jam range, km (`strike` only, as in `situation`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_km: Option<f64>,
    /// Its top speed, m/s (`strike` only, as in `situation`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_mps: Option<f64>,
    /// A fighter's weapons left now (`strike` only; default unlimited).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "whole"
    )]
    pub weapons: Option<u32>,
}

impl UavStateDto {
    /// Its role and overrides.
    pub fn spec(&self) -> UavSpecDto {
        UavSpecDto {
            role: self.role,
            range_km: self.range_km,
            max_speed_mps: self.max_speed_mps,
            weapons: self.weapons,
        }
    }
}

/// One SAM of a mission under way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SamStateDto {
    /// Where it is now (perhaps found elsewhere than planned).
    pub position: UnitPosition,
    /// Not destroyed (default true).
    pub alive: Option<bool>,
    /// Its re-engagement timer, s: it cannot fire for this long (a whole number of
    /// steps, at most the scenario's re-engagement time; default 0, ready).
    #[schema(example = 0.0, minimum = 0.0, multiple_of = 4.0)]
    pub cooldown_s: Option<f64>,
    /// Its range, km (`strike` only, as in `situation`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_km: Option<f64>,
    /// Its range while jammed, km (`strike` only, as in `situation`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jammed_range_km: Option<f64>,
    /// Its re-engagement time, s (`strike` only, as in `situation`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reengage_s: Option<f64>,
}

impl SamStateDto {
    /// Its ranges and re-engagement.
    pub fn spec(&self) -> SamSpecDto {
        SamSpecDto {
            range_km: self.range_km,
            jammed_range_km: self.jammed_range_km,
            reengage_s: self.reengage_s,
        }
    }
}

/// The altitude each UAV flies at in ground-station files and waypoints, m above
/// its start (the simulator is 2-D): one number for every UAV, or one per UAV.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum AltitudeDto {
    /// The same for every UAV.
    All(f64),
    /// One per UAV, in the scenario's order.
    PerUav(Vec<f64>),
}

impl<'de> Deserialize<'de> for AltitudeDto {
    /// A number or an array of numbers, with an error that says so (an untagged enum
    /// would name itself instead).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match serde_json::Value::deserialize(d)? {
            serde_json::Value::Number(n) => n.as_f64().map(AltitudeDto::All),
            serde_json::Value::Array(v) => v
                .iter()
                .map(serde_json::Value::as_f64)
                .collect::<Option<Vec<f64>>>()
                .map(AltitudeDto::PerUav),
            _ => None,
        }
        .ok_or_else(|| {
            serde::de::Error::custom(
                "altitude_m must be a number of metres, or an array of them, one per UAV",
            )
        })
    }
}

/// Default altitude of every UAV, m above its start.
pub const DEFAULT_ALTITUDE_M: f64 = 1000.0;
/// Highest altitude accepted, m.
pub const MAX_ALTITUDE_M: f64 = 20_000.0;
/// Lowest altitude accepted, m above the start: below it a mission would fly into
/// whatever stands on the ground (and `1e-300` is no altitude anyone means).
pub const MIN_ALTITUDE_M: f64 = 10.0;

/// A planning request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "scenario": "fighter-jammer",
    "situation": {
        "uavs": [{"x_km": 40.0, "y_km": 40.0}, {"x_km": 30.0, "y_km": 30.0}],
        "sams": [{"x_km": 80.0, "y_km": 80.0}]
    }
}))]
pub struct PlanRequest {
    /// Scenario name; may be omitted when `model` is given.
    #[schema(
        example = "fighter-jammer",
        pattern = "^(fighter-(jammer|decoy)|strike)(-fixed-wing)?$"
    )]
    pub scenario: Option<String>,
    /// Model name; default: the default model of the scenario.
    #[schema(example = "fighter-jammer")]
    pub model: Option<String>,
    /// Where the units start (a plan from t = 0). Give this or `state`.
    pub situation: Option<SituationDto>,
    /// A mission under way: the plan is the rest of it, from this state (re-planning).
    /// Give this or `situation`.
    pub state: Option<MissionStateDto>,
    /// Step cap (default the scenario's 1000; at most the server's limit).
    #[schema(example = 1000, minimum = 1)]
    #[serde(default, deserialize_with = "whole")]
    pub max_steps: Option<u32>,
    /// Safety buffer, km (0 to 10; default 0, the simulator's rule, which only forbids
    /// being inside a range): every fighter and jammer keeps at least this far outside
    /// the current range of each SAM that is ready to fire. A plan that comes closer
    /// fails with the reason `too_close`, so the default `auto` search looks for one
    /// that keeps it. For ground-station files flown by a real aircraft, 1 km or more.
    #[schema(example = 1.0, minimum = 0.0, maximum = 10.0)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance_km: Option<f64>,
    /// `true` (default): the policy mean. `false`: sample from the policy with `seed`.
    pub deterministic: Option<bool>,
    /// Seed of the sampled actions when `deterministic` is false (0 to 2⁶³ − 1).
    #[schema(minimum = 0, maximum = 9_223_372_036_854_775_807_i64)]
    #[serde(default, deserialize_with = "whole")]
    pub seed: Option<u64>,
    /// Where the map's (0, 0) corner is on the Earth. Needed for GeoJSON and the
    /// ground-station files unless a unit is given in degrees (then it defaults to the
    /// point 50√2 km south-west of the centre of those units, so that they sit around
    /// the map's centre). With an origin, the answer's decisions, trajectory, events
    /// and waypoints carry latitude and longitude too.
    pub origin: Option<GeoOriginDto>,
    /// The mission's start, RFC 3339 (e.g. `2026-12-14T09:30:00Z`): with it, every
    /// time in the answer is absolute too (`time`, UTC), and GeoJSON features carry
    /// RFC 3339 times.
    #[schema(example = "2026-12-14T09:30:00Z", format = DateTime)]
    pub start_time: Option<String>,
    /// Altitude of each UAV in the ground-station files and waypoints, m above its
    /// start: one number, or one per UAV (default 1000; at most 20 000).
    #[schema(example = json!([1000.0, 1200.0]))]
    pub altitude_m: Option<AltitudeDto>,
    /// Planning by search (default: `auto`, with the server's default budget).
    pub search: Option<SearchRequest>,
    /// Position uncertainty: with it, the answer estimates the plan's success
    /// probability when the true positions differ.
    pub uncertainty: Option<UncertaintyDto>,
    /// Parts of the answer to leave empty, for controllers that need less (the default
    /// answer is complete): `decisions`, `trajectory`, `events`, `waypoints`.
    #[schema(example = json!(["trajectory", "decisions"]))]
    pub omit: Option<Vec<AnswerPart>>,
}

/// A part of the plan's answer that a request may leave out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum AnswerPart {
    /// The per-step decision sequence.
    Decisions,
    /// The per-step positions of every UAV.
    Trajectory,
    /// The events.
    Events,
    /// The turn points.
    Waypoints,
}

/// When and how hard to search (see the README's "Planning by search").
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"mode": "best", "candidates": 64, "iterations": 8, "seed": 1}))]
pub struct SearchRequest {
    /// `none`: the policy's deterministic rollout. `auto` (default): that rollout, and a
    /// search only when it does not succeed. `best`: always search, for the shortest
    /// successful mission within the budget.
    pub mode: Option<SearchMode>,
    /// Candidates per iteration (default 64; at most the server's limit).
    #[schema(minimum = 1, example = 64)]
    #[serde(default, deserialize_with = "whole")]
    pub candidates: Option<u32>,
    /// Iterations at most (default 8; at most the server's limit).
    #[schema(minimum = 1, example = 8)]
    #[serde(default, deserialize_with = "whole")]
    pub iterations: Option<u32>,
    /// Seed of the candidates (0 to 2⁶³ − 1; default 0). The same request gives the
    /// same plan.
    #[schema(minimum = 0, maximum = 9_223_372_036_854_775_807_i64)]
    #[serde(default, deserialize_with = "whole")]
    pub seed: Option<u64>,
    /// Multiplies the policy's own action noise for the first candidates (default 3,
    /// at most 20).
    #[schema(example = 3.0, exclusive_minimum = 0.0, maximum = 20.0)]
    pub temperature: Option<f64>,
}

/// How uncertain the positions are.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"sam_pos_std_km": 2.0, "uav_pos_std_km": 0.5, "samples": 64}))]
pub struct UncertaintyDto {
    /// Standard deviation of every SAM's position, per axis, km (0 to 20).
    #[schema(minimum = 0.0, maximum = 20.0, example = 2.0)]
    pub sam_pos_std_km: f64,
    /// Standard deviation of every UAV's start, per axis, km (0 to 20).
    #[schema(minimum = 0.0, maximum = 20.0, example = 0.5)]
    pub uav_pos_std_km: f64,
    /// Monte-Carlo samples (default 64; at most the server's limit).
    #[schema(minimum = 1, example = 64)]
    #[serde(default, deserialize_with = "whole")]
    pub samples: Option<u32>,
    /// Seed of the samples (default 0).
    #[schema(minimum = 0, maximum = 9_223_372_036_854_775_807_i64)]
    #[serde(default, deserialize_with = "whole")]
    pub seed: Option<u64>,
}

impl PlanRequest {
    /// The request for `situation` of `scenario` with every option at its default: what
    /// `simulate` plans, so that its answer and its plan id are those of `POST /plan`.
    pub fn for_situation(scenario: &Scenario, situation: &Situation) -> PlanRequest {
        PlanRequest {
            scenario: Some(scenario.name.clone()),
            model: None,
            situation: Some(SituationDto::of(scenario, situation)),
            state: None,
            max_steps: None,
            clearance_km: None,
            deterministic: None,
            seed: None,
            origin: None,
            start_time: None,
            altitude_m: None,
            search: None,
            uncertainty: None,
            omit: None,
        }
    }
}

/// Latitude and longitude of the map's (0, 0) corner (WGS 84 degrees). The map's x
/// axis points east and y north from there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"lat_deg": 54.3, "lon_deg": 10.1}))]
pub struct GeoOriginDto {
    /// Latitude, degrees north, [-80, 80].
    #[schema(example = 54.3, minimum = -80.0, maximum = 80.0)]
    pub lat_deg: f64,
    /// Longitude, degrees east, [-180, 180].
    #[schema(example = 10.1, minimum = -180.0, maximum = 180.0)]
    pub lon_deg: f64,
}

impl From<GeoOrigin> for GeoOriginDto {
    fn from(o: GeoOrigin) -> Self {
        GeoOriginDto {
            lat_deg: o.lat_deg(),
            lon_deg: o.lon_deg(),
        }
    }
}
