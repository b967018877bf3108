//! A strike package's make-up ([`Package`]: how many fighters, jammers and decoys against
//! how many SAMs), the `strike` family's limits on it and its defaults
//! (`sead-model.md`, "Several UAVs against several SAMs").

use serde::{Deserialize, Serialize};

use super::action::ActionFrame;
use super::observation::ObsLayout;
use super::scenario::{Family, SamSpec, Scenario, UavRole, UavSpec, DEFAULT_MAX_SPEED_MPS};

/// How many units of each kind a `strike` scenario may have: the engine's limits; a
/// server may set lower ones. `sead-model.md` lists 1–8 fighters and 1–8 SAMs; issue
/// 26's largest set (22v10: 10 fighters, 4 jammers, 8 decoys against 10 SAMs) needs
/// ten of each, so the engine takes up to ten.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct PackageLimits {
    /// Fighters, at least one.
    pub fighters: usize,
    /// Jammers.
    pub jammers: usize,
    /// Decoys.
    pub decoys: usize,
    /// SAM sites, at least one.
    pub sams: usize,
}

/// The `strike` family's supported sizes.
pub const STRIKE_LIMITS: PackageLimits = PackageLimits {
    fighters: 10,
    jammers: 4,
    decoys: 8,
    sams: 10,
};

/// A package's make-up: how many fighters, jammers and decoys against how many SAMs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Package {
    /// Fighters.
    pub fighters: usize,
    /// Jammers.
    pub jammers: usize,
    /// Decoys.
    pub decoys: usize,
    /// SAM sites.
    pub sams: usize,
}

impl Package {
    /// The built-in `strike` package: 2 fighters, 1 jammer and 1 decoy against 2 SAMs
    /// (the first set, "4v2").
    pub const DEFAULT: Package = Package {
        fighters: 2,
        jammers: 1,
        decoys: 1,
        sams: 2,
    };

    /// UAVs in the package.
    pub fn uavs(&self) -> usize {
        self.fighters + self.jammers + self.decoys
    }

    /// The package's name in the `NvM` form (UAVs v SAMs), e.g. `4v2`.
    pub fn label(&self) -> String {
        format!("{}v{}", self.uavs(), self.sams)
    }
}

/// The `strike` family's defaults (sead-model.md): map side, km.
pub const STRIKE_MAP_KM: f64 = 200.0;
/// Fighter attack range, km.
pub const STRIKE_ATTACK_KM: f64 = 30.0;
/// Jammer jam range, km.
pub const STRIKE_JAM_KM: f64 = 50.0;
/// SAM range, km.
pub const STRIKE_SAM_KM: f64 = 40.0;
/// SAM range while jammed, km.
pub const STRIKE_SAM_JAMMED_KM: f64 = 25.0;
/// How far outside every SAM's unjammed range a random start keeps each UAV, km.
pub const STRIKE_START_MARGIN_KM: f64 = 10.0;
/// Least distance between two SAMs of a random start, km (2 × 25 km).
pub const STRIKE_SAM_SPACING_KM: f64 = 50.0;
/// Step cap of the family: a package strikes several SAMs on a larger map.
pub const STRIKE_MAX_STEPS: u32 = 2000;

impl Scenario {
    /// A `strike` package with the family's defaults (sead-model.md): fighters
    /// (attack 30 km), jammers (jam 50 km) and decoys at 250 m/s against SAMs of 40 km
    /// (25 km jammed, 40 s re-engagement) on a map of side `map_km` (the family's
    /// default: [`STRIKE_MAP_KM`]). Nominal starts: the UAVs spread north–south in the
    /// west third (fighters at 20 % of the side, decoys at 17.5 %, jammers at 15 %), the
    /// SAMs in the east half, in two columns once there are more than four (at least
    /// 50 km apart up to eight SAMs on the default map; nine or ten share columns at
    /// 40 km).
    pub fn strike(p: Package, map_km: f64) -> Scenario {
        let l = map_km;
        let spread = |k: usize, n: usize| l * (k as f64 + 1.0) / (n as f64 + 1.0);
        let uav = |role, range_km, x: f64, k, n| UavSpec {
            role,
            max_speed_mps: DEFAULT_MAX_SPEED_MPS,
            range_km,
            nominal_start: [x * l, spread(k, n)],
            weapons: None,
        };
        let mut uavs = Vec::with_capacity(p.uavs());
        uavs.extend(
            (0..p.fighters).map(|k| uav(UavRole::Fighter, STRIKE_ATTACK_KM, 0.2, k, p.fighters)),
        );
        uavs.extend(
            (0..p.jammers).map(|k| uav(UavRole::Jammer, STRIKE_JAM_KM, 0.15, k, p.jammers)),
        );
        uavs.extend((0..p.decoys).map(|k| uav(UavRole::Decoy, 0.0, 0.175, k, p.decoys)));
        // One column at 70 % of the side, or two (57.5 % and 87.5 %) once there are more
        // than four; rows evenly spread, so up to ten keep the random starts' spacing.
        let columns = if p.sams > 4 { 2 } else { 1 };
        let sams = (0..p.sams)
            .map(|j| {
                let (c, k) = (j % columns, j / columns);
                let x = if columns == 1 { 0.7 } else { [0.575, 0.875][c] };
                let n = (p.sams + columns - 1 - c) / columns; // SAMs in column c
                SamSpec {
                    range_km: STRIKE_SAM_KM,
                    jammed_range_km: STRIKE_SAM_JAMMED_KM,
                    nominal_pos: [x * l, l * (k as f64 + 0.5) / n as f64],
                    reengage_steps: None,
                }
            })
            .collect();
        let mut sc = Scenario::base("strike", uavs, sams);
        sc.family = Family::Strike;
        sc.map_size_km = l;
        sc.max_steps = STRIKE_MAX_STEPS;
        sc.start_margin_km = STRIKE_START_MARGIN_KM;
        sc.observation = ObsLayout::Unit;
        sc.action_frame = ActionFrame::SamRelative;
        sc
    }

    /// The package's make-up.
    pub fn package(&self) -> Package {
        let n = |r| self.uavs.iter().filter(|u| u.role == r).count();
        Package {
            fighters: n(UavRole::Fighter),
            jammers: n(UavRole::Jammer),
            decoys: n(UavRole::Decoy),
            sams: self.sams.len(),
        }
    }
}
