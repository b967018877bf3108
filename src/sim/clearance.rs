//! The clearance rule: a planning buffer around every ready SAM's range
//! ([`Scenario::clearance_km`]), off at the default 0. Rule 3 (SAM fire) asks it last.

use super::events::Failure;
use super::scenario::Scenario;
use super::state::State;

/// The clearance rule (a planning buffer, off at the default 0): the first fighter or
/// jammer within `clearance_km` outside the current range of a live SAM that was ready
/// to fire at any time during the step — at its start (`was_ready`: so a SAM that
/// fires at a decoy this step still counts, since it may fire at any moment of the
/// step, not only at its end) or after this step's fire. Only a failure no SAM's fire
/// caused is checked, so a mission that keeps the clearance flies exactly as it would
/// without it.
pub(super) fn too_close(sc: &Scenario, st: &State, was_ready: &[bool]) -> Option<Failure> {
    if sc.clearance_km <= 0.0 {
        return None;
    }
    for (j, (s, spec)) in st.sams.iter().zip(&sc.sams).enumerate() {
        if !s.alive || (s.cooldown > 0 && !was_ready[j]) {
            continue;
        }
        let reach = s.current_range(spec) + sc.clearance_km;
        for (i, (u, uspec)) in st.uavs.iter().zip(&sc.uavs).enumerate() {
            if u.alive && !uspec.role.expendable() && (u.pos - s.pos).norm() <= reach {
                return Some(Failure::TooClose { uav: i, sam: j });
            }
        }
    }
    None
}
