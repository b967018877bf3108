//! The `unit` observation layout (v1): one row per UAV, the same features for every
//! UAV of every package, so that one network — applied row by row, the rows a dynamic
//! batch axis — flies a package of any size, and permuting the units permutes the rows
//! and nothing else.
//!
//! A row sees the world from its UAV, in the frame of the bearing to its nearest live
//! SAM (the `sam_relative` action frame's: nothing in a row changes when the whole
//! situation turns, up to the map's edges, which it sees). Distances are in units of
//! [`UNIT_SCALE_KM`], not of the map's side, so that a 30 km ring means the same on a
//! 200 and a 300 km map. Entities are tokens sorted nearest first, each with a
//! `present` flag (a mask: absent tokens are all zero):
//!
//! * the UAV itself (14): role (fighter, jammer, decoy), alive, its range, the edge
//!   distance along four rays (toward its nearest SAM, away, left, right), the heading
//!   it flies relative to that bearing (cos, sin), its speed/max speed, the edge
//!   distance straight ahead, weapons left (1 for unlimited, /4 otherwise);
//! * the [`SAM_TOKENS`] nearest live SAMs (11 each): present, distance, distance
//!   outside its current range, bearing (cos, sin), jammed, cooldown/re-engagement,
//!   range, jammed range, how far the nearest live fighter other than this UAV is
//!   outside that fighter's attack range of it, how far the nearest live jammer is
//!   outside its jam range of it;
//! * the [`UAV_TOKENS`] nearest other live UAVs (8 each): present, role, distance,
//!   bearing (cos, sin), its distance to this UAV's nearest SAM;
//! * the package (4): live SAMs/10, live fighters/10, step/step cap, 1.
//!
//! A lost UAV's row is zero but for its role (its actions are ignored).
//!
//! `unit_target` v1 is the same row under an [`Allocation`]: the frame, the first SAM
//! token and every `dist_to_my_sam` are about the row's target (its pair's current
//! SAM) rather than its nearest SAM, the units of its pair come first among the UAV
//! tokens, and `package_bias` is 1 when the row has a target, 0 when it has none (a
//! fighter out of weapons). Same length and names: a `unit` network fine-tunes on it.

use nalgebra::Vector2;

use super::allocation::Allocation;
use super::scenario::{Scenario, UavRole};
use super::state::State;

/// Distance unit of the layout, km.
pub const UNIT_SCALE_KM: f64 = 100.0;
/// Nearest live SAMs each row sees.
pub const SAM_TOKENS: usize = 4;
/// Nearest other live UAVs each row sees.
pub const UAV_TOKENS: usize = 5;
const SELF_FEATURES: usize = 14;
const SAM_FEATURES: usize = 11;
const UAV_FEATURES: usize = 8;
const PACKAGE_FEATURES: usize = 4;
/// Length of one row.
pub const UNIT_ROW: usize =
    SELF_FEATURES + SAM_TOKENS * SAM_FEATURES + UAV_TOKENS * UAV_FEATURES + PACKAGE_FEATURES;

/// The names of one row's features, in order.
pub fn row_names() -> Vec<String> {
    let mut names: Vec<String> = [
        "fighter",
        "jammer",
        "decoy",
        "alive",
        "range",
        "edge_ahead",
        "edge_behind",
        "edge_left",
        "edge_right",
        "cos_heading_to_sam",
        "sin_heading_to_sam",
        "speed",
        "edge_on_heading",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    names.push("weapons".into());
    for k in 0..SAM_TOKENS {
        for f in [
            "present",
            "dist",
            "outside_range",
            "cos",
            "sin",
            "jammed",
            "cooldown",
            "range",
            "jammed_range",
            "fighter_outside",
            "jammer_outside",
        ] {
            names.push(format!("sam{k}_{f}"));
        }
    }
    for k in 0..UAV_TOKENS {
        for f in [
            "present",
            "fighter",
            "jammer",
            "decoy",
            "dist",
            "cos",
            "sin",
            "dist_to_my_sam",
        ] {
            names.push(format!("uav{k}_{f}"));
        }
    }
    for f in ["live_sams", "live_fighters", "time", "bias"] {
        names.push(format!("package_{f}"));
    }
    names
}

/// Writes every UAV's row of `state` into `out` (`uavs × UNIT_ROW`). With an
/// allocation (the `unit_target` layout), a row's frame, first SAM token and
/// `dist_to_my_sam` are its pair's current target's instead of its nearest SAM's, its
/// pair's other units come first among the UAV tokens, and `package_bias` says whether
/// it has a target (1) or not (0); without one, the `unit` layout.
pub fn write(scenario: &Scenario, state: &State, alloc: Option<&Allocation>, out: &mut [f32]) {
    debug_assert_eq!(out.len(), scenario.uavs.len() * UNIT_ROW);
    out.iter_mut().for_each(|v| *v = 0.0);
    let pairs: Option<Vec<(Option<usize>, Option<usize>)>> = alloc.map(|a| {
        (0..scenario.uavs.len())
            .map(|i| (a.target(scenario, state, i), a.leader(scenario, state, i)))
            .collect()
    });
    for (i, row) in out.chunks_exact_mut(UNIT_ROW).enumerate() {
        write_row(scenario, state, pairs.as_deref(), i, row);
    }
}

fn one_hot(role: UavRole) -> [f64; 3] {
    match role {
        UavRole::Fighter => [1.0, 0.0, 0.0],
        UavRole::Jammer => [0.0, 1.0, 0.0],
        UavRole::Decoy => [0.0, 0.0, 1.0],
    }
}

/// Cosine and sine of the angle from `frame` to `v` (both directions; `v` any length).
fn bearing(frame: Vector2<f64>, v: Vector2<f64>) -> (f64, f64) {
    let a = frame.perp(&v).atan2(frame.dot(&v));
    (a.cos(), a.sin())
}

/// How far the nearest live UAV of `role` other than `me` is outside its own range of
/// `sam_pos`, /scale (1 when there is none: far away).
fn nearest_outside(
    scenario: &Scenario,
    state: &State,
    me: usize,
    role: UavRole,
    sam_pos: Vector2<f64>,
) -> f64 {
    state
        .uavs
        .iter()
        .zip(&scenario.uavs)
        .enumerate()
        .filter(|(k, (u, s))| *k != me && u.alive && s.role == role)
        .map(|(_, (u, s))| ((u.pos - sam_pos).norm() - s.range_km) / UNIT_SCALE_KM)
        .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.min(d))))
        .unwrap_or(1.0)
}

/// Row `i`; `pairs` holds every UAV's target and leader under an allocation. Long because it is the layout's feature list in order, line for line with
/// [`row_names`].
fn write_row(
    scenario: &Scenario,
    state: &State,
    pairs: Option<&[(Option<usize>, Option<usize>)]>,
    i: usize,
    row: &mut [f32],
) {
    let (u, spec) = (&state.uavs[i], &scenario.uavs[i]);
    let s = UNIT_SCALE_KM;
    let l = scenario.map_size_km;
    let mut k = 0;
    let mut put = |v: f64| {
        row[k] = v as f32;
        k += 1;
    };
    for v in one_hot(spec.role) {
        put(v);
    }
    if !u.alive {
        return;
    }
    let (target, leader) = pairs.map_or((None, None), |p| p[i]);
    let nearest = match target {
        Some(j) => Some((j, (state.sams[j].pos - u.pos).norm())),
        None => state.nearest_live_sam(u.pos),
    };
    let dir = match nearest {
        Some((j, d)) if d > 1e-9 => (state.sams[j].pos - u.pos) / d,
        _ => Vector2::new(1.0, 0.0),
    };
    put(1.0);
    put(spec.range_km / s);
    let left = Vector2::new(-dir.y, dir.x);
    for ray in [dir, -dir, left, -left] {
        put(edge(u.pos, ray, l));
    }
    let c = u.last_command;
    let (hc, hs) = bearing(dir, c.direction());
    put(hc);
    put(hs);
    put(c.speed_mps / spec.max_speed_mps);
    put(edge(u.pos, c.direction(), l));
    put(u.weapons.map_or(1.0, |w| w as f64 / 4.0));
    // The target first, then the nearest live SAMs, nearest first (ties: lower index).
    let mut sams: Vec<(f64, usize)> = state
        .sams
        .iter()
        .enumerate()
        .filter(|(_, x)| x.alive)
        .map(|(j, x)| ((x.pos - u.pos).norm(), j))
        .collect();
    sams.sort_by(|a, b| {
        (Some(b.1) == target)
            .cmp(&(Some(a.1) == target))
            .then(a.0.total_cmp(&b.0))
            .then(a.1.cmp(&b.1))
    });
    for t in 0..SAM_TOKENS {
        let Some(&(d, j)) = sams.get(t) else {
            (0..SAM_FEATURES).for_each(|_| put(0.0));
            continue;
        };
        let (x, xs) = (&state.sams[j], &scenario.sams[j]);
        let re = scenario.reengage_steps_of(j).max(1) as f64;
        let (bc, bs) = bearing(dir, x.pos - u.pos);
        put(1.0);
        put(d / s);
        put((d - x.current_range(xs)) / s);
        put(bc);
        put(bs);
        put(if x.jammed { 1.0 } else { 0.0 });
        put(x.cooldown as f64 / re);
        put(xs.range_km / s);
        put(xs.jammed_range_km / s);
        put(nearest_outside(scenario, state, i, UavRole::Fighter, x.pos));
        put(nearest_outside(scenario, state, i, UavRole::Jammer, x.pos));
    }
    // The pair's other units first, then the nearest other live UAVs, nearest first
    // (ties: lower index).
    let mut others: Vec<(f64, usize)> = state
        .uavs
        .iter()
        .enumerate()
        .filter(|(k, o)| *k != i && o.alive)
        .map(|(k, o)| ((o.pos - u.pos).norm(), k))
        .collect();
    let partner = |k: usize| leader.is_some() && pairs.is_some_and(|p| p[k].1 == leader);
    others.sort_by(|a, b| {
        partner(b.1)
            .cmp(&partner(a.1))
            .then(a.0.total_cmp(&b.0))
            .then(a.1.cmp(&b.1))
    });
    let my_sam = nearest.map(|(j, _)| state.sams[j].pos);
    for t in 0..UAV_TOKENS {
        let Some(&(d, o)) = others.get(t) else {
            (0..UAV_FEATURES).for_each(|_| put(0.0));
            continue;
        };
        let other = &state.uavs[o];
        put(1.0);
        for v in one_hot(scenario.uavs[o].role) {
            put(v);
        }
        put(d / s);
        let (bc, bs) = bearing(dir, other.pos - u.pos);
        put(bc);
        put(bs);
        put(my_sam.map_or(1.0, |p| (other.pos - p).norm() / s));
    }
    let live = |r: UavRole| {
        state
            .uavs
            .iter()
            .zip(&scenario.uavs)
            .filter(|(u, s)| u.alive && s.role == r)
            .count() as f64
    };
    put(sams.len() as f64 / 10.0);
    put(live(UavRole::Fighter) / 10.0);
    put(state.step as f64 / scenario.max_steps.max(1) as f64);
    put(if pairs.is_none() || target.is_some() {
        1.0
    } else {
        0.0
    });
}

/// How far from `p` along the unit vector `dir` the square map [0, l]² ends, /scale,
/// capped at 1 (a hundred km is far enough to hold any heading a while).
fn edge(p: Vector2<f64>, dir: Vector2<f64>, l: f64) -> f64 {
    (super::observation::edge_distance(p, dir, l) / UNIT_SCALE_KM).min(1.0)
}
