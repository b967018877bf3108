//! A strike package's make-up ([`Package`]: how many fighters, jammers and decoys against
//! how many SAMs), the `strike` family's limits on it and its defaults
//! (`sead-model.md`, "Several UAVs against several SAMs").

use serde::{Deserialize, Serialize};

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
