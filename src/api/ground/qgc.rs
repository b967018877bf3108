//! QGroundControl's `.plan` file (version 1, "Plan File Format" of QGroundControl's
//! developer guide): its wire types, and a [`GroundMission`] written as one.

use serde::Serialize;

use super::{Firmware, GroundMission, Vehicle, MAV_FRAME_MISSION};

impl GroundMission {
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
                vehicle_type: self.vehicle.mav_type(),
                cruise_speed: self.cruise_speed_mps,
                hover_speed: match self.vehicle {
                    Vehicle::FixedWing => 5.0,
                    Vehicle::Multirotor => self.cruise_speed_mps,
                },
                global_plan_altitude_mode: 1,
                planned_home_position: [self.home[0], self.home[1], 0.0],
                items,
            },
            geo_fence: QgcGeoFence {
                circles: self
                    .threats
                    .iter()
                    .map(|&(center, radius)| QgcFenceCircle {
                        circle: QgcCircle { center, radius },
                        inclusion: false,
                        version: 1,
                    })
                    .collect(),
                polygons: vec![QgcFencePolygon {
                    inclusion: true,
                    polygon: self.map.to_vec(),
                    version: 1,
                }],
                version: 2,
            },
            rally_points: QgcRallyPoints {
                points: Vec::new(),
                version: 2,
            },
        }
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
    /// The threats and the map: an exclusion circle per live SAM, an inclusion polygon
    /// of the map's square.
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
    /// `MAV_TYPE`: fixed wing (1) under flight limits, else a multirotor (2).
    #[serde(rename = "vehicleType")]
    pub vehicle_type: u8,
    /// Speed of the first leg, m/s.
    #[serde(rename = "cruiseSpeed")]
    pub cruise_speed: f64,
    /// Required by the format: a multirotor's first-leg speed (a fixed wing does not
    /// hover: 5).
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

/// The geofence of a `.plan` (QGroundControl's `GeoFenceController`, version 2).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct QgcGeoFence {
    /// An exclusion circle per SAM alive when the plan starts, at its unjammed range.
    pub circles: Vec<QgcFenceCircle>,
    /// The map's square, as an inclusion polygon.
    pub polygons: Vec<QgcFencePolygon>,
    /// Geofence version: 2.
    pub version: u32,
}

/// A geofence circle (`QGCFenceCircle`, version 1).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct QgcFenceCircle {
    /// Its centre and radius.
    pub circle: QgcCircle,
    /// `false`: the vehicle must stay out.
    pub inclusion: bool,
    /// Circle version: 1.
    pub version: u32,
}

/// A circle: centre `[lat, lon]`, degrees, and radius, m.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct QgcCircle {
    /// `[lat, lon]`, degrees.
    #[schema(value_type = Vec<f64>, min_items = 2, max_items = 2)]
    pub center: [f64; 2],
    /// Radius, m.
    pub radius: f64,
}

/// A geofence polygon (`QGCFencePolygon`, version 1).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct QgcFencePolygon {
    /// `true`: the vehicle must stay in.
    pub inclusion: bool,
    /// Its vertices, `[lat, lon]`, degrees.
    #[schema(value_type = Vec<Vec<f64>>)]
    pub polygon: Vec<[f64; 2]>,
    /// Polygon version: 1.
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
