//! A UAV's plan as the files ground stations and autopilots load: QGroundControl's
//! `.plan` (JSON) and MAVLink's plain-text waypoint list (`QGC WPL 110`, read by
//! QGroundControl, Mission Planner, MAVProxy and pymavlink). Both carry the same
//! mission items, built once here: the home position at the UAV's start, an optional
//! takeoff, then its flyable [`route`](route::route) — a speed change where the speed
//! changes, a timed loiter where the plan holds, a waypoint at each leg's end, in the
//! frame "relative altitude" at the UAV's altitude — and the mission's end ([`End`]:
//! return to launch, or an unlimited loiter through the last point).
//!
//! The vehicle follows the flight model: a scenario with flight limits is flown by a
//! fixed wing (`MAV_TYPE_FIXED_WING`, speed changes as airspeed, as QGroundControl
//! writes them for fixed wings), one without by a multirotor (`MAV_TYPE_QUADROTOR`,
//! ground speed), which can fly the slow legs and holds such a plan has. The `.plan`
//! carries the threats as its geofence: an exclusion circle per live SAM at its
//! unjammed range, inside an inclusion polygon of the map's square.
//! Pure: no I/O.

use serde::{Deserialize, Serialize};

mod ending;
mod file_options;
mod qgc;
pub mod route;
mod wpl;
pub use ending::MissionEnd;
pub use file_options::FileOptions;
pub use qgc::{
    QgcCircle, QgcFenceCircle, QgcFencePolygon, QgcGeoFence, QgcItem, QgcMission, QgcPlan,
    QgcRallyPoints,
};

use super::plan::Placement;
use crate::geo::GeoOrigin;
use crate::planner::geometry::{ACCEPTANCE_RADIUS_M, SPEED_CHANGE_MPS};
use crate::planner::Plan;
use crate::sim::scenario::G_MPS2;
use crate::sim::{Mission, Outcome, UavRole};

/// `MAV_CMD_NAV_WAYPOINT`: fly to a position.
pub const MAV_CMD_NAV_WAYPOINT: u16 = 16;
/// `MAV_CMD_DO_CHANGE_SPEED`: set the speed of the next legs.
pub const MAV_CMD_DO_CHANGE_SPEED: u16 = 178;
/// `MAV_CMD_NAV_LOITER_UNLIM`: circle a point until told otherwise.
pub const MAV_CMD_NAV_LOITER_UNLIM: u16 = 17;
/// `MAV_CMD_NAV_LOITER_TIME`: circle a point for a time, then go on.
pub const MAV_CMD_NAV_LOITER_TIME: u16 = 19;
/// `MAV_CMD_NAV_TAKEOFF`: climb out from home.
pub const MAV_CMD_NAV_TAKEOFF: u16 = 22;
/// A fixed wing's takeoff pitch, degrees (param 1 of its takeoff; QGroundControl's
/// default).
pub const TAKEOFF_PITCH_DEG: f64 = 15.0;
/// `MAV_CMD_NAV_RETURN_TO_LAUNCH`: fly home.
pub const MAV_CMD_NAV_RETURN_TO_LAUNCH: u16 = 20;
/// `MAV_FRAME_GLOBAL`: latitude, longitude, altitude above mean sea level (the home
/// line of a WPL file).
pub const MAV_FRAME_GLOBAL: u8 = 0;
/// `MAV_FRAME_MISSION`: an item with no position (commands such as a speed change).
pub const MAV_FRAME_MISSION: u8 = 2;
/// `MAV_FRAME_GLOBAL_RELATIVE_ALT`: latitude, longitude, altitude above home.
pub const MAV_FRAME_GLOBAL_RELATIVE_ALT: u8 = 3;
/// `MAV_TYPE_FIXED_WING`.
pub const MAV_TYPE_FIXED_WING: u8 = 1;
/// `MAV_TYPE_QUADROTOR`.
pub const MAV_TYPE_QUADROTOR: u8 = 2;
/// `SPEED_TYPE_AIRSPEED` (param 1 of a speed change): what QGroundControl writes for a
/// fixed wing (`SpeedSection`), and what ArduPlane takes as a target (a ground speed
/// there is a floor, `min_groundspeed`). The simulator has no wind, so the planned
/// speed over the ground is the airspeed.
pub const SPEED_TYPE_AIRSPEED: f64 = 0.0;
/// `SPEED_TYPE_GROUNDSPEED`: a multirotor's speed.
pub const SPEED_TYPE_GROUNDSPEED: f64 = 1.0;

/// The vehicle a mission is written for, from the scenario's flight model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vehicle {
    /// A scenario with flight limits: every leg is flown above the stall speed.
    FixedWing,
    /// A scenario without them: legs as slow as a hold, which only a vehicle that
    /// can hover flies as planned.
    Multirotor,
}

impl Vehicle {
    /// The vehicle of `mission`'s scenario.
    pub fn of(mission: &Mission) -> Vehicle {
        if mission.scenario().flight.is_some() {
            Vehicle::FixedWing
        } else {
            Vehicle::Multirotor
        }
    }

    /// `MAV_TYPE`.
    pub fn mav_type(self) -> u8 {
        match self {
            Vehicle::FixedWing => MAV_TYPE_FIXED_WING,
            Vehicle::Multirotor => MAV_TYPE_QUADROTOR,
        }
    }

    /// Param 1 of its speed changes.
    pub fn speed_type(self) -> f64 {
        match self {
            Vehicle::FixedWing => SPEED_TYPE_AIRSPEED,
            Vehicle::Multirotor => SPEED_TYPE_GROUNDSPEED,
        }
    }

    /// Its speed change to `speed_mps` (throttle unchanged, absolute).
    fn speed_change(self, speed_mps: f64) -> MissionItem {
        MissionItem {
            command: MAV_CMD_DO_CHANGE_SPEED,
            frame: MAV_FRAME_MISSION,
            params: [
                Some(self.speed_type()),
                Some(speed_mps),
                Some(-1.0),
                Some(0.0),
            ],
            lat_deg: 0.0,
            lon_deg: 0.0,
            alt_m: 0.0,
        }
    }

    /// Param 1 of its takeoff: a fixed wing climbs out at its takeoff pitch, a
    /// multirotor straight up.
    fn takeoff_pitch_deg(self) -> f64 {
        match self {
            Vehicle::FixedWing => TAKEOFF_PITCH_DEG,
            Vehicle::Multirotor => 0.0,
        }
    }
}

/// The radius a vehicle under `mission`'s flight model circles at `speed_mps`: a
/// fixed wing's turn at its steepest bank (at least `floor_m`); a multirotor holds
/// within `floor_m`.
fn loiter_radius_m(mission: &Mission, speed_mps: f64, floor_m: f64) -> f64 {
    match &mission.scenario().flight {
        Some(f) => turn_radius_m(speed_mps.max(f.min_speed_mps), f.max_bank_deg).max(floor_m),
        None => floor_m,
    }
    .round()
}

/// A route's last leg, km, and its speed: where an end item starts from.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LastLeg {
    from: [f64; 2],
    to: [f64; 2],
    speed_mps: f64,
}

/// How a UAV's mission ends after its last waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum End {
    /// `NAV_RETURN_TO_LAUNCH`: fly home (the default for fighters and jammers).
    Rtl,
    /// `NAV_LOITER_UNLIM` at the last point (the default for a decoy, whose plan ends
    /// where it expects to be lost: the operator sees it circle there).
    Loiter,
    /// No end item: the vehicle does what its firmware does at a mission's end.
    None,
}

impl End {
    /// The item that ends a mission whose last point is `at` (`[lat, lon]`), reached
    /// at `speed_mps`, at `alt_m` above home; none for [`End::None`].
    fn item(
        self,
        mission: &Mission,
        origin: GeoOrigin,
        last: LastLeg,
        alt_m: f64,
        floor_m: f64,
    ) -> Option<MissionItem> {
        match self {
            End::Rtl => Some(MissionItem {
                command: MAV_CMD_NAV_RETURN_TO_LAUNCH,
                frame: MAV_FRAME_MISSION,
                params: [Some(0.0); 4],
                lat_deg: 0.0,
                lon_deg: 0.0,
                alt_m: 0.0,
            }),
            End::Loiter => {
                // A fixed wing circles at its last speed and steepest bank, at least
                // the acceptance radius wide; a multirotor holds within it.
                let radius = loiter_radius_m(mission, last.speed_mps, floor_m);
                // The circle passes through the last point, ahead of the UAV: an
                // autopilot starts circling once within the radius of the centre, so
                // a circle centred on the point would turn away a radius before it
                // (a decoy would never reach where the plan has it draw fire).
                let (dx, dy) = (last.to[0] - last.from[0], last.to[1] - last.from[1]);
                let len = dx.hypot(dy);
                let centre = if len > 0.0 {
                    let k = radius / 1e3 / len;
                    [last.to[0] + k * dx, last.to[1] + k * dy]
                } else {
                    last.to
                };
                let [lon, lat] = origin.position(centre);
                Some(MissionItem {
                    command: MAV_CMD_NAV_LOITER_UNLIM,
                    frame: MAV_FRAME_GLOBAL_RELATIVE_ALT,
                    // Params 1–2 unused, radius (clockwise), yaw unchanged.
                    params: [Some(0.0), Some(0.0), Some(radius), None],
                    lat_deg: lat,
                    lon_deg: lon,
                    alt_m,
                })
            }
            End::None => None,
        }
    }

    /// The default end of a UAV of `role`.
    pub fn default_for(role: UavRole) -> End {
        match role {
            UavRole::Decoy => End::Loiter,
            _ => End::Rtl,
        }
    }
}

/// The autopilot firmware a `.plan` is written for (`MAV_AUTOPILOT`).
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    utoipa::ToSchema,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Firmware {
    /// PX4 (`MAV_AUTOPILOT_PX4`, 12).
    #[default]
    Px4,
    /// ArduPilot (`MAV_AUTOPILOT_ARDUPILOTMEGA`, 3).
    Ardupilot,
}

impl Firmware {
    /// The `MAV_AUTOPILOT` value.
    pub fn mav_autopilot(self) -> u8 {
        match self {
            Firmware::Px4 => 12,
            Firmware::Ardupilot => 3,
        }
    }
}

/// One MAVLink mission item (`MISSION_ITEM`): what both file forms write.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionItem {
    /// `MAV_CMD`.
    pub command: u16,
    /// `MAV_FRAME`.
    pub frame: u8,
    /// Params 1–4 (`None` is "unset": NaN on the wire, `null` in a `.plan`).
    pub params: [Option<f64>; 4],
    /// Latitude, degrees (0 for items with no position).
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Altitude, m (above home in frame 3).
    pub alt_m: f64,
}

/// A UAV's mission for a ground station.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundMission {
    /// The UAV's index.
    pub uav: usize,
    /// Its role.
    pub role: &'static str,
    /// Home: the UAV's start, `[lat, lon]`, degrees.
    pub home: [f64; 2],
    /// The speed of the first leg, m/s (the `.plan`'s `cruiseSpeed`).
    pub cruise_speed_mps: f64,
    /// The vehicle the file is for.
    pub vehicle: Vehicle,
    /// How the mission ends, where and why.
    pub end: MissionEnd,
    /// The items, in order.
    pub items: Vec<MissionItem>,
    /// Each SAM alive when the plan starts: its centre `[lat, lon]` and its unjammed
    /// range, m.
    pub threats: Vec<([f64; 2], f64)>,
    /// The map's square, `[lat, lon]` corners counter-clockwise from the origin.
    pub map: [[f64; 2]; 4],
}

/// The map's square, `[lat, lon]` corners counter-clockwise from the origin.
fn map_corners(mission: &Mission, origin: GeoOrigin) -> [[f64; 2]; 4] {
    let l = mission.scenario().map_size_km;
    [[0.0, 0.0], [l, 0.0], [l, l], [0.0, l]].map(|p| {
        let [lon, lat] = origin.position(p);
        [lat, lon]
    })
}

/// Each SAM alive when `mission`'s plan starts: its centre `[lat, lon]` and its
/// unjammed range, m.
fn threats(mission: &Mission, origin: GeoOrigin) -> Vec<([f64; 2], f64)> {
    let sc = mission.scenario();
    let live = |j: usize| mission.resumed().is_none_or(|s| s.sams[j].alive);
    (0..sc.sams.len())
        .filter(|&j| live(j))
        .map(|j| {
            let [lon, lat] = origin.position(mission.situation().sams[j]);
            ([lat, lon], sc.sams[j].range_km * 1000.0)
        })
        .collect()
}

/// The radius of a coordinated turn at `speed_mps` and `bank_deg`, m.
pub fn turn_radius_m(speed_mps: f64, bank_deg: f64) -> f64 {
    speed_mps * speed_mps / (G_MPS2 * bank_deg.to_radians().tan())
}

impl GroundMission {
    /// UAV `uav`'s part of `plan`, placed by `origin` at `place`'s altitude: its
    /// flyable [`route`](route::route) (no leg shorter than the acceptance radius,
    /// the plan's timing kept by leg speeds and holds), as a speed change before any
    /// leg whose speed differs by more than [`SPEED_CHANGE_MPS`] from the speed last
    /// set, a `NAV_LOITER_TIME` at a leg's start for its hold (leaving toward the next
    /// leg), a waypoint at each leg's end, then the end item.
    pub fn new(
        mission: &Mission,
        plan: &Plan,
        origin: GeoOrigin,
        place: &Placement,
        uav: usize,
        opts: FileOptions,
    ) -> GroundMission {
        let accept_m = opts.acceptance_radius_m;
        let route = route::route(plan, uav, mission.scenario().flight.as_ref(), accept_m);
        // To the decimetre: what an autopilot holds, and a number a file prints short.
        let alt_m = (place.altitude_m(uav) * 10.0).round() / 10.0;
        let [lon0, lat0] = origin.position(route.start);
        let home = opts.home.unwrap_or([lat0, lon0]);
        let vehicle = Vehicle::of(mission);
        let at = |p: [f64; 2], command: u16, params: [Option<f64>; 4]| {
            let [lon, lat] = origin.position(p);
            MissionItem {
                command,
                frame: MAV_FRAME_GLOBAL_RELATIVE_ALT,
                params,
                lat_deg: lat,
                lon_deg: lon,
                alt_m,
            }
        };
        let mut items = Vec::with_capacity(2 * route.legs.len() + 3);
        let to_start = at(
            route.start,
            MAV_CMD_NAV_WAYPOINT,
            [Some(0.0), Some(accept_m), Some(0.0), None],
        );
        items.extend(opts.opening(vehicle, home, [lat0, lon0], to_start));
        let mut current: Option<f64> = None;
        let (mut before, mut from) = (route.start, route.start);
        for leg in &route.legs {
            if leg.hold_s > 0.0 {
                let radius = loiter_radius_m(mission, current.unwrap_or(leg.speed_mps), accept_m);
                // Time, s (0.1), heading required to leave (toward the next leg),
                // radius (clockwise), exit where the circle meets the next leg (0).
                let time = (leg.hold_s * 10.0).round() / 10.0;
                let params = [Some(time), Some(1.0), Some(radius), Some(0.0)];
                items.push(at(from, MAV_CMD_NAV_LOITER_TIME, params));
            }
            if current.is_none_or(|v| (v - leg.speed_mps).abs() > SPEED_CHANGE_MPS) {
                items.push(vehicle.speed_change(leg.speed_mps));
                current = Some(leg.speed_mps);
            }
            // Hold 0 s, acceptance radius, pass through (0), yaw unchanged.
            let params = [Some(0.0), Some(accept_m), Some(0.0), None];
            items.push(at(leg.to, MAV_CMD_NAV_WAYPOINT, params));
            before = from;
            from = leg.to;
        }
        let role = mission.scenario().uavs[uav].role;
        let end = opts.end.unwrap_or(End::default_for(role));
        let last = LastLeg {
            from: before,
            to: from,
            speed_mps: current.unwrap_or(0.0),
        };
        items.extend(end.item(mission, origin, last, alt_m, accept_m));
        let [lon_end, lat_end] = origin.position(from);
        let t_end = route.legs.last().map_or(route.t0_s, |l| l.t_s);
        GroundMission {
            uav,
            role: role.as_str(),
            home,
            cruise_speed_mps: route.legs.first().map_or(0.0, |l| l.speed_mps),
            vehicle,
            end: MissionEnd::new(plan, uav, end, [lat_end, lon_end], t_end),
            items,
            threats: threats(mission, origin),
            map: map_corners(mission, origin),
        }
    }

    /// The extension of a file of a plan with `outcome`: `ext`, or for a plan that does
    /// not succeed `<status>.<ext>` (`truncated.plan`), so the file says so.
    pub fn marked_ext(outcome: &Outcome, ext: &str) -> String {
        if outcome.is_success() {
            ext.to_string()
        } else {
            format!("{}.{ext}", outcome.status().as_str())
        }
    }

    /// The file name a download of this mission gets: `<plan id>-uav<i>-<role>.<ext>`.
    pub fn file_name(&self, plan_id: &str, ext: &str) -> String {
        let id: String = plan_id
            .chars()
            .filter(char::is_ascii_alphanumeric)
            .take(16)
            .collect();
        format!("sead-{id}-uav{}-{}.{ext}", self.uav, self.role)
    }
}

/// Which UAV a ground-station file is for: its index, or its role's name.
pub fn uav_index(mission: &Mission, which: Option<&str>) -> Result<usize, String> {
    let uavs = &mission.scenario().uavs;
    let Some(w) = which else { return Ok(0) };
    if let Ok(i) = w.parse::<usize>() {
        return if i < uavs.len() {
            Ok(i)
        } else {
            Err(format!(
                "`uav`: index {i} is out of range (this scenario has {} UAVs)",
                uavs.len()
            ))
        };
    }
    uavs.iter()
        .position(|u| u.role.as_str() == w)
        .ok_or_else(|| {
            let roles: Vec<String> = (0..uavs.len())
                .map(|i| format!("{i} or {}", uavs[i].role.as_str()))
                .collect();
            // A bad value is echoed, but not at any length.
            let shown: String = w.chars().take(40).collect();
            let more = if shown.len() < w.len() { "…" } else { "" };
            format!(
                "`uav`: no UAV {shown:?}{more} in this scenario: give {}",
                roles.join(", ")
            )
        })
}
