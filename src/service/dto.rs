//! Wire types of the API and their OpenAPI schemas. Only this module and `routes` know
//! JSON shapes; the domain types (`sim`, `planner`) are converted at the boundary.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::planner::Plan;
use crate::sim::{EventKind, Failure, Outcome, Scenario};

/// A position on the map, km (x east, y north, map [0, 100]²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PositionKm {
    /// East, km.
    #[schema(example = 40.0, minimum = 0.0, maximum = 100.0)]
    pub x_km: f64,
    /// North, km.
    #[schema(example = 40.0, minimum = 0.0, maximum = 100.0)]
    pub y_km: f64,
}

/// The initial situation: where every unit starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SituationDto {
    /// UAV start positions in the scenario's order (`fighter-jammer`: fighter, jammer;
    /// `fighter-decoy`: fighter, decoy).
    pub uavs: Vec<PositionKm>,
    /// SAM positions.
    pub sams: Vec<PositionKm>,
}

/// A planning request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "scenario": "fighter-jammer",
    "situation": {
        "uavs": [{"x_km": 40.0, "y_km": 40.0}, {"x_km": 30.0, "y_km": 30.0}],
        "sams": [{"x_km": 80.0, "y_km": 80.0}]
    }
}))]
pub struct PlanRequest {
    /// Scenario name; may be omitted when `model` is given.
    #[schema(example = "fighter-jammer")]
    pub scenario: Option<String>,
    /// Model name; default: the default model of the scenario.
    #[schema(example = "fighter-jammer")]
    pub model: Option<String>,
    /// Where the units start.
    pub situation: SituationDto,
    /// Step cap (default the scenario's 1000; at most the server's limit).
    #[schema(example = 1000)]
    pub max_steps: Option<u32>,
    /// `true` (default): the policy mean. `false`: sample from the policy with `seed`.
    pub deterministic: Option<bool>,
    /// Seed of the sampled actions when `deterministic` is false (0 to 2⁶³ − 1).
    #[schema(minimum = 0, maximum = 9_223_372_036_854_775_807_i64)]
    pub seed: Option<u64>,
    /// Where the map's (0, 0) corner is on the Earth; needed for GeoJSON output
    /// (`POST /plan?format=geojson`), ignored otherwise.
    pub origin: Option<GeoOriginDto>,
}

/// Latitude and longitude of the map's (0, 0) corner (WGS 84 degrees). The map's x
/// axis points east and y north from there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"lat_deg": 54.3, "lon_deg": 10.1}))]
pub struct GeoOriginDto {
    /// Latitude, degrees north, [-80, 80].
    #[schema(example = 54.3, minimum = -80.0, maximum = 80.0)]
    pub lat_deg: f64,
    /// Longitude, degrees east, [-180, 180].
    #[schema(example = 10.1, minimum = -180.0, maximum = 180.0)]
    pub lon_deg: f64,
}

/// Output format of `POST /plan`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum PlanFormat {
    /// The plan as JSON ([`PlanResponse`]).
    #[default]
    Json,
    /// The plan as a GeoJSON FeatureCollection (RFC 7946); needs `origin`.
    Geojson,
}

/// Query parameters of `POST /plan`.
#[derive(Debug, Clone, Copy, Default, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PlanQuery {
    /// `json` (default) or `geojson` (a FeatureCollection; the request needs `origin`).
    /// `Accept: application/geo+json` asks for GeoJSON too.
    pub format: Option<PlanFormat>,
}

/// A GeoJSON FeatureCollection of a plan (RFC 7946, `application/geo+json`): per UAV a
/// `LineString` track (`properties.times_s` gives each vertex's time) and a `Point`
/// start, a `Point` per SAM site and per event (with `time_s`), a `Polygon` per range
/// ring. `properties.feature` is `track`, `start`, `sam`, `event` or `ring`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "type": "FeatureCollection",
    "plan_id": "6a40222bd278d924ec31cecfac1ff9de",
    "scenario": "fighter-jammer",
    "outcome": "success",
    "origin": {"lat_deg": 54.3, "lon_deg": 10.1},
    "features": [
        {"type": "Feature", "geometry": {"type": "LineString", "coordinates": [[10.7219032, 54.6597281], [10.7325797, 54.6663213]]},
         "properties": {"feature": "track", "uav": 0, "role": "fighter", "times_s": [0.0, 4.0]}},
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [11.3549424, 55.0194563]},
         "properties": {"feature": "event", "kind": "sam_destroyed", "label": "SAM destroyed", "step": 37, "time_s": 148.0}}
    ]
}))]
pub struct PlanGeoJson {
    /// Always `FeatureCollection`.
    #[serde(rename = "type")]
    pub kind: String,
    /// The plan's id, as in the JSON form.
    pub plan_id: String,
    /// Scenario.
    pub scenario: String,
    /// `success`, `shot_down`, `left_map` or `truncated`.
    pub outcome: String,
    /// The origin used.
    pub origin: GeoOriginDto,
    /// The features.
    #[schema(value_type = Vec<Object>)]
    pub features: Vec<serde_json::Value>,
}

/// A UAV of a scenario, as `GET /scenarios` describes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct UavInfo {
    /// `fighter`, `jammer` or `decoy`.
    pub role: String,
    /// Maximum speed, m/s.
    pub max_speed_mps: f64,
    /// Attack range (fighter) or jam range (jammer), km; 0 for a decoy.
    pub range_km: f64,
    /// Nominal start.
    pub nominal_start: PositionKm,
}

/// A SAM site of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SamInfo {
    /// Engagement range, km.
    pub range_km: f64,
    /// Engagement range while jammed, km (equal to `range_km` where jamming has no effect).
    pub jammed_range_km: f64,
    /// Nominal position.
    pub nominal_pos: PositionKm,
}

/// A scenario the service plans, with the units a situation must place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "name": "fighter-jammer", "model": "fighter-jammer", "map_size_km": 100.0, "dt_s": 4.0, "max_steps": 1000,
    "uavs": [{"role": "fighter", "max_speed_mps": 250.0, "range_km": 30.0, "nominal_start": {"x_km": 40.0, "y_km": 40.0}},
             {"role": "jammer", "max_speed_mps": 250.0, "range_km": 50.0, "nominal_start": {"x_km": 30.0, "y_km": 30.0}}],
    "sams": [{"range_km": 40.0, "jammed_range_km": 25.0, "nominal_pos": {"x_km": 80.0, "y_km": 80.0}}]
}))]
pub struct ScenarioInfo {
    /// Scenario name.
    pub name: String,
    /// Its default model.
    pub model: String,
    /// Side of the square map, km.
    pub map_size_km: f64,
    /// Seconds per decision step.
    pub dt_s: f64,
    /// Default step cap.
    pub max_steps: u32,
    /// UAVs, in the order `situation.uavs` takes them.
    pub uavs: Vec<UavInfo>,
    /// SAM sites, in the order `situation.sams` takes them.
    pub sams: Vec<SamInfo>,
}

/// `GET /scenarios`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"scenarios": [{
    "name": "fighter-decoy", "model": "fighter-decoy", "map_size_km": 100.0, "dt_s": 4.0, "max_steps": 1000,
    "uavs": [{"role": "fighter", "max_speed_mps": 250.0, "range_km": 20.0, "nominal_start": {"x_km": 40.0, "y_km": 40.0}},
             {"role": "decoy", "max_speed_mps": 250.0, "range_km": 0.0, "nominal_start": {"x_km": 30.0, "y_km": 30.0}}],
    "sams": [{"range_km": 20.0, "jammed_range_km": 20.0, "nominal_pos": {"x_km": 80.0, "y_km": 80.0}}]
}]}))]
pub struct ScenarioList {
    /// The scenarios served.
    pub scenarios: Vec<ScenarioInfo>,
}

fn pos(p: [f64; 2]) -> PositionKm {
    PositionKm {
        x_km: p[0],
        y_km: p[1],
    }
}

/// Describes a scenario served by `model`.
pub fn scenario_info(s: &Scenario, model: &str) -> ScenarioInfo {
    ScenarioInfo {
        name: s.name.clone(),
        model: model.to_string(),
        map_size_km: s.map_size_km,
        dt_s: s.dt_s,
        max_steps: s.max_steps,
        uavs: s
            .uavs
            .iter()
            .map(|u| UavInfo {
                role: u.role.as_str().to_string(),
                max_speed_mps: u.max_speed_mps,
                range_km: u.range_km,
                nominal_start: pos(u.nominal_start),
            })
            .collect(),
        sams: s
            .sams
            .iter()
            .map(|m| SamInfo {
                range_km: m.range_km,
                jammed_range_km: m.jammed_range_km,
                nominal_pos: pos(m.nominal_pos),
            })
            .collect(),
    }
}

/// The model that made a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ModelRef {
    /// Model name.
    pub name: String,
    /// Model version.
    pub version: String,
    /// SHA-256 of the ONNX file.
    pub sha256: String,
    /// Training algorithm.
    pub algorithm: String,
}

/// How the mission ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OutcomeDto {
    /// `success`, `failure` or `truncated` (step cap reached).
    #[schema(example = "success")]
    pub status: String,
    /// For failures: `shot_down` or `left_map`.
    pub reason: Option<String>,
    /// For failures: the UAV lost.
    pub uav: Option<usize>,
    /// For `shot_down`: the SAM that fired.
    pub by_sam: Option<usize>,
}

impl From<&Outcome> for OutcomeDto {
    fn from(o: &Outcome) -> Self {
        let (status, reason, uav, by_sam) = match o {
            Outcome::Success => ("success", None, None, None),
            Outcome::Truncated => ("truncated", None, None, None),
            Outcome::Failure {
                failure: Failure::ShotDown { uav, by_sam },
            } => ("failure", Some("shot_down"), Some(*uav), Some(*by_sam)),
            Outcome::Failure {
                failure: Failure::LeftMap { uav },
            } => ("failure", Some("left_map"), Some(*uav), None),
        };
        OutcomeDto {
            status: status.into(),
            reason: reason.map(Into::into),
            uav,
            by_sam,
        }
    }
}

/// One UAV's command for one step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CommandDto {
    /// UAV index.
    pub uav: usize,
    /// `fighter`, `jammer` or `decoy`.
    pub role: String,
    /// Compass heading: degrees clockwise from north, [0, 360).
    pub heading_compass_deg: f64,
    /// Math heading: radians counter-clockwise from east (+x), (−π, π].
    pub heading_math_rad: f64,
    /// Ground speed, m/s.
    pub speed_mps: f64,
}

/// The commands of one decision step, held for `dt_s` seconds from `t_start_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DecisionDto {
    /// Step, from 1.
    pub step: u32,
    /// Start of the step, s.
    pub t_start_s: f64,
    /// Commands of the UAVs alive at the start of the step.
    pub commands: Vec<CommandDto>,
}

/// A point of a track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TrackPoint {
    /// Time, s.
    pub t_s: f64,
    /// East, km.
    pub x_km: f64,
    /// North, km.
    pub y_km: f64,
}

/// A UAV's trajectory, one point per step while alive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TrackDto {
    /// UAV index.
    pub uav: usize,
    /// Role.
    pub role: String,
    /// Points from t = 0.
    pub points: Vec<TrackPoint>,
}

/// A turn point for a controller: fly from the previous waypoint to this one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Waypoint {
    /// Time of arrival, s.
    pub t_s: f64,
    /// East, km.
    pub x_km: f64,
    /// North, km.
    pub y_km: f64,
    /// Speed on the leg that ends here, m/s (0 for the start).
    pub speed_mps: f64,
}

/// A UAV's route simplified to turn points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RouteDto {
    /// UAV index.
    pub uav: usize,
    /// Role.
    pub role: String,
    /// Waypoints from the start to the last position.
    pub waypoints: Vec<Waypoint>,
}

/// Something that happened, with its time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EventDto {
    /// Step during which it happened (0 = at the start).
    pub step: u32,
    /// Mission time at the end of that step, s.
    pub time_s: f64,
    /// `jamming_on`, `jamming_off`, `sam_engaged`, `uav_destroyed`, `sam_ready`,
    /// `sam_destroyed`, `left_map`.
    pub kind: String,
    /// The SAM concerned, if any.
    pub sam: Option<usize>,
    /// The UAV concerned, if any.
    pub uav: Option<usize>,
}

/// A planned mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "plan_id": "192f078b982601dba03d0a73c5ff6e6c",
    "scenario": "fighter-jammer",
    "model": {"name": "fighter-jammer", "version": "1", "algorithm": "ppo+bc",
              "sha256": "09f0a87722d88b37fa3988103b3612fed627c6a5f69e85462fd4dddf4f94e934"},
    "deterministic": true,
    "outcome": {"status": "success", "reason": null, "uav": null, "by_sam": null},
    "steps": 37, "dt_s": 4.0, "mission_time_s": 148.0,
    "decisions": [{"step": 1, "t_start_s": 0.0, "commands": [
        {"uav": 0, "role": "fighter", "heading_compass_deg": 42.851, "heading_math_rad": 0.8229, "speed_mps": 250.0},
        {"uav": 1, "role": "jammer", "heading_compass_deg": 38.297, "heading_math_rad": 0.9024, "speed_mps": 250.0}]}],
    "trajectory": [{"uav": 0, "role": "fighter", "points": [{"t_s": 0.0, "x_km": 40.0, "y_km": 40.0}, {"t_s": 4.0, "x_km": 40.680, "y_km": 40.733}]}],
    "events": [{"step": 21, "time_s": 84.0, "kind": "jamming_on", "sam": 0, "uav": null},
               {"step": 37, "time_s": 148.0, "kind": "sam_destroyed", "sam": 0, "uav": 0}],
    "waypoints": [{"uav": 0, "role": "fighter", "waypoints": [
        {"t_s": 0.0, "x_km": 40.0, "y_km": 40.0, "speed_mps": 0.0},
        {"t_s": 36.0, "x_km": 46.149, "y_km": 46.572, "speed_mps": 249.96}]}]
}))]
pub struct PlanResponse {
    /// Identifier of this plan: a hash of the request and the model, so the same input
    /// gives the same id.
    pub plan_id: String,
    /// Scenario.
    pub scenario: String,
    /// Model used.
    pub model: ModelRef,
    /// Whether actions were the policy mean.
    pub deterministic: bool,
    /// How it ended.
    pub outcome: OutcomeDto,
    /// Steps simulated.
    pub steps: u32,
    /// Seconds per step.
    pub dt_s: f64,
    /// Mission time, s.
    pub mission_time_s: f64,
    /// The decision sequence.
    pub decisions: Vec<DecisionDto>,
    /// The trajectory of every UAV.
    pub trajectory: Vec<TrackDto>,
    /// Every event.
    pub events: Vec<EventDto>,
    /// Turn points per UAV for a controller.
    pub waypoints: Vec<RouteDto>,
}

fn event_dto(kind: &EventKind) -> (String, Option<usize>, Option<usize>) {
    let (name, sam, uav) = match *kind {
        EventKind::JammingOn { sam } => ("jamming_on", Some(sam), None),
        EventKind::JammingOff { sam } => ("jamming_off", Some(sam), None),
        EventKind::SamEngaged { sam, uav } => ("sam_engaged", Some(sam), Some(uav)),
        EventKind::UavDestroyed { uav, by_sam } => ("uav_destroyed", Some(by_sam), Some(uav)),
        EventKind::SamReady { sam } => ("sam_ready", Some(sam), None),
        EventKind::SamDestroyed { sam, by_uav } => ("sam_destroyed", Some(sam), Some(by_uav)),
        EventKind::LeftMap { uav } => ("left_map", None, Some(uav)),
    };
    (name.to_string(), sam, uav)
}

/// Simplifies a track to turn points: a point is kept where the heading changes by
/// more than 2° or the speed by more than 1 m/s, plus the first and the last.
pub fn waypoints(plan: &Plan, uav: usize, dt_s: f64) -> Vec<Waypoint> {
    let track = &plan.tracks[uav];
    let mut out = vec![Waypoint {
        t_s: 0.0,
        x_km: track[0][0],
        y_km: track[0][1],
        speed_mps: 0.0,
    }];
    let cmds: Vec<(f64, f64)> = plan
        .decisions
        .iter()
        .filter_map(|d| d.commands.iter().find(|c| c.uav == uav))
        .map(|c| (c.heading_math_rad, c.speed_mps))
        .collect();
    for k in 1..track.len() {
        let last = k + 1 == track.len();
        let (h, v) = cmds[k - 1];
        let turn = cmds.get(k).is_some_and(|&(h2, v2)| {
            let dh = (h2 - h + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                - std::f64::consts::PI;
            dh.abs().to_degrees() > 2.0 || (v2 - v).abs() > 1.0
        });
        if turn || last {
            out.push(Waypoint {
                t_s: k as f64 * dt_s,
                x_km: track[k][0],
                y_km: track[k][1],
                speed_mps: v,
            });
        }
    }
    out
}

/// Builds the response from a plan.
pub fn plan_response(
    plan_id: String,
    scenario: &Scenario,
    model: ModelRef,
    deterministic: bool,
    plan: &Plan,
) -> PlanResponse {
    let role = |i: usize| scenario.uavs[i].role.as_str().to_string();
    PlanResponse {
        plan_id,
        scenario: scenario.name.clone(),
        model,
        deterministic,
        outcome: (&plan.outcome).into(),
        steps: plan.steps,
        dt_s: scenario.dt_s,
        mission_time_s: plan.mission_time_s,
        decisions: plan
            .decisions
            .iter()
            .map(|d| DecisionDto {
                step: d.step,
                t_start_s: d.t_start_s,
                commands: d
                    .commands
                    .iter()
                    .map(|c| CommandDto {
                        uav: c.uav,
                        role: role(c.uav),
                        heading_compass_deg: c.heading_compass_deg,
                        heading_math_rad: c.heading_math_rad,
                        speed_mps: c.speed_mps,
                    })
                    .collect(),
            })
            .collect(),
        trajectory: plan
            .tracks
            .iter()
            .enumerate()
            .map(|(i, t)| TrackDto {
                uav: i,
                role: role(i),
                points: t
                    .iter()
                    .enumerate()
                    .map(|(k, p)| TrackPoint {
                        t_s: k as f64 * scenario.dt_s,
                        x_km: p[0],
                        y_km: p[1],
                    })
                    .collect(),
            })
            .collect(),
        events: plan
            .events
            .iter()
            .map(|e| {
                let (kind, sam, uav) = event_dto(&e.kind);
                EventDto {
                    step: e.step,
                    time_s: e.time_s,
                    kind,
                    sam,
                    uav,
                }
            })
            .collect(),
        waypoints: (0..plan.tracks.len())
            .map(|i| RouteDto {
                uav: i,
                role: role(i),
                waypoints: waypoints(plan, i, scenario.dt_s),
            })
            .collect(),
    }
}

/// A loaded model as `GET /models` lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "name": "fighter-decoy", "version": "1", "scenario": "fighter-decoy", "default_for_scenario": true,
    "algorithm": "ppo+bc", "sha256": "b01b23778a87af66c29b7e3054de83f975067972c7b694dbfd6f12fcb2ec9347",
    "observation": "markov/1", "obs_dim": 22,
    "action_layout": "v1:fighter.heading,fighter.speed,decoy.heading,decoy.speed", "act_dim": 4,
    "train_seed": 1, "train_steps": 300032,
    "eval": {"scenario": "fighter-decoy", "policy": "ppo", "seed": 6822363689211920385_u64,
             "sets": [{"name": "local", "episodes": 1000, "success": 1000, "success_rate": 1.0,
                       "shot_down": 0, "left_map": 0, "truncated": 0, "mean_steps_to_success": 58.9}]}
}))]
pub struct ModelInfoDto {
    /// Model name.
    pub name: String,
    /// Version.
    pub version: String,
    /// Scenario it plays.
    pub scenario: String,
    /// Whether it is the scenario's default model.
    pub default_for_scenario: bool,
    /// Algorithm.
    pub algorithm: String,
    /// SHA-256 of the file.
    pub sha256: String,
    /// Observation layout and version, e.g. `markov/1`.
    pub observation: String,
    /// Observation length.
    pub obs_dim: usize,
    /// Action layout.
    pub action_layout: String,
    /// Action length.
    pub act_dim: usize,
    /// Training seed.
    pub train_seed: u64,
    /// Training environment steps.
    pub train_steps: u64,
    /// Held-out evaluation results recorded at export.
    #[schema(value_type = Object)]
    pub eval: Option<serde_json::Value>,
}

/// `GET /models`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"models": [{"name": "fighter-jammer", "version": "1", "scenario": "fighter-jammer",
    "default_for_scenario": true, "algorithm": "ppo+bc", "sha256": "09f0a87722d88b37fa3988103b3612fed627c6a5f69e85462fd4dddf4f94e934",
    "observation": "markov/1", "obs_dim": 22, "action_layout": "v1:fighter.heading,fighter.speed,jammer.heading,jammer.speed",
    "act_dim": 4, "train_seed": 1, "train_steps": 300032, "eval": null}]}))]
pub struct ModelList {
    /// The loaded models.
    pub models: Vec<ModelInfoDto>,
}

/// `GET /healthz` and `GET /readyz`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"status": "ready", "models": 2}))]
pub struct Health {
    /// `ok`, `ready`, `draining` or `not_ready`.
    #[schema(example = "ready")]
    pub status: String,
    /// Models loaded.
    pub models: usize,
}
