//! What a plan looks like on the map, computed once for every output that draws or
//! exports it (the SVG/PNG picture, GeoJSON, the API's answer): the range rings, where
//! each event happened, and the route simplified to waypoints. Pure functions of a
//! mission and its plan, in the map's km frame.

use crate::sim::action::arc_part;
use crate::sim::{Command, Env, Event, EventKind, Mission, UavRole};

use super::Plan;

/// Points per step of a limited scenario's drawn arc.
pub const ARC_POINTS: usize = 6;

/// UAV `uav`'s track as flown, km: the plan's points after every step, and under
/// flight limits also points along each step's arc between them (the engine flies a
/// step as an arc, [`crate::sim::action::arc`]; without limits it flies straight).
pub fn flown_track(mission: &Mission, plan: &Plan, uav: usize) -> Vec<[f64; 2]> {
    let track = &plan.tracks[uav];
    let sc = mission.scenario();
    if sc.flight.is_none() || track.is_empty() {
        return track.clone();
    }
    let (env, _, _) = Env::start(mission);
    let mut from = env.state().uavs[uav].last_command;
    let mut out = vec![track[0]];
    let commands = plan
        .decisions
        .iter()
        .filter_map(|d| d.commands.iter().find(|c| c.uav == uav));
    for (k, c) in commands.enumerate() {
        let Some(end) = track.get(k + 1) else {
            break;
        };
        let to = Command {
            heading_rad: c.heading_math_rad,
            speed_mps: c.speed_mps,
        };
        let start = track[k];
        for p in 1..ARC_POINTS {
            let d = arc_part(from, to, sc.dt_s, p as f64 / ARC_POINTS as f64);
            out.push([start[0] + d.x, start[1] + d.y]);
        }
        out.push(*end);
        from = to;
    }
    out
}

/// What a range ring is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RingKind {
    /// A SAM's engagement range, unjammed.
    SamRange,
    /// A SAM's engagement range while jammed (only where jamming shrinks it).
    SamJammedRange,
    /// The fighter's attack range, drawn at its last position.
    AttackRange,
    /// The jammer's jam range, drawn where jamming started (or at its last position).
    JamRange,
}

impl RingKind {
    /// Whether the ring belongs to a SAM (else to a UAV).
    pub fn is_sam(self) -> bool {
        matches!(self, RingKind::SamRange | RingKind::SamJammedRange)
    }

    /// The ring's name, as GeoJSON properties and SVG `data-ring` use it.
    pub fn as_str(self) -> &'static str {
        match self {
            RingKind::SamRange => "sam_range",
            RingKind::SamJammedRange => "sam_jammed_range",
            RingKind::AttackRange => "attack_range",
            RingKind::JamRange => "jam_range",
        }
    }
}

/// A range ring: a circle on the map.
#[derive(Clone, Debug, PartialEq)]
pub struct Ring {
    /// What it is.
    pub kind: RingKind,
    /// The SAM (for SAM rings) or UAV (for unit rings) it belongs to.
    pub owner: usize,
    /// Centre, km.
    pub centre_km: [f64; 2],
    /// Radius, km.
    pub radius_km: f64,
}

impl Ring {
    /// A stable identifier, the owner and the ring in the kind's own spelling:
    /// `sam0_range`, `sam0_jammed_range`, `uav1_jam_range` (the page builds the same).
    pub fn id(&self) -> String {
        match self.kind {
            RingKind::SamRange => format!("sam{}_range", self.owner),
            RingKind::SamJammedRange => format!("sam{}_jammed_range", self.owner),
            RingKind::AttackRange => format!("uav{}_attack_range", self.owner),
            RingKind::JamRange => format!("uav{}_jam_range", self.owner),
        }
    }
}

/// Every range ring of a plan: per SAM its range (and jammed range where jamming
/// shrinks it); the fighter's attack range at its last position; the jammer's jam range
/// where jamming started, or at its last position if it never did. Decoys have none.
pub fn rings(mission: &Mission, plan: &Plan) -> Vec<Ring> {
    let scenario = mission.scenario();
    let mut out = Vec::new();
    for (j, (p, spec)) in mission
        .situation()
        .sams
        .iter()
        .zip(&scenario.sams)
        .enumerate()
    {
        out.push(Ring {
            kind: RingKind::SamRange,
            owner: j,
            centre_km: *p,
            radius_km: spec.range_km,
        });
        if spec.jammed_range_km < spec.range_km {
            out.push(Ring {
                kind: RingKind::SamJammedRange,
                owner: j,
                centre_km: *p,
                radius_km: spec.jammed_range_km,
            });
        }
    }
    // A plan resumed with jamming already on starts jamming at its first point.
    let jammed_at_start = mission
        .resumed()
        .is_some_and(|s| s.sams.iter().any(|m| m.alive && m.jammed));
    let jam_at = plan
        .events
        .iter()
        .find(|e| matches!(e.kind, EventKind::JammingOn { .. }))
        .map(|e| e.step.saturating_sub(plan.start_step) as usize)
        .filter(|_| !jammed_at_start)
        .or(jammed_at_start.then_some(0));
    for (i, (track, spec)) in plan.tracks.iter().zip(&scenario.uavs).enumerate() {
        let Some(last) = track.len().checked_sub(1) else {
            continue;
        };
        let (kind, at) = match spec.role {
            UavRole::Fighter => (RingKind::AttackRange, last),
            UavRole::Jammer => (RingKind::JamRange, jam_at.unwrap_or(last).min(last)),
            UavRole::Decoy => continue,
        };
        out.push(Ring {
            kind,
            owner: i,
            centre_km: track[at],
            radius_km: spec.range_km,
        });
    }
    out
}

/// Where an event happened, km: jamming starting or stopping at the jammer nearest the
/// SAM at that step; an engagement, a unit lost or leaving the map at that unit's
/// position then; a SAM reloading or destroyed at the SAM.
pub fn event_position(mission: &Mission, plan: &Plan, event: &Event) -> [f64; 2] {
    let sam_at = |j: usize| mission.situation().sams[j];
    match event.kind {
        EventKind::JammingOn { sam } | EventKind::JammingOff { sam } => {
            let s = sam_at(sam);
            let d2 = |p: [f64; 2]| (p[0] - s[0]).powi(2) + (p[1] - s[1]).powi(2);
            mission
                .scenario()
                .uavs
                .iter()
                .enumerate()
                .filter(|(_, u)| u.role == UavRole::Jammer)
                .map(|(i, _)| plan.position(i, event.step))
                .min_by(|a, b| d2(*a).total_cmp(&d2(*b)))
                .unwrap_or(s)
        }
        EventKind::SamEngaged { uav, .. }
        | EventKind::UavDestroyed { uav, .. }
        | EventKind::LeftMap { uav } => plan.position(uav, event.step),
        EventKind::SamReady { sam } | EventKind::SamDestroyed { sam, .. } => sam_at(sam),
    }
}

/// Indices of the SAMs the plan destroys.
pub fn destroyed_sams(plan: &Plan) -> Vec<usize> {
    plan.events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::SamDestroyed { sam, .. } => Some(sam),
            _ => None,
        })
        .collect()
}

/// One SAM struck: which, by which fighter, when. A plan's strikes are the allocation
/// as flown (which fighter took which SAM), in the order they fell; the answer's
/// `strikes`, the picture's legend and the page list them alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strike {
    /// The SAM's index.
    pub sam: usize,
    /// The fighter's index.
    pub uav: usize,
    /// Plan step it fell at.
    pub step: u32,
    /// Mission time it fell at, s.
    pub time_s: f64,
}

/// The plan's strikes, in the order they fell.
pub fn strikes(plan: &Plan) -> Vec<Strike> {
    plan.events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::SamDestroyed { sam, by_uav } => Some(Strike {
                sam,
                uav: by_uav,
                step: e.step,
                time_s: e.time_s,
            }),
            _ => None,
        })
        .collect()
}

/// A turn point for a controller: fly from the previous waypoint to this one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waypoint {
    /// Time of arrival, s.
    pub t_s: f64,
    /// Position, km.
    pub pos_km: [f64; 2],
    /// Speed on the leg that ends here, m/s; for the start, the speed of the first
    /// leg (0 when the UAV never moves).
    pub speed_mps: f64,
}

/// Heading change above which a track point is a turn point, degrees.
pub const TURN_DEG: f64 = 2.0;
/// Speed change above which a track point is a turn point, m/s.
pub const SPEED_CHANGE_MPS: f64 = 1.0;
/// Largest distance of any planned track point from the straight legs between the
/// waypoints, km: the simplification's tolerance.
pub const ROUTE_TOLERANCE_KM: f64 = 0.1;
/// Acceptance radius of every waypoint for an autopilot, m (MAVLink's
/// `MAV_CMD_NAV_WAYPOINT` param 2): the tolerance again, so that a vehicle that
/// turns for the next leg as soon as it is within this radius stays within
/// [`ROUTE_FIDELITY_M`] of the planned track.
pub const ACCEPTANCE_RADIUS_M: f64 = ROUTE_TOLERANCE_KM * 1e3;
/// Distance within which flying the waypoints (straight legs, each waypoint accepted
/// within [`ACCEPTANCE_RADIUS_M`]) reproduces the planned track, m: tolerance plus
/// acceptance radius. Every point of such a flight lies within the acceptance radius
/// of a leg, and every point of a leg within the tolerance of the track.
pub const ROUTE_FIDELITY_M: f64 = ROUTE_TOLERANCE_KM * 1e3 + ACCEPTANCE_RADIUS_M;

/// Simplifies UAV `uav`'s track to turn points: a point is kept where the next command
/// turns by more than [`TURN_DEG`] or changes speed by more than [`SPEED_CHANGE_MPS`],
/// where skipping it would put a track point more than [`ROUTE_TOLERANCE_KM`] off the
/// leg, plus the first and the last.
pub fn waypoints(plan: &Plan, uav: usize) -> Vec<Waypoint> {
    let track = &plan.tracks[uav];
    let cmds: Vec<(f64, f64)> = plan
        .decisions
        .iter()
        .filter_map(|d| d.commands.iter().find(|c| c.uav == uav))
        .map(|c| (c.heading_math_rad, c.speed_mps))
        .collect();
    let mut out = vec![Waypoint {
        t_s: plan.time_at(0),
        pos_km: track[0],
        speed_mps: if track.len() > 1 { cmds[0].1 } else { 0.0 },
    }];
    let mut from = 0;
    for k in 1..track.len() {
        let last = k + 1 == track.len();
        let (h, v) = cmds[k - 1];
        let turn = cmds.get(k).is_some_and(|&(h2, v2)| {
            let dh = (h2 - h + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            dh.abs().to_degrees() > TURN_DEG || (v2 - v).abs() > SPEED_CHANGE_MPS
        });
        // Would the leg from the last waypoint straight to the next point leave a
        // track point between them too far off?
        let strays = !last
            && (from + 1..=k).any(|j| {
                segment_distance(track[j], track[from], track[k + 1]) > ROUTE_TOLERANCE_KM
            });
        if turn || last || strays {
            out.push(Waypoint {
                t_s: plan.time_at(k),
                pos_km: track[k],
                speed_mps: v,
            });
            from = k;
        }
    }
    out
}

/// Distance from `p` to the segment `a`–`b`, in their unit.
pub fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 == 0.0 {
        0.0
    } else {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    };
    let (qx, qy) = (a[0] + t * dx - p[0], a[1] + t * dy - p[1]);
    (qx * qx + qy * qy).sqrt()
}
