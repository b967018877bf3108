//! Observation layouts. Each has a name and a version that exported models record in
//! their metadata; the planner refuses a model whose layout it does not know.
//!
//! * `paper` v1 — the paper's Table 3: the coordinates of every UAV, then every SAM,
//!   divided by the map size (the paper's "reduced 100 times"). Not Markov for the
//!   decoy scenario (it omits who is alive and whether the SAM is reloading).
//! * `markov` v1 — everything the next step depends on, mostly SAM-relative. Per UAV:
//!   x/L, y/L, then per SAM (dx/L, dy/L, d/L), alive, range/L. Per SAM: x/L, y/L,
//!   alive, jammed, cooldown/its re-engagement steps, current range/L, range/L, jammed range/L.
//! * `ego` v1 — the same facts without a compass: nothing in it changes when the whole
//!   situation is rotated about a SAM (up to the map's edges, which it sees), so that a
//!   `wide` start looks like a `local` one. Per UAV, about its nearest live SAM: d/L,
//!   alive, range/L, then the distance to the map's edge along four rays (toward the
//!   SAM, away from it, to its left and to its right)/L, then for every other UAV the
//!   cosine and sine of the angle, at the SAM, from this UAV's bearing to the other's.
//!   Per SAM: alive, jammed, cooldown/reengage_steps, current range/L, range/L, jammed
//!   range/L. Meant for the `sam_relative` action frame ([`super::action`]).
//! * `ego_flight` v1 — `ego` and, per UAV after its `ego` features, what a fixed-wing
//!   UAV flies now: the cosine and sine of its heading measured from the bearing to its
//!   nearest live SAM, its speed/max speed, and the distance to the map's edge straight
//!   ahead along that heading/L (how long it may hold it). Meant for the `turn` action
//!   frame, whose outputs change that heading and speed.
//! * `unit` v1 — one row per UAV, the same features for every UAV of every package
//!   ([`super::unit_obs`]): a model takes rows (`obs [N, row]`, `N` = environments ×
//!   UAVs) and answers one heading and speed per row, so one network flies a `strike`
//!   package of any size.
//! * `unit_target` v1 — `unit`, each row about its pair's current target under the
//!   episode's [`super::allocation::Allocation`] rather than its nearest SAM.

use serde::{Deserialize, Serialize};

use nalgebra::Vector2;

use super::allocation::Allocation;
use super::scenario::Scenario;
use super::state::State;
use super::unit_obs::{self, UNIT_ROW};

/// A named observation layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObsLayout {
    /// The paper's 6 normalised coordinates (generalised to any unit count).
    Paper,
    /// The Markov, SAM-relative layout used by the shipped models.
    Markov,
    /// The rotation-free layout about each UAV's nearest live SAM.
    Ego,
    /// `ego` plus each UAV's current heading (relative to its SAM) and speed.
    EgoFlight,
    /// One row per UAV, entities as sorted tokens: any package size.
    Unit,
    /// `unit`, each row about its pair's target under the episode's allocation.
    UnitTarget,
}

impl ObsLayout {
    /// Name recorded in model metadata.
    pub fn name(self) -> &'static str {
        match self {
            ObsLayout::Paper => "paper",
            ObsLayout::Markov => "markov",
            ObsLayout::Ego => "ego",
            ObsLayout::EgoFlight => "ego_flight",
            ObsLayout::Unit => "unit",
            ObsLayout::UnitTarget => "unit_target",
        }
    }

    /// Version of the layout; bumped whenever its meaning changes.
    pub fn version(self) -> u32 {
        1
    }

    /// Parses a layout from its metadata name and version.
    pub fn parse(name: &str, version: u32) -> Option<ObsLayout> {
        let layout = match name {
            "paper" => ObsLayout::Paper,
            "markov" => ObsLayout::Markov,
            "ego" => ObsLayout::Ego,
            "ego_flight" => ObsLayout::EgoFlight,
            "unit" => ObsLayout::Unit,
            "unit_target" => ObsLayout::UnitTarget,
            _ => return None,
        };
        (layout.version() == version).then_some(layout)
    }

    /// Length of the observation for `scenario`.
    pub fn dim(self, scenario: &Scenario) -> usize {
        let (nu, ns) = (scenario.uavs.len(), scenario.sams.len());
        match self {
            ObsLayout::Paper => 2 * (nu + ns),
            ObsLayout::Markov => nu * (2 + 3 * ns + 2) + ns * 8,
            ObsLayout::Ego => nu * (3 + 4 + 2 * (nu - 1)) + ns * 6,
            ObsLayout::EgoFlight => nu * (3 + 4 + 2 * (nu - 1) + 4) + ns * 6,
            ObsLayout::Unit | ObsLayout::UnitTarget => nu * UNIT_ROW,
        }
    }

    /// Rows of one observation the policy takes one at a time: one per UAV under
    /// `unit`, else one (the whole observation is the row).
    pub fn rows(self, scenario: &Scenario) -> usize {
        match self {
            ObsLayout::Unit | ObsLayout::UnitTarget => scenario.uavs.len(),
            _ => 1,
        }
    }

    /// Names of the features, in order (for model cards and debugging).
    pub fn feature_names(self, scenario: &Scenario) -> Vec<String> {
        let mut names = Vec::new();
        let uav = |i: usize| format!("uav{i}_{}", scenario.uavs[i].role.as_str());
        match self {
            ObsLayout::Paper => {
                for i in 0..scenario.uavs.len() {
                    names.push(format!("{}_x", uav(i)));
                    names.push(format!("{}_y", uav(i)));
                }
                for j in 0..scenario.sams.len() {
                    names.push(format!("sam{j}_x"));
                    names.push(format!("sam{j}_y"));
                }
            }
            ObsLayout::Markov => {
                for i in 0..scenario.uavs.len() {
                    let u = uav(i);
                    names.push(format!("{u}_x"));
                    names.push(format!("{u}_y"));
                    for j in 0..scenario.sams.len() {
                        names.push(format!("{u}_dx_sam{j}"));
                        names.push(format!("{u}_dy_sam{j}"));
                        names.push(format!("{u}_dist_sam{j}"));
                    }
                    names.push(format!("{u}_alive"));
                    names.push(format!("{u}_range"));
                }
                for j in 0..scenario.sams.len() {
                    sam_names(&mut names, j, true);
                }
            }
            ObsLayout::Ego | ObsLayout::EgoFlight => {
                for i in 0..scenario.uavs.len() {
                    let u = uav(i);
                    for f in [
                        "dist_sam",
                        "alive",
                        "range",
                        "edge_ahead",
                        "edge_behind",
                        "edge_left",
                        "edge_right",
                    ] {
                        names.push(format!("{u}_{f}"));
                    }
                    for k in (0..scenario.uavs.len()).filter(|&k| k != i) {
                        names.push(format!("{u}_cos_to_{}", uav(k)));
                        names.push(format!("{u}_sin_to_{}", uav(k)));
                    }
                    if self == ObsLayout::EgoFlight {
                        for f in [
                            "cos_heading_to_sam",
                            "sin_heading_to_sam",
                            "speed",
                            "edge_on_heading",
                        ] {
                            names.push(format!("{u}_{f}"));
                        }
                    }
                }
                for j in 0..scenario.sams.len() {
                    sam_names(&mut names, j, false);
                }
            }
            ObsLayout::Unit | ObsLayout::UnitTarget => {
                let row = unit_obs::row_names();
                for i in 0..scenario.uavs.len() {
                    names.extend(row.iter().map(|f| format!("{}_{f}", uav(i))));
                }
            }
        }
        names
    }

    /// Writes the observation of `state` into `out` (length [`ObsLayout::dim`]).
    ///
    /// Long because it is one `match` arm per layout, each the layout's feature list
    /// in order (the names of [`ObsLayout::feature_names`] line for line).
    /// `alloc` is the episode's allocation, which only `unit_target` reads.
    pub fn write(
        self,
        scenario: &Scenario,
        state: &State,
        alloc: Option<&Allocation>,
        out: &mut [f32],
    ) {
        debug_assert_eq!(out.len(), self.dim(scenario));
        let l = scenario.map_size_km;
        let mut k = 0;
        let mut put = |v: f64| {
            out[k] = v as f32;
            k += 1;
        };
        match self {
            ObsLayout::Paper => {
                for u in &state.uavs {
                    put(u.pos.x / l);
                    put(u.pos.y / l);
                }
                for s in &state.sams {
                    put(s.pos.x / l);
                    put(s.pos.y / l);
                }
            }
            ObsLayout::Markov => {
                for (u, spec) in state.uavs.iter().zip(&scenario.uavs) {
                    put(u.pos.x / l);
                    put(u.pos.y / l);
                    for s in &state.sams {
                        let d = u.pos - s.pos;
                        put(d.x / l);
                        put(d.y / l);
                        put(d.norm() / l);
                    }
                    put(if u.alive { 1.0 } else { 0.0 });
                    put(spec.range_km / l);
                }
                sam_features(scenario, state, true, &mut put);
            }
            ObsLayout::Ego | ObsLayout::EgoFlight => {
                // Each UAV's reference: its nearest live SAM (the first SAM once none
                // lives), and the unit vector toward it.
                let refs: Vec<(Vector2<f64>, Vector2<f64>, f64)> = state
                    .uavs
                    .iter()
                    .map(|u| {
                        let (j, d) = state.nearest_live_sam(u.pos).unwrap_or((0, 0.0));
                        let sam = state.sams[j].pos;
                        let to = sam - u.pos;
                        let dir = if d > 1e-9 {
                            to / d
                        } else {
                            Vector2::new(1.0, 0.0)
                        };
                        (sam, dir, d)
                    })
                    .collect();
                for (i, (u, spec)) in state.uavs.iter().zip(&scenario.uavs).enumerate() {
                    let (sam, dir, d) = refs[i];
                    put(d / l);
                    put(if u.alive { 1.0 } else { 0.0 });
                    put(spec.range_km / l);
                    let left = Vector2::new(-dir.y, dir.x);
                    for ray in [dir, -dir, left, -left] {
                        put(edge_distance(u.pos, ray, l) / l);
                    }
                    // The angle at the SAM from this UAV's bearing to the other's.
                    let own = u.pos - sam;
                    for (k, other) in state.uavs.iter().enumerate() {
                        if k == i {
                            continue;
                        }
                        let o = other.pos - sam;
                        let angle = own.perp(&o).atan2(own.dot(&o));
                        put(angle.cos());
                        put(angle.sin());
                    }
                    if self == ObsLayout::EgoFlight {
                        let c = u.last_command;
                        let rel = c.heading_rad - dir.y.atan2(dir.x);
                        put(rel.cos());
                        put(rel.sin());
                        put(c.speed_mps / spec.max_speed_mps);
                        put(edge_distance(u.pos, c.direction(), l) / l);
                    }
                }
                sam_features(scenario, state, false, &mut put);
            }
            ObsLayout::Unit => unit_obs::write(scenario, state, None, out),
            ObsLayout::UnitTarget => unit_obs::write(scenario, state, alloc, out),
        }
    }
}

/// The names of SAM `j`'s features, with or without its position.
fn sam_names(names: &mut Vec<String>, j: usize, with_position: bool) {
    let position = ["x", "y"];
    let rest = [
        "alive",
        "jammed",
        "cooldown",
        "current_range",
        "range",
        "jammed_range",
    ];
    let fields = if with_position {
        &position[..]
    } else {
        &[][..]
    };
    for f in fields.iter().chain(&rest) {
        names.push(format!("sam{j}_{f}"));
    }
}

/// Every SAM's features, in [`sam_names`]'s order.
fn sam_features(
    scenario: &Scenario,
    state: &State,
    with_position: bool,
    put: &mut impl FnMut(f64),
) {
    let l = scenario.map_size_km;
    for (s, spec) in state.sams.iter().zip(&scenario.sams) {
        let re = spec
            .reengage_steps
            .unwrap_or(scenario.reengage_steps)
            .max(1) as f64;
        if with_position {
            put(s.pos.x / l);
            put(s.pos.y / l);
        }
        put(if s.alive { 1.0 } else { 0.0 });
        put(if s.jammed { 1.0 } else { 0.0 });
        put(s.cooldown as f64 / re);
        put(s.current_range(spec) / l);
        put(spec.range_km / l);
        put(spec.jammed_range_km / l);
    }
}

/// How far from `p` along the unit vector `dir` the square map [0, l]² ends, km (0 for
/// a point on or past an edge it faces).
pub(super) fn edge_distance(p: Vector2<f64>, dir: Vector2<f64>, l: f64) -> f64 {
    let mut t = f64::INFINITY;
    for (x, dx) in [(p.x, dir.x), (p.y, dir.y)] {
        if dx > 1e-12 {
            t = t.min((l - x) / dx);
        } else if dx < -1e-12 {
            t = t.min(-x / dx);
        }
    }
    t.max(0.0).min(2.0 * l)
}
