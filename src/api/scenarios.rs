//! `GET /scenarios`: the scenarios served, with their units, ranges and nominal starts
//! (what a front end needs to set up a situation).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::plan::PositionKm;
use crate::sim::package::PackageLimits;
use crate::sim::{Family, Scenario};

/// A UAV of a scenario, as `GET /scenarios` describes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct UavInfo {
    /// `fighter`, `jammer` or `decoy`.
    pub role: String,
    /// Maximum speed, m/s.
    pub max_speed_mps: f64,
    /// Attack range (fighter) or jam range (jammer), km; 0 for a decoy.
    pub range_km: f64,
    /// Nominal start.
    pub nominal_start: PositionKm,
}

/// A SAM site of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SamInfo {
    /// Engagement range, km.
    pub range_km: f64,
    /// Engagement range while jammed, km (equal to `range_km` where jamming has no effect).
    pub jammed_range_km: f64,
    /// Nominal position.
    pub nominal_pos: PositionKm,
}

/// Fixed-wing flight limits of a scenario (see the README's "Flight limits").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FlightLimitsInfo {
    /// Steepest bank of a coordinated turn, degrees: the turn rate at speed v is at most
    /// g·tan(bank)/v.
    pub max_bank_deg: f64,
    /// Slowest speed (the stall speed with a margin), m/s.
    pub min_speed_mps: f64,
    /// Largest change of speed, m/s².
    pub max_accel_mps2: f64,
    /// Speed at the start of a plan from t = 0 (heading toward the nearest SAM), m/s.
    pub start_speed_mps: f64,
}

/// A scenario the service plans, with the units a situation must place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "name": "fighter-jammer", "model": "fighter-jammer", "family": "paper", "map_size_km": 100.0, "dt_s": 4.0, "max_steps": 1000, "reengage_s": 40.0,
    "uavs": [{"role": "fighter", "max_speed_mps": 250.0, "range_km": 30.0, "nominal_start": {"x_km": 40.0, "y_km": 40.0}},
             {"role": "jammer", "max_speed_mps": 250.0, "range_km": 50.0, "nominal_start": {"x_km": 30.0, "y_km": 30.0}}],
    "sams": [{"range_km": 40.0, "jammed_range_km": 25.0, "nominal_pos": {"x_km": 80.0, "y_km": 80.0}}]
}))]
pub struct ScenarioInfo {
    /// Scenario name.
    pub name: String,
    /// Its default model.
    pub model: String,
    /// Side of the square map, km.
    pub map_size_km: f64,
    /// Seconds per decision step.
    pub dt_s: f64,
    /// Default step cap.
    pub max_steps: u32,
    /// How long a SAM is busy after firing, s (the range of a state's `cooldown_s`).
    pub reengage_s: f64,
    /// The flight limits; absent for the paper's unlimited kinematics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flight: Option<FlightLimitsInfo>,
    /// UAVs, in the order `situation.uavs` takes them.
    pub uavs: Vec<UavInfo>,
    /// SAM sites, in the order `situation.sams` takes them (in the `strike` family,
    /// a nominal package: a request lists its own).
    pub sams: Vec<SamInfo>,
    /// `paper` (fixed units: one fighter, one partner, one SAM) or `strike` (a package
    /// the request lists, each unit with its `role`).
    pub family: String,
    /// In the `strike` family: the largest package planned, and the map sides a
    /// request may ask for. A request past a limit is refused with a 422 that names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<PackageLimitsInfo>,
}

/// The `strike` family's limits on a request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PackageLimitsInfo {
    /// Fighters, 1 to this many.
    pub fighters: usize,
    /// Jammers, 0 to this many.
    pub jammers: usize,
    /// Decoys, 0 to this many.
    pub decoys: usize,
    /// SAMs, 1 to this many.
    pub sams: usize,
    /// Smallest `map_size_km`.
    pub min_map_size_km: f64,
    /// Largest `map_size_km`.
    pub max_map_size_km: f64,
    /// Most weapons a fighter may carry.
    pub max_weapons: u32,
}

/// `GET /scenarios`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"scenarios": [{
    "name": "fighter-decoy-fixed-wing", "model": "fighter-decoy-fixed-wing", "family": "paper", "map_size_km": 100.0, "dt_s": 4.0, "max_steps": 1000, "reengage_s": 40.0,
    "flight": {"max_bank_deg": 60.0, "min_speed_mps": 80.0, "max_accel_mps2": 5.0, "start_speed_mps": 150.0},
    "uavs": [{"role": "fighter", "max_speed_mps": 250.0, "range_km": 20.0, "nominal_start": {"x_km": 40.0, "y_km": 40.0}},
             {"role": "decoy", "max_speed_mps": 250.0, "range_km": 0.0, "nominal_start": {"x_km": 30.0, "y_km": 30.0}}],
    "sams": [{"range_km": 20.0, "jammed_range_km": 20.0, "nominal_pos": {"x_km": 80.0, "y_km": 80.0}}]
}]}))]
pub struct ScenarioList {
    /// The scenarios served.
    pub scenarios: Vec<ScenarioInfo>,
}

impl ScenarioInfo {
    /// Describes a scenario served by `model`, with the package `limits` it plans.
    pub fn new(s: &Scenario, model: &str, limits: &PackageLimits) -> ScenarioInfo {
        use super::plan::mission_scenario::{MAX_MAP_KM, MAX_WEAPONS, MIN_MAP_KM};
        ScenarioInfo {
            family: s.family.as_str().to_string(),
            limits: (s.family == Family::Strike).then_some(PackageLimitsInfo {
                fighters: limits.fighters,
                jammers: limits.jammers,
                decoys: limits.decoys,
                sams: limits.sams,
                min_map_size_km: MIN_MAP_KM,
                max_map_size_km: MAX_MAP_KM,
                max_weapons: MAX_WEAPONS,
            }),
            name: s.name.clone(),
            model: model.to_string(),
            map_size_km: s.map_size_km,
            dt_s: s.dt_s,
            max_steps: s.max_steps,
            reengage_s: s.reengage_steps as f64 * s.dt_s,
            flight: s.flight.map(|f| FlightLimitsInfo {
                max_bank_deg: f.max_bank_deg,
                min_speed_mps: f.min_speed_mps,
                max_accel_mps2: f.max_accel_mps2,
                start_speed_mps: f.start_speed_mps,
            }),
            uavs: s
                .uavs
                .iter()
                .map(|u| UavInfo {
                    role: u.role.as_str().to_string(),
                    max_speed_mps: u.max_speed_mps,
                    range_km: u.range_km,
                    nominal_start: u.nominal_start.into(),
                })
                .collect(),
            sams: s
                .sams
                .iter()
                .map(|m| SamInfo {
                    range_km: m.range_km,
                    jammed_range_km: m.jammed_range_km,
                    nominal_pos: m.nominal_pos.into(),
                })
                .collect(),
        }
    }
}
