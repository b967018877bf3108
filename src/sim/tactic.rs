//! Scripted expert tactics: a baseline for evaluation and an oracle for tests.
//!
//! Every move is radial (straight toward the unit's nearest live SAM), so a unit never
//! crosses another threat ring and, the map being convex, never leaves it.
//! * Fighter–jammer: the jammer flies in to 1 km inside its jam range and holds; the
//!   fighter stages 6.5 km outside the SAM's unjammed range and, once the SAM is
//!   jammed, runs in to strike from the ring between the jammed range and its attack
//!   range.
//! * Fighter–decoy: both stage 6.5 km outside the SAM's range; when every fighter is
//!   staged the decoy runs in and draws the shot; the fighter dashes in while the SAM
//!   reloads, but only if it can reach its attack range before the SAM is ready.
//!
//! Holding is closing in at the lowest speed (a fixed-wing aircraft cannot stop), down
//! to a floor 1.5 km outside the SAM's range, where the unit turns away; every command
//! is a function of the observed state, so the tactic can be cloned.

use super::action::action_for;
use super::scenario::{Scenario, UavRole};
use super::state::State;

/// How far outside a SAM's range units stage before they commit, km. Holding units
/// close in slowly from here toward the hold floor.
pub const STAGE_KM: f64 = 6.5;

/// The closest a holding unit comes to a SAM's range, km outside it.
pub const HOLD_FLOOR_KM: f64 = 1.5;

/// The scripted action for every UAV in `state` (values in [-1, 1], heading and speed
/// per UAV).
pub fn scripted_action(sc: &Scenario, st: &State) -> Vec<f32> {
    let mut action = vec![0.0; sc.act_dim()];
    for (i, (u, spec)) in st.uavs.iter().zip(&sc.uavs).enumerate() {
        if !u.alive {
            continue;
        }
        let Some((j, d)) = st.nearest_live_sam(u.pos) else {
            continue;
        };
        let sam = &st.sams[j];
        let sam_spec = &sc.sams[j];
        let step_km = sc.max_step_km(i);
        let stage = sam_spec.range_km + STAGE_KM;
        let goal = match spec.role {
            UavRole::Jammer => spec.range_km - 1.0,
            UavRole::Fighter if sc.has_jammer() => {
                if sam.jammed {
                    spec.range_km - 0.5
                } else {
                    stage
                }
            }
            UavRole::Fighter => {
                let steps_needed = ((d - spec.range_km) / step_km).ceil().max(1.0);
                if sam.cooldown > 0 && steps_needed <= sam.cooldown as f64 {
                    spec.range_km - 0.5
                } else {
                    stage
                }
            }
            UavRole::Decoy => {
                let fighters_staged = st.uavs.iter().zip(&sc.uavs).all(|(f, fs)| {
                    fs.role != UavRole::Fighter
                        || !f.alive
                        || (f.pos - sam.pos).norm() <= stage + 0.6
                });
                if fighters_staged {
                    0.0
                } else {
                    stage
                }
            }
        };
        let to_sam = sam.pos - u.pos;
        let toward = to_sam.y.atan2(to_sam.x);
        let away = (-to_sam.y).atan2(-to_sam.x);
        // Approach at a speed that tapers to the minimum at the goal; then hold by
        // closing in at the minimum speed (a fixed-wing aircraft cannot stop). A unit
        // holding outside a SAM's range turns away only at the hold floor, 1.5 km outside
        // the range, which takes ~100 steps of waiting to reach. Holding is a function
        // of the position alone, so a network can imitate it (an earlier back-and-forth
        // on the step's parity could not be: the parity is not observed).
        let floor = sam_spec.range_km + HOLD_FLOOR_KM;
        let (heading, dist_km) = if d > goal {
            (toward, d - goal)
        } else if goal >= floor && d < floor {
            (away, 0.0)
        } else {
            (toward, 0.0)
        };
        let speed_mps = (dist_km / step_km).min(1.0) * spec.max_speed_mps;
        let a = action_for(sc, st, i, heading, speed_mps);
        action[2 * i] = a[0];
        action[2 * i + 1] = a[1];
    }
    action
}
