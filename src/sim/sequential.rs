//! The `strike` family's sequential baseline (issue 26's baseline (a)): the SAMs are
//! struck one at a time, nearest to the package's centroid first, then nearest to the
//! last one struck. For the current SAM:
//! * with a jammer, the nearest jammer holds 45 km from it and the nearest fighter
//!   waits 1 km outside its ring, closing to 27.5 km once it is jammed;
//! * without one, the nearest decoy and that fighter close to 0.4 km and 0.6 km outside
//!   the ring and cross it together at full speed, so the SAM fires at the decoy and
//!   the fighter strikes while it re-engages;
//! * every other fighter and jammer holds 15 km outside its ring; other decoys wait
//!   where they are.
//!
//! Every unit goes round the other live rings at their current range + 3 km (the unit
//! flies along the ring's tangent on the side nearer its goal). A hold is the goal
//! approached at a speed that tapers to the minimum (a fixed-wing aircraft cannot stop);
//! a wait alternates toward and away from the nearest SAM at the minimum speed, so it
//! drifts nowhere. The order of the SAMs is fixed at the start ([`Sequential::new`]);
//! everything else is a function of the state.

use nalgebra::Vector2;

use super::action::action_for;
use super::scenario::{Scenario, UavRole};
use super::state::State;

/// Where the jammer holds, km from the current SAM.
pub const JAMMER_HOLD_KM: f64 = 45.0;
/// How far outside the current SAM's ring its fighter waits, km.
pub const FIGHTER_WAIT_KM: f64 = 1.0;
/// Where the fighter strikes from once the SAM is jammed, km from it.
pub const FIGHTER_STRIKE_KM: f64 = 27.5;
/// Where the decoy and the fighter stage before crossing the ring together, km outside.
pub const DECOY_STAGE_KM: f64 = 0.4;
/// As [`DECOY_STAGE_KM`], the fighter's.
pub const FIGHTER_STAGE_KM: f64 = 0.6;
/// How far outside the current SAM's ring the other fighters and jammers hold, km.
pub const OTHERS_HOLD_KM: f64 = 15.0;
/// How far outside every other live ring every unit keeps, km.
pub const AVOID_KM: f64 = 3.0;
/// How close to its staging distance a unit counts as staged, km.
const STAGED_TOL_KM: f64 = 0.15;

/// The sequential baseline for one mission: the order in which it strikes the SAMs.
#[derive(Clone, Debug, PartialEq)]
pub struct Sequential {
    /// SAM indices, first struck first.
    pub order: Vec<usize>,
}

/// What one unit does this step: a distance to reach from a SAM, a dash or a wait.
enum Goal {
    /// Reach `r` km from SAM `sam` (radially), then hold there.
    Radius { sam: usize, r: f64 },
    /// Fly straight at SAM `sam` at full speed.
    Dash { sam: usize },
    /// Stay where it is.
    Wait,
}

impl Sequential {
    /// The order for a mission starting at `start`: nearest to the UAVs' centroid
    /// first, then nearest to the last.
    pub fn new(start: &State) -> Sequential {
        let n = start.uavs.len().max(1) as f64;
        let centroid = start.uavs.iter().fold(Vector2::zeros(), |c, u| c + u.pos) / n;
        let mut left: Vec<usize> = (0..start.sams.len()).collect();
        let mut order = Vec::with_capacity(left.len());
        let mut from = centroid;
        while !left.is_empty() {
            let (k, _) = left
                .iter()
                .enumerate()
                .map(|(k, &j)| (k, (start.sams[j].pos - from).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .expect("not empty");
            let j = left.remove(k);
            from = start.sams[j].pos;
            order.push(j);
        }
        Sequential { order }
    }

    /// The actions for every UAV in `st` (values in [-1, 1], heading and speed per UAV).
    pub fn action(&self, sc: &Scenario, st: &State) -> Vec<f32> {
        let mut action = vec![0.0; sc.act_dim()];
        let Some(&c) = self.order.iter().find(|&&j| st.sams[j].alive) else {
            return action;
        };
        let goals = self.goals(sc, st, c);
        for (i, goal) in goals.into_iter().enumerate() {
            if !st.uavs[i].alive {
                continue;
            }
            let (heading, speed) = steer(sc, st, i, c, &goal);
            let a = action_for(sc, st, i, heading, speed);
            action[2 * i] = a[0];
            action[2 * i + 1] = a[1];
        }
        action
    }

    /// Every UAV's goal against the current SAM `c`. Long because it is the rule
    /// table read top to bottom (jammer, fighter with or without a jammer, decoy,
    /// everyone else): split, the cases would no longer read as one table.
    fn goals(&self, sc: &Scenario, st: &State, c: usize) -> Vec<Goal> {
        let sam = &st.sams[c];
        let range = sc.sams[c].range_km;
        let nearest = |role: UavRole| {
            st.uavs
                .iter()
                .zip(&sc.uavs)
                .enumerate()
                .filter(|(_, (u, s))| u.alive && s.role == role && u.weapons != Some(0))
                .map(|(i, (u, _))| (i, (u.pos - sam.pos).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
        };
        let fighter = nearest(UavRole::Fighter);
        let jammer = nearest(UavRole::Jammer);
        let decoy = if jammer.is_none() {
            nearest(UavRole::Decoy)
        } else {
            None
        };
        let mut goals: Vec<Goal> = sc
            .uavs
            .iter()
            .map(|s| match s.role {
                UavRole::Decoy => Goal::Wait,
                _ => Goal::Radius {
                    sam: c,
                    r: range + OTHERS_HOLD_KM,
                },
            })
            .collect();
        if let Some((j, _)) = jammer {
            goals[j] = Goal::Radius {
                sam: c,
                r: JAMMER_HOLD_KM,
            };
        }
        let Some((f, d_f)) = fighter else {
            return goals;
        };
        let attack = sc.uavs[f].range_km;
        goals[f] = match (jammer, decoy) {
            (Some(_), _) if sam.jammed => Goal::Radius {
                sam: c,
                r: FIGHTER_STRIKE_KM.min(attack - 0.5),
            },
            (Some(_), _) => Goal::Radius {
                sam: c,
                r: range + FIGHTER_WAIT_KM,
            },
            // The SAM re-engages: strike if the fighter gets there before it is ready.
            _ if sam.cooldown > 0
                && ((d_f - attack) / sc.max_step_km(f)).ceil() <= sam.cooldown as f64 =>
            {
                Goal::Dash { sam: c }
            }
            _ if range <= attack => Goal::Dash { sam: c },
            (None, Some((d, d_d))) => {
                let staged = (d_f - (range + FIGHTER_STAGE_KM)).abs() <= STAGED_TOL_KM
                    && (d_d - (range + DECOY_STAGE_KM)).abs() <= STAGED_TOL_KM
                    && d_d < d_f;
                if staged {
                    goals[d] = Goal::Dash { sam: c };
                    Goal::Dash { sam: c }
                } else {
                    goals[d] = Goal::Radius {
                        sam: c,
                        r: range + DECOY_STAGE_KM,
                    };
                    Goal::Radius {
                        sam: c,
                        r: range + FIGHTER_STAGE_KM,
                    }
                }
            }
            // Nothing can open this SAM: wait outside it.
            (None, None) => Goal::Radius {
                sam: c,
                r: range + FIGHTER_WAIT_KM,
            },
        };
        goals
    }
}

/// The heading and speed that fly UAV `i` toward `goal`, round every live ring it must
/// keep out of (every other SAM's; the current SAM `c`'s too for a unit not attacking
/// it).
fn steer(sc: &Scenario, st: &State, i: usize, c: usize, goal: &Goal) -> (f64, f64) {
    let u = &st.uavs[i];
    let vmax = sc.uavs[i].max_speed_mps;
    let step_km = sc.max_step_km(i);
    let (mut dir, dist_km, attacking) = match *goal {
        Goal::Radius { sam, r } => {
            let from = u.pos - st.sams[sam].pos;
            let d = from.norm().max(1e-9);
            let radial = from / d;
            // Toward the ring's nearest point: inward when outside it, outward inside.
            if d > r {
                (-radial, d - r, r < sc.sams[sam].range_km + AVOID_KM)
            } else {
                (radial, r - d, false)
            }
        }
        Goal::Dash { sam } => {
            let to = st.sams[sam].pos - u.pos;
            (to / to.norm().max(1e-9), f64::INFINITY, true)
        }
        Goal::Wait => {
            let away = st
                .nearest_live_sam(u.pos)
                .map(|(j, _)| u.pos - st.sams[j].pos)
                .unwrap_or(Vector2::new(1.0, 0.0));
            let away = away / away.norm().max(1e-9);
            let d = if st.step.is_multiple_of(2) { away } else { -away };
            (d, 0.0, false)
        }
    };
    for (j, s) in st.sams.iter().enumerate() {
        if !s.alive || (j == c && attacking) {
            continue;
        }
        let keep = s.current_range(&sc.sams[j]) + AVOID_KM;
        let w = u.pos - s.pos;
        let d = w.norm().max(1e-9);
        let out = w / d;
        if d > keep + step_km || dir.dot(&out) >= 0.0 {
            continue;
        }
        // Along the tangent on the goal's side, pushed out when already inside.
        let t = Vector2::new(-out.y, out.x);
        let t = if t.dot(&dir) >= 0.0 { t } else { -t };
        let push = ((keep - d) / step_km).clamp(0.0, 1.0);
        let v = t * (1.0 - push) + out * push;
        dir = v / v.norm().max(1e-9);
    }
    let speed = (dist_km / step_km).min(1.0) * vmax;
    (dir.y.atan2(dir.x), speed)
}
