//! What a ground-station file's request chooses beyond the plan: how the mission ends,
//! the waypoints' acceptance radius, a takeoff and the home position, and the items
//! those put before the route.

use super::{
    End, MissionItem, Vehicle, ACCEPTANCE_RADIUS_M, MAV_CMD_NAV_TAKEOFF,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
};

/// What a ground-station file's request chooses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FileOptions {
    /// How the mission ends (`None`: the role's default, [`End::default_for`]).
    pub end: Option<End>,
    /// Acceptance radius of every waypoint, m; no leg is shorter.
    pub acceptance_radius_m: f64,
    /// A takeoff at home to this altitude first, m above home (`None`: the mission
    /// starts in the air, where the plan starts).
    pub takeoff_alt_m: Option<f64>,
    /// Home, `[lat, lon]` degrees: the launch point, where a return to launch goes and
    /// a takeoff starts (`None`: where the plan starts; on a re-plan from a state, the
    /// UAV's position then).
    pub home: Option<[f64; 2]>,
}

impl FileOptions {
    /// The items before the route: the takeoff at `home` if asked, then — after a
    /// takeoff, or from a home away from the plan's `start` — `to_start`, the
    /// waypoint where the plan starts: the legs' speeds and times count from there.
    pub(super) fn opening(
        &self,
        vehicle: Vehicle,
        home: [f64; 2],
        start: [f64; 2],
        to_start: MissionItem,
    ) -> Vec<MissionItem> {
        let mut out = Vec::new();
        if let Some(h) = self.takeoff_alt_m {
            out.push(MissionItem {
                command: MAV_CMD_NAV_TAKEOFF,
                frame: MAV_FRAME_GLOBAL_RELATIVE_ALT,
                params: [
                    Some(vehicle.takeoff_pitch_deg()),
                    Some(0.0),
                    Some(0.0),
                    None,
                ],
                lat_deg: home[0],
                lon_deg: home[1],
                alt_m: (h * 10.0).round() / 10.0,
            });
        }
        if self.takeoff_alt_m.is_some() || home != start {
            out.push(to_start);
        }
        out
    }
}

impl Default for FileOptions {
    fn default() -> FileOptions {
        FileOptions {
            end: None,
            acceptance_radius_m: ACCEPTANCE_RADIUS_M,
            takeoff_alt_m: None,
            home: None,
        }
    }
}
