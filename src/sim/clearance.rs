//! The clearance rule: a planning buffer around every ready SAM's range
//! ([`Scenario::clearance_km`]), off at the default 0. Rule 3 (SAM fire) asks it last,
//! before the fighters fire: a fighter that strikes from inside the buffer of a SAM
//! that is ready fails too, as it would be shot if it were inside the range itself.

use super::events::Failure;
use super::scenario::Scenario;
use super::state::State;

/// What the rule needs of the state at a step's start, per SAM.
#[derive(Clone, Debug, PartialEq)]
pub struct StepStart {
    /// Ready to fire (alive, not reloading).
    ready: Vec<bool>,
    /// Jammed.
    jammed: Vec<bool>,
}

impl StepStart {
    /// Each SAM's readiness and jamming in `state`.
    pub fn of(state: &State) -> StepStart {
        StepStart {
            ready: state
                .sams
                .iter()
                .map(|s| s.alive && s.cooldown == 0)
                .collect(),
            jammed: state.sams.iter().map(|s| s.jammed).collect(),
        }
    }
}

/// The clearance rule (a planning buffer, off at the default 0): the first fighter or
/// jammer within `clearance_km` outside the range of a live SAM that was ready to fire
/// at any time during the step — at its start (so a SAM that fires at a decoy this
/// step still counts: it may fire at any moment of the step, not only at its end) or
/// after this step's fire. The range is the larger of the step's start and end (the
/// unjammed one when jamming begins or ends during the step), since either held for
/// part of it. Only a failure no SAM's fire caused is checked, so a mission that keeps
/// the clearance flies exactly as it would without it.
pub fn too_close(sc: &Scenario, st: &State, start: &StepStart) -> Option<Failure> {
    if sc.clearance_km <= 0.0 {
        return None;
    }
    for (j, (s, spec)) in st.sams.iter().zip(&sc.sams).enumerate() {
        if !s.alive || (s.cooldown > 0 && !start.ready[j]) {
            continue;
        }
        let jammed_throughout = s.jammed && start.jammed[j];
        let range = if jammed_throughout {
            spec.jammed_range_km
        } else {
            spec.range_km
        };
        let reach = range + sc.clearance_km;
        for (i, (u, uspec)) in st.uavs.iter().zip(&sc.uavs).enumerate() {
            if u.alive && !uspec.role.expendable() && (u.pos - s.pos).norm() <= reach {
                return Some(Failure::TooClose { uav: i, by_sam: j });
            }
        }
    }
    None
}
