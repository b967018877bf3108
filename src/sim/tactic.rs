//! Scripted expert tactics: a baseline for evaluation and an oracle for tests.
//!
//! Every move is radial (straight toward the unit's nearest live SAM), so a unit never
//! crosses another threat ring and, the map being convex, never leaves it.
//! * Fighter–jammer: the jammer flies in to 1 km inside its jam range and holds; the
//!   fighter stages 1.5 km outside the SAM's unjammed range and, once the SAM is
//!   jammed, runs in to strike from the ring between the jammed range and its attack
//!   range.
//! * Fighter–decoy: both stage 1.5 km outside the SAM's range; when every fighter is
//!   staged the decoy runs in and draws the shot; the fighter dashes in while the SAM
//!   reloads, but only if it can reach its attack range before the SAM is ready.
//!
//! Holding is a radial back-and-forth at the lowest speed (a fixed-wing aircraft
//! cannot stop), so a held unit drifts by at most one minimum-speed step.

use super::action::command_to_action;
use super::engine::State;
use super::scenario::{Scenario, UavRole};

/// How far outside a SAM's range units stage before they commit, km.
pub const STAGE_KM: f64 = 1.5;

/// The scripted action for every UAV in `state` (values in [-1, 1], heading and speed
/// per UAV).
pub fn scripted_action(sc: &Scenario, st: &State) -> Vec<f32> {
    let mut action = vec![0.0; sc.act_dim()];
    for (i, (u, spec)) in st.uavs.iter().zip(&sc.uavs).enumerate() {
        if !u.alive {
            continue;
        }
        let nearest = st
            .sams
            .iter()
            .enumerate()
            .filter(|(_, s)| s.alive)
            .map(|(j, s)| (j, (u.pos - s.pos).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((j, d)) = nearest else { continue };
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
        let min_step = step_km * sc.min_speed_frac;
        // Only ever close in: a unit already inside its goal distance (but, from a fair
        // start, outside any range that can hurt it) holds rather than backing off,
        // which near the map edge could fly it off the map.
        let (heading, dist_km) = if d > goal + min_step {
            (toward, d - goal)
        } else if st.step.is_multiple_of(2) {
            (toward, 0.0)
        } else {
            (away, 0.0)
        };
        let speed_mps = (dist_km / step_km).min(1.0) * spec.max_speed_mps;
        let a = command_to_action(heading, speed_mps, spec.max_speed_mps, sc.min_speed_frac);
        action[2 * i] = a[0];
        action[2 * i + 1] = a[1];
    }
    action
}
