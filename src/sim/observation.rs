//! Observation layouts. Each has a name and a version that exported models record in
//! their metadata; the planner refuses a model whose layout it does not know.
//!
//! * `paper` v1 — the paper's Table 3: the coordinates of every UAV, then every SAM,
//!   divided by the map size (the paper's "reduced 100 times"). Not Markov for the
//!   decoy scenario (it omits who is alive and whether the SAM is reloading).
//! * `markov` v1 — everything the next step depends on, mostly SAM-relative. Per UAV:
//!   x/L, y/L, then per SAM (dx/L, dy/L, d/L), alive, range/L. Per SAM: x/L, y/L,
//!   alive, jammed, cooldown/reengage_steps, current range/L, range/L, jammed range/L.

use serde::{Deserialize, Serialize};

use super::engine::State;
use super::scenario::Scenario;

/// A named observation layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObsLayout {
    /// The paper's 6 normalised coordinates (generalised to any unit count).
    Paper,
    /// The Markov, SAM-relative layout used by the shipped models.
    Markov,
}

impl ObsLayout {
    /// Name recorded in model metadata.
    pub fn name(self) -> &'static str {
        match self {
            ObsLayout::Paper => "paper",
            ObsLayout::Markov => "markov",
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
                    for f in [
                        "x",
                        "y",
                        "alive",
                        "jammed",
                        "cooldown",
                        "current_range",
                        "range",
                        "jammed_range",
                    ] {
                        names.push(format!("sam{j}_{f}"));
                    }
                }
            }
        }
        names
    }

    /// Writes the observation of `state` into `out` (length [`ObsLayout::dim`]).
    pub fn write(self, scenario: &Scenario, state: &State, out: &mut [f32]) {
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
                let re = scenario.reengage_steps.max(1) as f64;
                for (s, spec) in state.sams.iter().zip(&scenario.sams) {
                    put(s.pos.x / l);
                    put(s.pos.y / l);
                    put(if s.alive { 1.0 } else { 0.0 });
                    put(if s.jammed { 1.0 } else { 0.0 });
                    put(s.cooldown as f64 / re);
                    put(s.current_range(spec) / l);
                    put(spec.range_km / l);
                    put(spec.jammed_range_km / l);
                }
            }
        }
    }
}
