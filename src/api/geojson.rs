//! The plan as GeoJSON (RFC 7946) for map front ends (Leaflet, Mapbox, QGIS): a
//! `LineString` per UAV track, `Point`s for the starts, the SAM sites and the milestone
//! events with their times, and a `Polygon` per range ring. Typed serde structs, so
//! the OpenAPI schema is the output's own and the two cannot drift.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::antimeridian::{split_line, split_ring};
use super::plan::{GeoOriginDto, OutcomeDto};
use crate::geo::{GeoOrigin, StartTime};
use crate::planner::geometry::{destroyed_sams, event_position, rings};
use crate::planner::Plan;
use crate::sim::Mission;

/// Vertices of a range ring polygon (the closing vertex repeats the first).
pub const RING_VERTICES: usize = 72;

/// A GeoJSON position: `[longitude, latitude]`, degrees.
pub type Position = [f64; 2];

/// A GeoJSON FeatureCollection of a plan (`application/geo+json`). Besides `features`
/// it carries the plan's id, scenario, outcome (the same object as the JSON answer's)
/// and origin as foreign members.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "type": "FeatureCollection",
    "plan_id": "6a40222bd278d924ec31cecfac1ff9de",
    "scenario": "fighter-jammer",
    "outcome": {"status": "success", "reason": null, "uav": null, "by_sam": null},
    "origin": {"lat_deg": 54.3, "lon_deg": 10.1},
    "features": [
        {"type": "Feature", "geometry": {"type": "LineString", "coordinates": [[10.7219032, 54.6597281], [10.7325797, 54.6663213]]},
         "properties": {"feature": "track", "uav": 0, "role": "fighter", "t_s": [0.0, 4.0]}},
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [11.3549424, 55.0194563]},
         "properties": {"feature": "event", "kind": "sam_destroyed", "caption": "SAM destroyed", "label": "SAM 0 destroyed by the fighter", "step": 37, "t_s": 148.0}}
    ]
}))]
pub struct PlanGeoJson {
    /// Always `FeatureCollection`.
    #[serde(rename = "type")]
    #[schema(value_type = String, example = "FeatureCollection")]
    pub kind: FeatureCollectionTag,
    /// The plan's id, as in the JSON form.
    pub plan_id: String,
    /// Scenario.
    pub scenario: String,
    /// How the mission ended, as in the JSON form.
    pub outcome: OutcomeDto,
    /// The origin used.
    pub origin: GeoOriginDto,
    /// The features.
    pub features: Vec<Feature>,
}

/// The tag `"FeatureCollection"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum FeatureCollectionTag {
    /// The only value.
    #[default]
    FeatureCollection,
}

/// The tag `"Feature"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum FeatureTag {
    /// The only value.
    #[default]
    Feature,
}

/// A GeoJSON Feature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Feature {
    /// Always `Feature`.
    #[serde(rename = "type")]
    #[schema(value_type = String, example = "Feature")]
    pub kind: FeatureTag,
    /// Where.
    pub geometry: Geometry,
    /// What: `properties.feature` is `track`, `start`, `sam`, `event` or `ring`.
    pub properties: Properties,
}

/// A GeoJSON geometry of the kinds a plan uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "type")]
pub enum Geometry {
    /// One position.
    Point {
        /// `[lon, lat]`.
        #[schema(value_type = Vec<f64>)]
        coordinates: Position,
    },
    /// A line through two or more positions.
    LineString {
        /// `[[lon, lat], …]`.
        #[schema(value_type = Vec<Vec<f64>>)]
        coordinates: Vec<Position>,
    },
    /// A polygon: one closed, counter-clockwise exterior ring.
    Polygon {
        /// `[[[lon, lat], …]]`.
        #[schema(value_type = Vec<Vec<Vec<f64>>>)]
        coordinates: Vec<Vec<Position>>,
    },
    /// A line cut at the antimeridian (RFC 7946 §3.1.9): its parts, each on one side.
    MultiLineString {
        /// `[[[lon, lat], …], …]`.
        #[schema(value_type = Vec<Vec<Vec<f64>>>)]
        coordinates: Vec<Vec<Position>>,
    },
    /// A ring cut at the antimeridian: one polygon per side.
    MultiPolygon {
        /// `[[[[lon, lat], …]], …]`.
        #[schema(value_type = Vec<Vec<Vec<Vec<f64>>>>)]
        coordinates: Vec<Vec<Vec<Position>>>,
    },
}

/// What a feature is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "feature", rename_all = "snake_case")]
pub enum Properties {
    /// A UAV's track.
    Track {
        /// UAV index.
        uav: usize,
        /// Its role.
        role: String,
        /// The mission time of every vertex, s (of a `MultiLineString`, of every
        /// part's vertices in order, those where it meets the antimeridian included).
        t_s: Vec<f64>,
        /// The time of every vertex on the clock (RFC 3339, UTC), when the request gave
        /// a `start_time`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        time: Option<Vec<String>>,
        /// When the track starts (RFC 3339), with a `start_time`: for QGIS's temporal
        /// controller ("separate fields for start and end").
        #[serde(default, skip_serializing_if = "Option::is_none")]
        start_time: Option<String>,
        /// When the track ends (RFC 3339), with a `start_time`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        end_time: Option<String>,
    },
    /// A UAV's start.
    Start {
        /// UAV index.
        uav: usize,
        /// Its role.
        role: String,
    },
    /// A SAM site.
    Sam {
        /// SAM index.
        sam: usize,
        /// Whether the plan destroys it.
        destroyed: bool,
    },
    /// A milestone event (jamming on, a unit lost, a SAM destroyed, leaving the map).
    Event {
        /// The event's kind, as in the JSON answer.
        kind: String,
        /// A short caption for a map label, as the JSON answer's `caption`.
        caption: String,
        /// A sentence naming the units, as the JSON answer's `label`.
        label: String,
        /// Step.
        step: u32,
        /// Mission time, s.
        t_s: f64,
        /// The same time on the clock (RFC 3339, UTC), with a `start_time`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        time: Option<String>,
    },
    /// A range ring.
    Ring {
        /// `sam_range`, `sam_jammed_range`, `attack_range` or `jam_range`.
        ring: String,
        /// A stable id, the owner and the ring: `sam0_range`, `sam0_jammed_range`,
        /// `uav0_attack_range`, `uav1_jam_range`.
        id: String,
        /// Radius, km.
        radius_km: f64,
        /// The SAM it belongs to, for SAM rings.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        sam: Option<usize>,
        /// The UAV it belongs to, for unit rings.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        uav: Option<usize>,
    },
}

fn feature(geometry: Geometry, properties: Properties) -> Feature {
    Feature {
        kind: FeatureTag::Feature,
        geometry,
        properties,
    }
}

impl PlanGeoJson {
    /// The plan as a FeatureCollection placed on the Earth by `origin`, its times on
    /// the clock from `start` if given. Polygons are closed and their rings run
    /// counter-clockwise (RFC 7946 §3.1.6).
    pub fn new(
        mission: &Mission,
        plan: &Plan,
        origin: GeoOrigin,
        start: Option<StartTime>,
        plan_id: &str,
    ) -> PlanGeoJson {
        let mut features = tracks(mission, plan, origin, start);
        let destroyed = destroyed_sams(plan);
        for (j, p) in mission.situation().sams.iter().enumerate() {
            features.push(feature(
                Geometry::Point {
                    coordinates: origin.position(*p),
                },
                Properties::Sam {
                    sam: j,
                    destroyed: destroyed.contains(&j),
                },
            ));
        }
        for e in plan.events.iter().filter(|e| e.kind.is_milestone()) {
            features.push(feature(
                Geometry::Point {
                    coordinates: origin.position(event_position(mission, plan, e)),
                },
                Properties::Event {
                    kind: e.kind.name().to_string(),
                    caption: e.kind.caption(mission.scenario()).to_string(),
                    label: e.kind.label(mission.scenario()),
                    step: e.step,
                    t_s: e.time_s,
                    time: start.map(|s| s.at(e.time_s)),
                },
            ));
        }
        features.extend(ring_polygons(mission, plan, origin));
        PlanGeoJson {
            kind: FeatureCollectionTag::FeatureCollection,
            plan_id: plan_id.to_string(),
            scenario: mission.scenario().name.clone(),
            outcome: (&plan.outcome).into(),
            origin: origin.into(),
            features,
        }
    }
}

/// Per UAV, its track (a `LineString` with the time of every vertex) and its start.
fn tracks(
    mission: &Mission,
    plan: &Plan,
    origin: GeoOrigin,
    start: Option<StartTime>,
) -> Vec<Feature> {
    let mut out = Vec::new();
    for (i, (track, spec)) in plan.tracks.iter().zip(&mission.scenario().uavs).enumerate() {
        let mut coords: Vec<Position> = track.iter().map(|p| origin.position(*p)).collect();
        if coords.len() == 1 {
            // A LineString needs two positions; a unit that never moved gets a
            // zero-length one.
            coords.push(coords[0]);
        }
        let role = spec.role.as_str().to_string();
        let (parts, inserted) = split_line(&coords);
        // Every vertex's time, those added at the antimeridian interpolated.
        let times: Vec<f64> = (0..track.len()).map(|k| plan.time_at(k)).collect();
        let mut t_s = times.clone();
        for &(k, f) in inserted.iter().rev() {
            // A crossing only lies on a step between two of the track's points.
            let t = times[k] + f * (times[k + 1] - times[k]);
            t_s.insert(k + 1, t);
        }
        let geometry = if parts.len() == 1 {
            Geometry::LineString {
                coordinates: coords,
            }
        } else {
            Geometry::MultiLineString { coordinates: parts }
        };
        out.push(feature(
            geometry,
            Properties::Track {
                uav: i,
                role: role.clone(),
                time: start.map(|s| t_s.iter().map(|&t| s.at(t)).collect()),
                t_s,
                start_time: start.map(|s| s.at(plan.time_at(0))),
                end_time: start.map(|s| s.at(plan.time_at(track.len() - 1))),
            },
        ));
        out.push(feature(
            Geometry::Point {
                coordinates: origin.position(track[0]),
            },
            Properties::Start { uav: i, role },
        ));
    }
    out
}

/// A closed, counter-clockwise polygon of [`RING_VERTICES`] per range ring.
fn ring_polygons(mission: &Mission, plan: &Plan, origin: GeoOrigin) -> Vec<Feature> {
    rings(mission, plan)
        .into_iter()
        .map(|r| {
            let mut ring: Vec<Position> = (0..RING_VERTICES)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / RING_VERTICES as f64;
                    origin.position([
                        r.centre_km[0] + r.radius_km * a.cos(),
                        r.centre_km[1] + r.radius_km * a.sin(),
                    ])
                })
                .collect();
            ring.push(ring[0]);
            let owner = Some(r.owner);
            let mut parts = split_ring(&ring);
            let geometry = if parts.len() == 1 {
                Geometry::Polygon {
                    coordinates: vec![parts.remove(0)],
                }
            } else {
                Geometry::MultiPolygon {
                    coordinates: parts.into_iter().map(|p| vec![p]).collect(),
                }
            };
            feature(
                geometry,
                Properties::Ring {
                    ring: r.kind.as_str().to_string(),
                    id: r.id(),
                    radius_km: r.radius_km,
                    sam: owner.filter(|_| r.kind.is_sam()),
                    uav: owner.filter(|_| !r.kind.is_sam()),
                },
            )
        })
        .collect()
}
