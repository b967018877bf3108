//! The answer's `package` block (the `strike` family): the package as planned — each
//! unit's role, name and figures, each SAM's — and its strikes, the allocation as
//! flown.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::sim::{Scenario, UavRole};

/// A `strike` plan's package, as planned: what each unit and SAM was (defaults and
/// overrides resolved), and which fighter struck which SAM when.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PackageDto {
    /// The map's side, km.
    pub map_size_km: f64,
    /// Every UAV, in the request's order.
    pub uavs: Vec<PackageUavDto>,
    /// Every SAM, in the request's order.
    pub sams: Vec<PackageSamDto>,
    /// The SAMs struck, in the order they fell: the allocation as flown.
    pub strikes: Vec<StrikeDto>,
}

/// One UAV of a planned package.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PackageUavDto {
    /// Its index (the `uav` of decisions, tracks, events and waypoints).
    pub uav: usize,
    /// `fighter`, `jammer` or `decoy`.
    #[schema(value_type = String)]
    pub role: UavRole,
    /// Its name in captions and pictures (`fighter 0`).
    pub name: String,
    /// Attack or jam range, km (0 for a decoy).
    pub range_km: f64,
    /// Top speed, m/s.
    pub max_speed_mps: f64,
    /// Weapons carried at the start (absent: unlimited).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weapons: Option<u32>,
}

/// One SAM of a planned package.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PackageSamDto {
    /// Its index (the `sam` of events).
    pub sam: usize,
    /// Range, km.
    pub range_km: f64,
    /// Range while jammed, km.
    pub jammed_range_km: f64,
    /// Re-engagement time, s.
    pub reengage_s: f64,
}

/// A SAM struck.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct StrikeDto {
    /// Which SAM.
    pub sam: usize,
    /// Which fighter.
    pub uav: usize,
    /// The plan step it fell at.
    pub step: u32,
    /// Mission time it fell at, s.
    pub t_s: f64,
}

impl PackageDto {
    /// The package of `scenario` and the strikes of `plan`.
    pub fn new(scenario: &Scenario, plan: &crate::planner::Plan) -> PackageDto {
        PackageDto {
            map_size_km: scenario.map_size_km,
            uavs: (scenario.uavs.iter().enumerate())
                .map(|(i, u)| PackageUavDto {
                    uav: i,
                    role: u.role,
                    name: scenario.unit_name(i),
                    range_km: u.range_km,
                    max_speed_mps: u.max_speed_mps,
                    weapons: u.weapons,
                })
                .collect(),
            sams: (scenario.sams.iter().enumerate())
                .map(|(j, s)| PackageSamDto {
                    sam: j,
                    range_km: s.range_km,
                    jammed_range_km: s.jammed_range_km,
                    reengage_s: scenario.reengage_steps_of(j) as f64 * scenario.dt_s,
                })
                .collect(),
            strikes: crate::planner::geometry::strikes(plan)
                .into_iter()
                .map(|k| StrikeDto {
                    sam: k.sam,
                    uav: k.uav,
                    step: k.step,
                    t_s: k.time_s,
                })
                .collect(),
        }
    }
}
