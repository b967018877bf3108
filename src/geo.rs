//! Plans as GeoJSON (RFC 7946) for map front ends (Leaflet, Mapbox, QGIS): a
//! LineString per UAV track, Points for the starts, the SAM sites and the events with
//! their times, and Polygons for the range rings. The simulator's map is flat km; a
//! geographic origin (the latitude/longitude of the map's (0, 0)) places it on the
//! Earth by a local equirectangular projection on a sphere of the mean Earth radius,
//! good to a few metres over the 100 km map. Pure: no I/O.

use serde_json::{json, Value};

use crate::planner::Plan;
use crate::render::{destroyed_sams, event_markers, rings};
use crate::sim::{Scenario, Situation};

/// Mean Earth radius (IUGG), km.
pub const EARTH_RADIUS_KM: f64 = 6371.0088;

/// Vertices of a range ring polygon (the closing vertex repeats the first).
pub const RING_VERTICES: usize = 72;

/// Latitude/longitude of the map's (0, 0) corner, degrees (WGS 84).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoOrigin {
    lat_deg: f64,
    lon_deg: f64,
}

impl GeoOrigin {
    /// Largest |latitude| accepted: nearer the poles the flat-map projection of a
    /// 100 km square distorts too much (and meridians converge).
    pub const MAX_ABS_LAT_DEG: f64 = 80.0;

    /// Checks an origin: finite, |lat| ≤ 80°, |lon| ≤ 180°. The error says which is wrong.
    pub fn new(lat_deg: f64, lon_deg: f64) -> Result<GeoOrigin, Vec<(&'static str, String)>> {
        let mut errors = Vec::new();
        if !lat_deg.is_finite() || lat_deg.abs() > Self::MAX_ABS_LAT_DEG {
            errors.push((
                "lat_deg",
                format!(
                    "must be a number between -{0} and {0} (got {lat_deg})",
                    Self::MAX_ABS_LAT_DEG
                ),
            ));
        }
        if !lon_deg.is_finite() || lon_deg.abs() > 180.0 {
            errors.push((
                "lon_deg",
                format!("must be a number between -180 and 180 (got {lon_deg})"),
            ));
        }
        if errors.is_empty() {
            Ok(GeoOrigin { lat_deg, lon_deg })
        } else {
            Err(errors)
        }
    }

    /// Latitude, degrees.
    pub fn lat_deg(&self) -> f64 {
        self.lat_deg
    }

    /// Longitude, degrees.
    pub fn lon_deg(&self) -> f64 {
        self.lon_deg
    }

    /// A map point (x east, y north, km) as a GeoJSON position `[lon, lat]`, degrees,
    /// rounded to 1e-7° (about 1 cm). Longitude wraps into [-180, 180].
    pub fn position(&self, p: [f64; 2]) -> [f64; 2] {
        let lat = self.lat_deg + (p[1] / EARTH_RADIUS_KM).to_degrees();
        let lon = self.lon_deg + (p[0] / (EARTH_RADIUS_KM * lat.to_radians().cos())).to_degrees();
        let lon = (lon + 180.0).rem_euclid(360.0) - 180.0;
        [round7(lon), round7(lat)]
    }
}

fn round7(v: f64) -> f64 {
    (v * 1e7).round() / 1e7
}

/// The plan as a GeoJSON FeatureCollection. Every feature's `properties.feature` says
/// what it is: `track`, `start`, `sam`, `event` or `ring`. Polygons are closed and
/// their rings run counter-clockwise (RFC 7946 §3.1.6).
pub fn plan_geojson(
    scenario: &Scenario,
    situation: &Situation,
    plan: &Plan,
    origin: GeoOrigin,
    plan_id: &str,
) -> Value {
    let mut features = Vec::new();
    let feature = |geometry: Value, properties: Value| json!({"type": "Feature", "geometry": geometry, "properties": properties});
    for (i, (track, spec)) in plan.tracks.iter().zip(&scenario.uavs).enumerate() {
        let mut coords: Vec<[f64; 2]> = track.iter().map(|p| origin.position(*p)).collect();
        if coords.len() == 1 {
            // A LineString needs two positions; a unit that never moved gets a
            // zero-length one.
            coords.push(coords[0]);
        }
        let times: Vec<f64> = (0..track.len()).map(|k| k as f64 * scenario.dt_s).collect();
        features.push(feature(
            json!({"type": "LineString", "coordinates": coords}),
            json!({"feature": "track", "uav": i, "role": spec.role.as_str(), "times_s": times}),
        ));
        features.push(feature(
            json!({"type": "Point", "coordinates": origin.position(track[0])}),
            json!({"feature": "start", "uav": i, "role": spec.role.as_str()}),
        ));
    }
    let destroyed = destroyed_sams(plan);
    for (j, p) in situation.sams.iter().enumerate() {
        features.push(feature(
            json!({"type": "Point", "coordinates": origin.position(*p)}),
            json!({"feature": "sam", "sam": j, "destroyed": destroyed.contains(&j)}),
        ));
    }
    for m in event_markers(scenario, situation, plan) {
        features.push(feature(
            json!({"type": "Point", "coordinates": origin.position(m.pos_km)}),
            json!({"feature": "event", "kind": m.kind, "label": m.label, "step": m.step, "time_s": m.time_s}),
        ));
    }
    for r in rings(scenario, situation, plan) {
        let mut ring: Vec<[f64; 2]> = (0..RING_VERTICES)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / RING_VERTICES as f64;
                origin.position([
                    r.centre_km[0] + r.radius_km * a.cos(),
                    r.centre_km[1] + r.radius_km * a.sin(),
                ])
            })
            .collect();
        ring.push(ring[0]);
        let mut props = json!({"feature": "ring", "ring": r.kind.as_str(), "id": r.id(), "radius_km": r.radius_km});
        let owner_key = if r.kind.is_sam() { "sam" } else { "uav" };
        props[owner_key] = json!(r.owner);
        features.push(feature(
            json!({"type": "Polygon", "coordinates": [ring]}),
            props,
        ));
    }
    json!({
        "type": "FeatureCollection",
        "plan_id": plan_id,
        "scenario": scenario.name,
        "outcome": plan.outcome.label(),
        "origin": {"lat_deg": origin.lat_deg, "lon_deg": origin.lon_deg},
        "features": features,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hundred_km_north_is_about_0_9_degrees() {
        let o = GeoOrigin::new(54.0, 10.0).unwrap();
        let [lon, lat] = o.position([0.0, 100.0]);
        assert!((lat - 54.0 - 0.899_322).abs() < 1e-5, "{lat}");
        assert_eq!(lon, 10.0);
        // 100 km east at 54° N is 100 / (R cos 54°) rad of longitude.
        let [lon, lat] = o.position([100.0, 0.0]);
        assert_eq!(lat, 54.0);
        assert!((lon - 10.0 - 1.530_02).abs() < 1e-4, "{lon}");
    }

    #[test]
    fn origin_is_checked() {
        assert!(GeoOrigin::new(f64::NAN, 0.0).is_err());
        assert_eq!(GeoOrigin::new(85.0, 181.0).unwrap_err().len(), 2);
        assert!(GeoOrigin::new(-80.0, -180.0).is_ok());
    }

    #[test]
    fn longitude_wraps_at_the_antimeridian() {
        let o = GeoOrigin::new(0.0, 179.9).unwrap();
        let [lon, _] = o.position([50.0, 0.0]);
        assert!((-180.0..=-179.0).contains(&lon), "{lon}");
    }
}
