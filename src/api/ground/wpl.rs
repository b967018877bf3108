//! MAVLink's plain-text waypoint file (`QGC WPL 110`), read by QGroundControl,
//! Mission Planner, MAVProxy and pymavlink: a [`GroundMission`] written as one.

use super::{GroundMission, MissionItem, MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL};

impl GroundMission {
    /// The MAVLink plain-text form: `QGC WPL 110`, then one tab-separated line per
    /// item (index, current, frame, command, params 1–4, latitude, longitude,
    /// altitude, autocontinue), line 0 the home position in `MAV_FRAME_GLOBAL`; an
    /// unset param is `nan`.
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
            // Unset is NaN, as in the `.plan` and on the wire (a yaw left as it is),
            // spelled as MAVProxy writes it.
            let p = it
                .params
                .map(|v| v.map_or_else(|| "nan".to_string(), |v| v.to_string()));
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
}
