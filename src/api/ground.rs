//! A UAV's plan as the files ground stations and autopilots load: QGroundControl's
//! `.plan` (JSON) and MAVLink's plain-text waypoint list (`QGC WPL 110`, read by
//! QGroundControl, Mission Planner, MAVProxy and pymavlink). Both carry the same
//! mission items, built once here: the home position at the UAV's start, a speed
//! change where the planned speed changes, and a waypoint per turn point of
//! [`waypoints`], in the frame "relative altitude" at the UAV's altitude.
//! Pure: no I/O.

use serde::{Deserialize, Serialize};

use super::plan::Placement;
use crate::geo::GeoOrigin;
use crate::planner::geometry::{waypoints, ACCEPTANCE_RADIUS_M, SPEED_CHANGE_MPS};
use crate::planner::Plan;
use crate::sim::Mission;

/// `MAV_CMD_NAV_WAYPOINT`: fly to a position.
pub const MAV_CMD_NAV_WAYPOINT: u16 = 16;
/// `MAV_CMD_DO_CHANGE_SPEED`: set the speed of the next legs.
pub const MAV_CMD_DO_CHANGE_SPEED: u16 = 178;
/// `MAV_FRAME_GLOBAL`: latitude, longitude, altitude above mean sea level (the home
/// line of a WPL file).
pub const MAV_FRAME_GLOBAL: u8 = 0;
/// `MAV_FRAME_MISSION`: an item with no position (commands such as a speed change).
pub const MAV_FRAME_MISSION: u8 = 2;
/// `MAV_FRAME_GLOBAL_RELATIVE_ALT`: latitude, longitude, altitude above home.
pub const MAV_FRAME_GLOBAL_RELATIVE_ALT: u8 = 3;
/// `MAV_TYPE_FIXED_WING`.
pub const MAV_TYPE_FIXED_WING: u8 = 1;
/// `SPEED_TYPE_GROUNDSPEED` (param 1 of a speed change): the simulator's speeds are
/// over the ground.
pub const SPEED_TYPE_GROUNDSPEED: f64 = 1.0;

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
    /// The items, in order.
    pub items: Vec<MissionItem>,
}

impl GroundMission {
    /// UAV `uav`'s part of `plan`, placed by `origin` at `place`'s altitude: a speed
    /// change first, then each turn point after the start as a waypoint accepted
    /// within [`ACCEPTANCE_RADIUS_M`], with a speed change before any leg whose speed
    /// differs by more than [`SPEED_CHANGE_MPS`] from the speed last set.
    pub fn new(
        mission: &Mission,
        plan: &Plan,
        origin: GeoOrigin,
        place: &Placement,
        uav: usize,
    ) -> GroundMission {
        let route = waypoints(plan, uav);
        let alt_m = place.altitude_m(uav);
        let [lon0, lat0] = origin.position(route[0].pos_km);
        let speed = |v: f64| MissionItem {
            command: MAV_CMD_DO_CHANGE_SPEED,
            frame: MAV_FRAME_MISSION,
            params: [Some(SPEED_TYPE_GROUNDSPEED), Some(v), Some(-1.0), Some(0.0)],
            lat_deg: 0.0,
            lon_deg: 0.0,
            alt_m: 0.0,
        };
        let mut items = Vec::with_capacity(route.len() + 1);
        let mut current: Option<f64> = None;
        for w in route.iter().skip(1) {
            if current.is_none_or(|v| (v - w.speed_mps).abs() > SPEED_CHANGE_MPS) {
                items.push(speed(w.speed_mps));
                current = Some(w.speed_mps);
            }
            let [lon, lat] = origin.position(w.pos_km);
            items.push(MissionItem {
                command: MAV_CMD_NAV_WAYPOINT,
                frame: MAV_FRAME_GLOBAL_RELATIVE_ALT,
                // Hold 0 s, acceptance radius, pass through (0), yaw unchanged.
                params: [Some(0.0), Some(ACCEPTANCE_RADIUS_M), Some(0.0), None],
                lat_deg: lat,
                lon_deg: lon,
                alt_m,
            });
        }
        GroundMission {
            uav,
            role: mission.scenario().uavs[uav].role.as_str(),
            home: [lat0, lon0],
            cruise_speed_mps: route[0].speed_mps,
            items,
        }
    }

    /// The MAVLink plain-text form: `QGC WPL 110`, then one tab-separated line per
    /// item (index, current, frame, command, params 1–4, latitude, longitude,
    /// altitude, autocontinue), line 0 the home position in `MAV_FRAME_GLOBAL`.
    pub fn to_wpl(&self) -> String {
        let mut out = String::from("QGC WPL 110\n");
        let home = MissionItem {
            command: MAV_CMD_NAV_WAYPOINT,
            frame: MAV_FRAME_GLOBAL,
            params: [Some(0.0); 4],
            lat_deg: self.home[0],
            lon_deg: self.home[1],
            alt_m: 0.0,
        };
        for (i, it) in std::iter::once(&home).chain(&self.items).enumerate() {
            let p = it.params.map(|v| v.unwrap_or(0.0));
            out.push_str(&format!(
                "{i}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{:.7}\t{:.7}\t{}\t1\n",
                u8::from(i == 0),
                it.frame,
                it.command,
                p[0],
                p[1],
                p[2],
                p[3],
                it.lat_deg,
                it.lon_deg,
                it.alt_m
            ));
        }
        out
    }

    /// The QGroundControl `.plan` form, for `firmware`.
    pub fn to_qgc(&self, firmware: Firmware) -> QgcPlan {
        let items = self
            .items
            .iter()
            .enumerate()
            .map(|(k, it)| {
                let positioned = it.frame != MAV_FRAME_MISSION;
                QgcItem {
                    kind: "SimpleItem",
                    auto_continue: true,
                    command: it.command,
                    do_jump_id: k as u32 + 1,
                    frame: it.frame,
                    params: [
                        it.params[0],
                        it.params[1],
                        it.params[2],
                        it.params[3],
                        Some(it.lat_deg),
                        Some(it.lon_deg),
                        Some(it.alt_m),
                    ],
                    altitude: positioned.then_some(it.alt_m),
                    altitude_mode: positioned.then_some(1),
                    amsl_alt_above_terrain: positioned.then_some(None),
                }
            })
            .collect();
        QgcPlan {
            file_type: "Plan",
            version: 1,
            ground_station: "QGroundControl",
            mission: QgcMission {
                version: 2,
                firmware_type: firmware.mav_autopilot(),
                vehicle_type: MAV_TYPE_FIXED_WING,
                cruise_speed: self.cruise_speed_mps,
                hover_speed: 5.0,
                global_plan_altitude_mode: 1,
                planned_home_position: [self.home[0], self.home[1], 0.0],
                items,
            },
            geo_fence: QgcGeoFence {
                circles: Vec::new(),
                polygons: Vec::new(),
                version: 2,
            },
            rally_points: QgcRallyPoints {
                points: Vec::new(),
                version: 2,
            },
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

/// A QGroundControl plan file (version 1), as QGroundControl's documentation
/// describes it ("Plan File Format").
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct QgcPlan {
    /// Always `Plan`.
    #[serde(rename = "fileType")]
    pub file_type: &'static str,
    /// File format version: 1.
    pub version: u32,
    /// The writer's name; QGroundControl writes its own.
    #[serde(rename = "groundStation")]
    pub ground_station: &'static str,
    /// The mission.
    pub mission: QgcMission,
    /// An empty geofence.
    #[serde(rename = "geoFence")]
    pub geo_fence: QgcGeoFence,
    /// No rally points.
    #[serde(rename = "rallyPoints")]
    pub rally_points: QgcRallyPoints,
}

/// The `mission` object of a `.plan`.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct QgcMission {
    /// Mission object version: 2.
    pub version: u32,
    /// `MAV_AUTOPILOT` of the firmware.
    #[serde(rename = "firmwareType")]
    pub firmware_type: u8,
    /// `MAV_TYPE`: fixed wing.
    #[serde(rename = "vehicleType")]
    pub vehicle_type: u8,
    /// Speed of the first leg, m/s.
    #[serde(rename = "cruiseSpeed")]
    pub cruise_speed: f64,
    /// Required by the format; a fixed wing does not hover.
    #[serde(rename = "hoverSpeed")]
    pub hover_speed: f64,
    /// 1: altitudes relative to home.
    #[serde(rename = "globalPlanAltitudeMode")]
    pub global_plan_altitude_mode: u8,
    /// Home `[lat, lon, altitude AMSL]`: the UAV's start (AMSL unknown to the
    /// planner: 0).
    #[serde(rename = "plannedHomePosition")]
    #[schema(value_type = Vec<f64>, min_items = 3, max_items = 3)]
    pub planned_home_position: [f64; 3],
    /// The items.
    pub items: Vec<QgcItem>,
}

/// A `SimpleItem`: one MAVLink mission item.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct QgcItem {
    /// Always `SimpleItem`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// Continue to the next item.
    #[serde(rename = "autoContinue")]
    pub auto_continue: bool,
    /// `MAV_CMD`.
    pub command: u16,
    /// Sequence number from 1.
    #[serde(rename = "doJumpId")]
    pub do_jump_id: u32,
    /// `MAV_FRAME`.
    pub frame: u8,
    /// Params 1–7 (5–7: latitude, longitude, altitude); `null` is unset.
    #[schema(value_type = Vec<Option<f64>>, min_items = 7, max_items = 7)]
    pub params: [Option<f64>; 7],
    /// For positioned items: the altitude, m (how QGroundControl shows it).
    #[serde(rename = "Altitude", skip_serializing_if = "Option::is_none")]
    pub altitude: Option<f64>,
    /// For positioned items: 1, relative to home.
    #[serde(rename = "AltitudeMode", skip_serializing_if = "Option::is_none")]
    pub altitude_mode: Option<u8>,
    /// For positioned items: `null`, not terrain-following (absent on the others).
    #[serde(
        rename = "AMSLAltAboveTerrain",
        skip_serializing_if = "Option::is_none"
    )]
    #[schema(value_type = Option<f64>)]
    pub amsl_alt_above_terrain: Option<Option<f64>>,
}

/// An empty geofence.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct QgcGeoFence {
    /// No circles.
    pub circles: Vec<serde_json::Value>,
    /// No polygons.
    pub polygons: Vec<serde_json::Value>,
    /// Geofence version: 2.
    pub version: u32,
}

/// No rally points.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct QgcRallyPoints {
    /// None.
    pub points: Vec<serde_json::Value>,
    /// Rally points version: 2.
    pub version: u32,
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
