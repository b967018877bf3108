//! The `strike` family's hand baselines: [`Sequential`] (issue 26's baseline (a)) and
//! [`Parallel`], the greedy parallel heuristic the issue quotes.
//!
//! The sequential baseline: the SAMs are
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
/// How many steps ahead a detour round a ring looks for the map's edge.
const EDGE_LOOKAHEAD_STEPS: f64 = 5.0;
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
            fly(sc, st, i, c, &goal, &mut action);
        }
        action
    }

    /// Every UAV's goal against the current SAM `c`: its pair (the nearest fighter with
    /// a weapon, and the nearest jammer, or without any jammer the nearest decoy) flies
    /// [`pair_goals`]; every other fighter and jammer holds outside `c`'s ring, every
    /// other decoy waits.
    fn goals(&self, sc: &Scenario, st: &State, c: usize) -> Vec<Goal> {
        let nearest = |role: UavRole| nearest_free(sc, st, c, role, &[]);
        let support = match nearest(UavRole::Jammer) {
            Some(j) => Some(j),
            None => nearest(UavRole::Decoy),
        };
        let mut goals: Vec<Goal> = sc.uavs.iter().map(|s| holding(sc, c, s.role)).collect();
        if let Some(f) = nearest(UavRole::Fighter) {
            for (i, g) in pair_goals(sc, st, c, f, support) {
                goals[i] = g;
            }
        }
        goals
    }
}

/// A pair at work: a fighter and its support against one SAM.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair {
    /// The SAM it strikes.
    pub sam: usize,
    /// The fighter.
    pub fighter: usize,
    /// The jammer or decoy that opens the SAM (none once a decoy is spent, until the
    /// SAM is ready again).
    pub support: Option<usize>,
}

/// The greedy parallel heuristic the issue quotes: free fighter + support pairs take
/// SAMs as they come free, each pair flying the sequential rules.
/// Pairs form greedily, the closest free fighter and free SAM first, with the free
/// jammer nearest that SAM, else the nearest free decoy; a pair ends with its SAM or
/// its fighter. Units in no pair hold outside the nearest live ring (decoys wait).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Parallel {
    /// The pairs at work.
    pub pairs: Vec<Pair>,
}

impl Parallel {
    /// The actions for every UAV in `st`, after updating the pairs.
    pub fn action(&mut self, sc: &Scenario, st: &State) -> Vec<f32> {
        self.update(sc, st);
        let mut action = vec![0.0; sc.act_dim()];
        let mut goals: Vec<Option<(usize, Goal)>> = (0..sc.uavs.len()).map(|_| None).collect();
        for p in &self.pairs {
            for (i, g) in pair_goals(sc, st, p.sam, p.fighter, p.support) {
                goals[i] = Some((p.sam, g));
            }
        }
        for (i, goal) in goals.into_iter().enumerate() {
            let u = &st.uavs[i];
            if !u.alive {
                continue;
            }
            let Some((c, goal)) = goal.or_else(|| {
                let (c, _) = st.nearest_live_sam(u.pos)?;
                Some((c, holding(sc, c, sc.uavs[i].role)))
            }) else {
                continue;
            };
            fly(sc, st, i, c, &goal, &mut action);
        }
        action
    }

    /// Ends the pairs whose SAM or fighter is gone, drops spent supports, gives a pair
    /// whose SAM is ready again a free support, and forms new pairs while a free fighter,
    /// a free SAM and a support for it remain.
    fn update(&mut self, sc: &Scenario, st: &State) {
        self.pairs.retain(|p| {
            st.sams[p.sam].alive
                && st.uavs[p.fighter].alive
                && st.uavs[p.fighter].weapons != Some(0)
        });
        for p in &mut self.pairs {
            if p.support.is_some_and(|s| !st.uavs[s].alive) {
                p.support = None;
            }
        }
        let taken = |pairs: &[Pair]| -> Vec<usize> {
            pairs
                .iter()
                .flat_map(|p| std::iter::once(p.fighter).chain(p.support))
                .collect()
        };
        let support_for = |c: usize, taken: &[usize]| {
            nearest_free(sc, st, c, UavRole::Jammer, taken)
                .or_else(|| nearest_free(sc, st, c, UavRole::Decoy, taken))
        };
        for k in 0..self.pairs.len() {
            let p = self.pairs[k];
            if p.support.is_none() && st.sams[p.sam].cooldown == 0 {
                let t = taken(&self.pairs);
                self.pairs[k].support = support_for(p.sam, &t);
            }
        }
        loop {
            let t = taken(&self.pairs);
            let best = st
                .uavs
                .iter()
                .zip(&sc.uavs)
                .enumerate()
                .filter(|(i, (u, s))| {
                    u.alive && s.role == UavRole::Fighter && u.weapons != Some(0) && !t.contains(i)
                })
                .flat_map(|(i, (u, _))| {
                    st.sams
                        .iter()
                        .enumerate()
                        .filter(|(j, s)| s.alive && !self.pairs.iter().any(|p| p.sam == *j))
                        .map(move |(j, s)| (i, j, (u.pos - s.pos).norm()))
                })
                .min_by(|a, b| a.2.total_cmp(&b.2));
            let Some((f, c, _)) = best else { break };
            let support = support_for(c, &t);
            if support.is_none() && sc.sams[c].range_km > sc.uavs[f].range_km {
                break;
            }
            self.pairs.push(Pair {
                sam: c,
                fighter: f,
                support,
            });
        }
    }
}

/// What a unit outside any pair does near SAM `c`: a fighter or jammer holds
/// [`OTHERS_HOLD_KM`] outside its ring, a decoy waits.
fn holding(sc: &Scenario, c: usize, role: UavRole) -> Goal {
    match role {
        UavRole::Decoy => Goal::Wait,
        _ => Goal::Radius {
            sam: c,
            r: sc.sams[c].range_km + OTHERS_HOLD_KM,
        },
    }
}

/// The live unit of `role` nearest to SAM `c` (a fighter needs a weapon left), among
/// those not in `taken`.
fn nearest_free(
    sc: &Scenario,
    st: &State,
    c: usize,
    role: UavRole,
    taken: &[usize],
) -> Option<usize> {
    let at = st.sams[c].pos;
    st.uavs
        .iter()
        .zip(&sc.uavs)
        .enumerate()
        .filter(|(i, (u, s))| {
            u.alive && s.role == role && u.weapons != Some(0) && !taken.contains(i)
        })
        .map(|(i, (u, _))| (i, (u.pos - at).norm()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// The goals of a pair against SAM `c`: fighter `f` and its `support` (a jammer or a
/// decoy, by role). With a jammer, the jammer holds 45 km out and the fighter waits 1 km
/// outside the ring, closing to 27.5 km once `c` is jammed; with a decoy, both stage
/// just outside the ring and cross it together, the fighter dashing in while `c`
/// reloads (if it gets there first); with neither, the fighter waits outside, unless
/// it out-ranges the SAM.
fn pair_goals(
    sc: &Scenario,
    st: &State,
    c: usize,
    f: usize,
    support: Option<usize>,
) -> Vec<(usize, Goal)> {
    let sam = &st.sams[c];
    let range = sc.sams[c].range_km;
    let attack = sc.uavs[f].range_km;
    let d_f = (st.uavs[f].pos - sam.pos).norm();
    let radius = |r: f64| Goal::Radius { sam: c, r };
    let dash = Goal::Dash { sam: c };
    let reaches_in_time =
        sam.cooldown > 0 && ((d_f - attack) / sc.max_step_km(f)).ceil() <= sam.cooldown as f64;
    match support.map(|s| (s, sc.uavs[s].role)) {
        Some((j, UavRole::Jammer)) => {
            let fighter = if sam.jammed {
                radius(FIGHTER_STRIKE_KM.min(attack - 0.5))
            } else {
                radius(range + FIGHTER_WAIT_KM)
            };
            vec![(j, radius(JAMMER_HOLD_KM)), (f, fighter)]
        }
        _ if reaches_in_time || range <= attack => vec![(f, dash)],
        Some((d, _)) => {
            let d_d = (st.uavs[d].pos - sam.pos).norm();
            let staged = (d_f - (range + FIGHTER_STAGE_KM)).abs() <= STAGED_TOL_KM
                && (d_d - (range + DECOY_STAGE_KM)).abs() <= STAGED_TOL_KM
                && d_d < d_f;
            if staged {
                vec![(d, Goal::Dash { sam: c }), (f, dash)]
            } else {
                vec![
                    (d, radius(range + DECOY_STAGE_KM)),
                    (f, radius(range + FIGHTER_STAGE_KM)),
                ]
            }
        }
        // Nothing can open this SAM: wait outside it.
        None => vec![(f, radius(range + FIGHTER_WAIT_KM))],
    }
}

/// Writes UAV `i`'s action toward `goal` (near SAM `c`) into `action`.
fn fly(sc: &Scenario, st: &State, i: usize, c: usize, goal: &Goal, action: &mut [f32]) {
    let (heading, speed) = steer(sc, st, i, c, goal);
    let a = action_for(sc, st, i, heading, speed);
    action[2 * i] = a[0];
    action[2 * i + 1] = a[1];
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
            let d = if st.step.is_multiple_of(2) {
                away
            } else {
                -away
            };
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
        // Along the tangent on the goal's side, pushed out when already inside; the
        // other side when that one would leave the map within a few steps.
        let t = Vector2::new(-out.y, out.x);
        let t = if t.dot(&dir) >= 0.0 { t } else { -t };
        let push = ((keep - d) / step_km).clamp(0.0, 1.0);
        let along = |t: Vector2<f64>| {
            let v = t * (1.0 - push) + out * push;
            v / v.norm().max(1e-9)
        };
        let l = sc.map_size_km;
        let stays = |v: Vector2<f64>| {
            let p = u.pos + v * (EDGE_LOOKAHEAD_STEPS * step_km);
            p.x > 0.0 && p.x < l && p.y > 0.0 && p.y < l
        };
        dir = if stays(along(t)) || !stays(along(-t)) {
            along(t)
        } else {
            along(-t)
        };
    }
    let speed = (dist_km / step_km).min(1.0) * vmax;
    (dir.y.atan2(dir.x), speed)
}
