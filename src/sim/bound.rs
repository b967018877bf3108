//! How fast a mission can be: the physical lower bound of `sead-model.md` on the steps
//! to success. Units fly at most 1 km per step, so straight lines at full speed bound
//! the time from below (d is a unit's distance to the SAM, km):
//! * fighter-jammer: the fighter closes to its attack range, and may not be inside the
//!   SAM's unjammed range before jamming starts, which needs the jammer within its jam
//!   range: with t_jam = max(0, d_jammer − jam range) (0 once jammed), the bound is
//!   max(d_f − attack, t_jam + min(unjammed − attack, d_f − attack));
//! * fighter-decoy: the SAM must fire at the decoy before the fighter is inside its
//!   range, and the fighter strikes from its attack range: max(d_f − attack,
//!   d_decoy − SAM range), or d_f − attack once the SAM has fired.
//!
//! * the `strike` family (sead-model.md): for each live SAM s (range R, jammed J),
//!   support can start at t_s = min(min over jammers max(0, d_js − jam range), min over
//!   decoys max(0, d_ds − R)) (0 while it is jammed or reloading); a fighter f with
//!   attack range a needs b_fs = d_fs − a when d_fs − R ≥ t_s (or R ≤ a), else
//!   t_s + (R − a) (from a state mid-mission, max(d_fs − a, t_s + min(R − a,
//!   d_fs − a)), as the paper's fighter-jammer bound); the bound is the max over SAMs of the min over fighters of b_fs
//!   (valid, not tight: it ignores that one fighter may have to strike several SAMs in
//!   turn).
//!
//! Evaluation reports plans beside it; the search uses it (from a rollout's last state)
//! to rank candidates that have not finished yet.

use super::scenario::{Family, Scenario, UavRole};
use super::state::State;

/// Steps each UAV covers at most per step, km: the fastest unit's.
fn km_per_step(scenario: &Scenario) -> f64 {
    scenario
        .uavs
        .iter()
        .map(|u| u.max_speed_mps * scenario.dt_s / 1000.0)
        .fold(0.0, f64::max)
        .max(1e-9)
}

/// A lower bound on the steps still needed to succeed from `state` (0 once every SAM
/// is destroyed; `f64::INFINITY` without a live fighter). Against the nearest live SAM
/// of each fighter; exact for the built-in one-SAM scenarios.
pub fn remaining_steps(scenario: &Scenario, state: &State) -> f64 {
    if scenario.family == Family::Strike {
        return strike_steps(scenario, state);
    }
    let v = km_per_step(scenario);
    let mut best = f64::INFINITY;
    for (f, spec) in state.uavs.iter().zip(&scenario.uavs) {
        if !f.alive || spec.role != UavRole::Fighter {
            continue;
        }
        let Some((j, d_f)) = state.nearest_live_sam(f.pos) else {
            return 0.0;
        };
        let sam = &state.sams[j];
        let sspec = &scenario.sams[j];
        let to_attack = (d_f - spec.range_km).max(0.0) / v;
        let dist_of = |role: UavRole| {
            state
                .live_units(scenario, role)
                .map(|(u, s)| ((u.pos - sam.pos).norm(), s.range_km))
                .min_by(|a, b| a.0.total_cmp(&b.0))
        };
        let bound = if scenario.has_jammer() && sspec.jammed_range_km < sspec.range_km {
            let t_jam = match (sam.jammed, dist_of(UavRole::Jammer)) {
                (true, _) => 0.0,
                (false, Some((d_j, jam))) => (d_j - jam).max(0.0) / v,
                (false, None) => f64::INFINITY,
            };
            let last_leg = ((sspec.range_km - spec.range_km).max(0.0) / v).min(to_attack);
            to_attack.max(t_jam + last_leg)
        } else if scenario.uavs.iter().any(|u| u.role == UavRole::Decoy) {
            match dist_of(UavRole::Decoy) {
                Some((d_d, _)) if sam.cooldown == 0 => {
                    to_attack.max((d_d - sspec.range_km).max(0.0) / v)
                }
                _ => to_attack,
            }
        } else {
            to_attack
        };
        best = best.min(bound);
    }
    if state.sams.iter().all(|s| !s.alive) {
        return 0.0;
    }
    best
}

/// The `strike` family's bound (module docs), steps; `f64::INFINITY` when a live SAM
/// has no fighter with a weapon that could ever strike it.
fn strike_steps(scenario: &Scenario, state: &State) -> f64 {
    let v = km_per_step(scenario);
    let mut worst: f64 = 0.0;
    for (s, sspec) in state
        .sams
        .iter()
        .zip(&scenario.sams)
        .filter(|(s, _)| s.alive)
    {
        let r = sspec.range_km;
        let support = |role: UavRole, reach: &dyn Fn(f64) -> f64| {
            state
                .live_units(scenario, role)
                .map(|(u, spec)| ((u.pos - s.pos).norm() - reach(spec.range_km)).max(0.0))
                .fold(f64::INFINITY, f64::min)
        };
        let t_s = if s.jammed || s.cooldown > 0 {
            0.0
        } else {
            support(UavRole::Jammer, &|jam| jam).min(support(UavRole::Decoy, &|_| r))
        };
        let best = state
            .live_units(scenario, UavRole::Fighter)
            .filter(|(u, _)| u.weapons != Some(0))
            .map(|(u, spec)| {
                let (d, a) = ((u.pos - s.pos).norm(), spec.range_km);
                let to_attack = (d - a).max(0.0);
                if d - r >= t_s || r <= a {
                    to_attack
                } else {
                    // Mid-mission a fighter may already be inside the ring: then only
                    // its own last leg waits for the support.
                    to_attack.max(t_s + (r - a).min(to_attack))
                }
            })
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(best);
    }
    worst / v
}

/// Steps a fighter waits, at the least, beyond flying straight to its attack range:
/// [`remaining_steps`] less the nearest fighter's direct flight (0 when nothing makes
/// it wait; `f64::INFINITY` without a live fighter). A start with more than
/// [`HOLD_START_STEPS`] is a *hold start*: the jammer or the decoy must get there first.
pub fn hold_steps(scenario: &Scenario, state: &State) -> f64 {
    let v = km_per_step(scenario);
    let direct = state
        .uavs
        .iter()
        .zip(&scenario.uavs)
        .filter(|(f, spec)| f.alive && spec.role == UavRole::Fighter)
        .filter_map(|(f, spec)| {
            let (_, d) = state.nearest_live_sam(f.pos)?;
            Some((d - spec.range_km).max(0.0) / v)
        })
        .fold(f64::INFINITY, f64::min);
    let total = remaining_steps(scenario, state);
    if total.is_infinite() {
        return total;
    }
    (total - direct.min(total)).max(0.0)
}

/// The wait beyond which a start counts as a hold start, steps.
pub const HOLD_START_STEPS: f64 = 20.0;
