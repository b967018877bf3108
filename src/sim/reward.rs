//! Rewards.
//!
//! * `paper` — eq. 13 (fighter–jammer) and eq. 22 (fighter–decoy) as printed, for
//!   reproduction: +1 on success, −1 on failure, otherwise the printed "continuous
//!   reward of the relative distance" in map-normalised coordinates
//!   (eq. 13: x_f + y_f + x_j + y_j − x_s − y_s − 0.1; eq. 22: x_f + y_f − x_d − y_d + 0.8).
//!   That term is positive in large parts of the map, so loitering there can be worth
//!   more than finishing; the tests record this rather than hide it.
//! * `shaped` (default) — +1 on success, −1 on failure, a step cost, and
//!   potential-based shaping F = Φ(s') − Φ(s) (Ng et al. 1999). Φ is minus the
//!   distance of each live UAV to its current ring around the nearest live SAM
//!   ([`shaping_ring`]), plus a bonus per phase of the tactic reached (SAM jammed;
//!   fighters staged; SAM reloading), so that advancing the tactic never lowers Φ.
//!   The shaping telescopes to Φ(s_T) − Φ(s₀) on every path, so it can never be worth
//!   more than |Φ| (< 2) in total; finishing is worth +1 on top and the step cost makes
//!   loitering strictly worse. Two choices, both measured on this environment: the
//!   undiscounted difference (not γΦ(s') − Φ(s)), because with Φ < 0 the discounted
//!   form pays (1 − γ)|Φ| per step for holding still, more than the step cost, and the
//!   trained decoy policy learned to crawl; and Φ is not reset at termination, so
//!   that failing far from the rings earns no bonus.

use serde::{Deserialize, Serialize};

use super::allocation::Allocation;
use super::events::Outcome;
use super::scenario::{Family, Scenario, UavRole};
use super::state::State;

/// Which reward function the environment pays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardKind {
    /// Eq. 13 / eq. 22 as printed.
    Paper,
    /// Terminal ±1 plus potential-based shaping and a step cost.
    Shaped,
}

/// Bonus added to Φ for each phase of the tactic reached (see [`potential`]).
pub const PHASE_BONUS: f64 = 0.15;
/// Cost paid every step under `shaped`.
pub const STEP_COST: f64 = 0.001;

fn ring_distance(d: f64, lo: f64, hi: f64) -> f64 {
    if d > hi {
        d - hi
    } else if d < lo {
        lo - d
    } else {
        0.0
    }
}

/// The engagement ring [lo, hi] (km from the SAM) that a UAV of `role` finally works
/// from (used to check that a start is winnable).
pub fn engagement_ring(
    scenario: &Scenario,
    role: UavRole,
    uav_range_km: f64,
    sam: usize,
) -> (f64, f64) {
    let spec = &scenario.sams[sam];
    match role {
        UavRole::Fighter if scenario.has_jammer() => (spec.jammed_range_km, uav_range_km),
        UavRole::Fighter => (0.0, uav_range_km),
        UavRole::Jammer => (spec.jammed_range_km, uav_range_km),
        UavRole::Decoy => (0.0, spec.range_km),
    }
}

/// Width of the staging ring just outside a SAM's range, km.
pub const STAGING_WIDTH_KM: f64 = 2.0;

/// Whether every live fighter is within its staging ring of SAM `sam` (or closer). In
/// the `strike` family: every live fighter whose nearest live SAM is `sam`, and there
/// is one (the others are some other SAM's).
pub fn fighters_staged(scenario: &Scenario, state: &State, sam: usize) -> bool {
    let s = &state.sams[sam];
    let limit = scenario.sams[sam].range_km + STAGING_WIDTH_KM + 0.5;
    if scenario.family == Family::Strike {
        let mut mine = state
            .live_units(scenario, UavRole::Fighter)
            .filter(|(u, _)| state.nearest_live_sam(u.pos).map(|n| n.0) == Some(sam))
            .peekable();
        return mine.peek().is_some() && mine.all(|(u, _)| (u.pos - s.pos).norm() <= limit);
    }
    state
        .uavs
        .iter()
        .zip(&scenario.uavs)
        .all(|(u, us)| us.role != UavRole::Fighter || !u.alive || (u.pos - s.pos).norm() <= limit)
}

/// The ring a UAV is drawn toward by the shaping potential in the current state: the
/// tactic of `sead-model.md` as geometry. A fighter stages just outside the SAM's
/// (unjammed) range until the SAM is jammed or reloading, then its attack ring; a
/// jammer the middle of its jam ring (2 km outside the jammed range to 4 km inside its
/// jam range), so that jamming holds while the fighter runs in; a decoy stages until every fighter is staged, then goes in.
/// Φ stays a function of the state, so the shaping stays potential-based.
pub fn shaping_ring(scenario: &Scenario, state: &State, uav: usize, sam: usize) -> (f64, f64) {
    let spec = &scenario.uavs[uav];
    let s = &state.sams[sam];
    let sam_spec = &scenario.sams[sam];
    let staging = (
        sam_spec.range_km + 0.5,
        sam_spec.range_km + STAGING_WIDTH_KM,
    );
    match spec.role {
        UavRole::Fighter if scenario.has_jammer() && !s.jammed => staging,
        UavRole::Fighter if !scenario.has_jammer() && s.cooldown == 0 => staging,
        UavRole::Decoy => {
            if fighters_staged(scenario, state, sam) {
                (0.0, sam_spec.range_km)
            } else {
                staging
            }
        }
        // Well inside the jam range, so that jamming does not flicker on and off
        // while the fighter runs in, and outside the jammed range.
        UavRole::Jammer => (sam_spec.jammed_range_km + 2.0, spec.range_km - 4.0),
        role => engagement_ring(scenario, role, spec.range_km, sam),
    }
}

/// Shaping potential Φ(s) = −Σ over live UAVs of their distance to their
/// [`shaping_ring`] around the nearest live SAM, divided by the map size, plus
/// [`PHASE_BONUS`] for every live SAM that is jammed or reloading and, in a scenario
/// with decoys, for every live SAM whose fighters are all staged. Zero once no SAM
/// lives.
pub fn potential(scenario: &Scenario, state: &State) -> f64 {
    potential_under(scenario, state, None)
}

/// [`potential`] under the episode's allocation (the `unit_target` layout's): in the
/// `strike` family each UAV's distance term is to its target's ring rather than its
/// nearest SAM's, so that the shaping pulls where the observation points.
pub fn potential_under(scenario: &Scenario, state: &State, alloc: Option<&Allocation>) -> f64 {
    if scenario.family == Family::Strike {
        return strike_potential(scenario, state, alloc);
    }
    let l = scenario.map_size_km;
    let mut phi = 0.0;
    let has_decoy = scenario.uavs.iter().any(|u| u.role == UavRole::Decoy);
    for (j, s) in state.sams.iter().enumerate() {
        if !s.alive {
            continue;
        }
        if s.jammed || s.cooldown > 0 {
            phi += PHASE_BONUS;
        }
        if has_decoy && fighters_staged(scenario, state, j) {
            phi += PHASE_BONUS;
        }
    }
    for (i, u) in state.uavs.iter().enumerate() {
        if !u.alive {
            continue;
        }
        let goal = match alloc.and_then(|a| a.target(scenario, state, i)) {
            Some(j) => Some((j, (state.sams[j].pos - u.pos).norm())),
            None => state.nearest_live_sam(u.pos),
        };
        if let Some((j, d)) = goal {
            let (lo, hi) = shaping_ring(scenario, state, i, j);
            phi -= ring_distance(d, lo, hi) / l;
        }
    }
    phi
}

/// Φ of the `strike` family: [`potential`]'s terms averaged (the distances over the
/// live UAVs, the phase bonuses over the SAMs) so that Φ stays within about ±1 whatever
/// the package's size, plus [`KILL_BONUS`] / SAMs for every destroyed SAM: striking a
/// SAM raises Φ more than the UAVs that turn to the next, farther one lower it.
pub fn strike_potential(scenario: &Scenario, state: &State, alloc: Option<&Allocation>) -> f64 {
    let l = scenario.map_size_km;
    let ns = state.sams.len().max(1) as f64;
    let has_decoy = scenario.uavs.iter().any(|u| u.role == UavRole::Decoy);
    let mut phi = 0.0;
    for (j, s) in state.sams.iter().enumerate() {
        if !s.alive {
            phi += KILL_BONUS / ns;
            continue;
        }
        if s.jammed || s.cooldown > 0 {
            phi += PHASE_BONUS / ns;
        }
        if has_decoy && fighters_staged(scenario, state, j) {
            phi += PHASE_BONUS / ns;
        }
    }
    let (mut dist, mut live) = (0.0, 0usize);
    for (i, u) in state.uavs.iter().enumerate() {
        if !u.alive {
            continue;
        }
        let goal = match alloc.and_then(|a| a.target(scenario, state, i)) {
            Some(j) => Some((j, (state.sams[j].pos - u.pos).norm())),
            None => state.nearest_live_sam(u.pos),
        };
        if let Some((j, d)) = goal {
            let (lo, hi) = shaping_ring(scenario, state, i, j);
            dist += ring_distance(d, lo, hi) / l;
            live += 1;
        }
    }
    phi - dist / live.max(1) as f64
}

/// What striking every SAM of a `strike` mission adds to Φ, in all.
pub const KILL_BONUS: f64 = 1.0;

/// The reward of one transition. `phi_old` / `phi_new` are the potentials before and
/// after.
pub fn step_reward(
    scenario: &Scenario,
    state: &State,
    outcome: Option<&Outcome>,
    phi_old: f64,
    phi_new: f64,
) -> f64 {
    let terminal = match outcome {
        Some(Outcome::Success) => Some(1.0),
        Some(Outcome::Failure { .. }) => Some(-1.0),
        _ => None,
    };
    match scenario.reward {
        RewardKind::Shaped => terminal.unwrap_or(0.0) + phi_new - phi_old - STEP_COST,
        RewardKind::Paper => terminal.unwrap_or_else(|| paper_shaping(scenario, state)),
    }
}

/// The printed non-terminal term of eq. 13 (a jammer present) or eq. 22 (otherwise),
/// on the first fighter, the first partner UAV and the first SAM.
pub fn paper_shaping(scenario: &Scenario, state: &State) -> f64 {
    let l = scenario.map_size_km;
    let find = |role: UavRole| scenario.uavs.iter().position(|u| u.role == role);
    let p = |i: Option<usize>| i.map(|i| state.uavs[i].pos / l).unwrap_or_default();
    let f = p(find(UavRole::Fighter));
    let s = state.sams[0].pos / l;
    if scenario.has_jammer() {
        let j = p(find(UavRole::Jammer));
        f.x + f.y + j.x + j.y - s.x - s.y - 0.1
    } else {
        let d = p(find(UavRole::Decoy));
        f.x + f.y - d.x - d.y + 0.8
    }
}
