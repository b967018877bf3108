//! `POST /plan`: the request, the answer, and how a plan becomes the answer.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use utoipa::ToSchema;

use crate::fields::FieldErrors;
use crate::geo::{GeoOrigin, StartTime};
use crate::planner::geometry::{event_position, waypoints, ACCEPTANCE_RADIUS_M, ROUTE_FIDELITY_M};
use crate::planner::robust::{Estimate, Robustness, Uncertainty};
use crate::planner::search::{SearchMode, SearchReport, Searched};
use crate::planner::Plan;
use crate::policy::OnnxPolicy;
use crate::sim::situation::{SamNow, UavNow, Underway};
use crate::sim::{Mission, Outcome, Scenario, Situation};

/// A name from the vocabulary (a role, an outcome status, an event kind): borrowed
/// from its one definition when the server writes it, owned when a client's answer is
/// read back.
pub type Name = std::borrow::Cow<'static, str>;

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

impl From<[f64; 2]> for PositionKm {
    fn from(p: [f64; 2]) -> Self {
        PositionKm {
            x_km: p[0],
            y_km: p[1],
        }
    }
}

/// A unit's start, on the map in km or on the Earth in degrees (WGS 84; then the
/// request's `origin`, or the documented default, places it on the map).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum UnitPosition {
    /// On the map, km.
    Km(PositionKm),
    /// On the Earth, degrees.
    Geo(PositionGeo),
}

/// A position on the Earth, degrees (WGS 84).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PositionGeo {
    /// Latitude, degrees north, [-90, 90].
    #[schema(example = 54.75, minimum = -90.0, maximum = 90.0)]
    pub lat_deg: f64,
    /// Longitude, degrees east, [-180, 180].
    #[schema(example = 10.6, minimum = -180.0, maximum = 180.0)]
    pub lon_deg: f64,
}

impl<'de> Deserialize<'de> for UnitPosition {
    /// Either pair, never a mix, with an error that says so (an untagged enum would
    /// only say that nothing matched).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Any {
            x_km: Option<f64>,
            y_km: Option<f64>,
            lat_deg: Option<f64>,
            lon_deg: Option<f64>,
        }
        let a = Any::deserialize(d)?;
        match (a.x_km, a.y_km, a.lat_deg, a.lon_deg) {
            (Some(x_km), Some(y_km), None, None) => Ok(UnitPosition::Km(PositionKm { x_km, y_km })),
            (None, None, Some(lat_deg), Some(lon_deg)) => {
                Ok(UnitPosition::Geo(PositionGeo { lat_deg, lon_deg }))
            }
            _ => Err(serde::de::Error::custom(
                "give either x_km and y_km (map km) or lat_deg and lon_deg (degrees)",
            )),
        }
    }
}

impl From<[f64; 2]> for UnitPosition {
    fn from(p: [f64; 2]) -> Self {
        UnitPosition::Km(p.into())
    }
}

/// A mission under way, for re-planning the rest of it (instead of `situation`): the
/// elapsed time and every unit's state, as the front end knows it now.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "elapsed_s": 80.0,
    "uavs": [
        {"position": {"x_km": 52.1, "y_km": 49.8}, "heading_compass_deg": 45.0, "speed_mps": 180.0},
        {"position": {"x_km": 44.0, "y_km": 41.5}, "heading_compass_deg": 50.0, "speed_mps": 150.0}
    ],
    "sams": [{"position": {"x_km": 85.0, "y_km": 78.0}, "cooldown_s": 0.0}]
}))]
pub struct MissionStateDto {
    /// Mission time so far, s: a whole number of steps (`dt_s`, 4 s), below the step cap.
    #[schema(example = 80.0, minimum = 0.0)]
    pub elapsed_s: f64,
    /// Every UAV, in the scenario's order (lost ones too, with `alive: false`).
    pub uavs: Vec<UavStateDto>,
    /// Every SAM, in the scenario's order (destroyed ones too).
    pub sams: Vec<SamStateDto>,
}

/// One UAV of a mission under way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct UavStateDto {
    /// Where it is now, in km or in latitude and longitude.
    pub position: UnitPosition,
    /// Heading flown now, compass degrees [0, 360). Give this or `heading_math_rad`;
    /// needed under flight limits (a UAV turns from there; for a lost UAV, the heading
    /// it last flew, which the fixed-wing policies still see).
    #[schema(example = 45.0)]
    pub heading_compass_deg: Option<f64>,
    /// Heading flown now, math radians (counter-clockwise from east): what the plan's
    /// decisions report, so that a state read off a plan re-plans exactly.
    pub heading_math_rad: Option<f64>,
    /// Speed flown now, m/s; needed under flight limits (for a lost UAV, the speed it
    /// last flew).
    #[schema(example = 180.0, minimum = 0.0)]
    pub speed_mps: Option<f64>,
    /// Not destroyed (default true). A lost fighter or jammer has failed the mission.
    pub alive: Option<bool>,
}

/// One SAM of a mission under way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SamStateDto {
    /// Where it is now (perhaps found elsewhere than planned).
    pub position: UnitPosition,
    /// Not destroyed (default true).
    pub alive: Option<bool>,
    /// Its re-engagement timer, s: it cannot fire for this long (a whole number of
    /// steps, at most the scenario's re-engagement time; default 0, ready).
    #[schema(example = 0.0, minimum = 0.0)]
    pub cooldown_s: Option<f64>,
}

/// A whole number of steps of `dt_s` in `t_s`, or why not.
fn whole_steps(t_s: f64, dt_s: f64) -> Result<u32, String> {
    let k = (t_s / dt_s).round();
    if !t_s.is_finite()
        || t_s < 0.0
        || (k * dt_s - t_s).abs() > 1e-6 * t_s.max(1.0)
        || k > u32::MAX as f64
    {
        return Err(format!(
            "must be a whole number of {dt_s} s steps, at least 0 (got {t_s})"
        ));
    }
    Ok(k as u32)
}

impl MissionStateDto {
    /// The positions as a situation on the wire (converted like a start's).
    fn positions(&self) -> SituationDto {
        SituationDto {
            uavs: self.uavs.iter().map(|u| u.position).collect(),
            sams: self.sams.iter().map(|s| s.position).collect(),
        }
    }

    /// The same state with every position in map km (the canonical form).
    pub fn in_km(&self, s: &Situation) -> MissionStateDto {
        let mut out = self.clone();
        for (u, p) in out.uavs.iter_mut().zip(&s.uavs) {
            u.position = (*p).into();
        }
        for (m, p) in out.sams.iter_mut().zip(&s.sams) {
            m.position = (*p).into();
        }
        out
    }

    /// The mission under way in the domain's terms, with the origin that places it (as
    /// [`SituationDto::to_map`]); errors name the field as the client wrote it
    /// (`uavs[0].position.lat_deg`, `uavs[1].heading_compass_deg`).
    pub fn to_underway(
        &self,
        origin: Option<GeoOrigin>,
        scenario: &Scenario,
    ) -> Result<(Underway, Option<GeoOrigin>), FieldErrors> {
        let mut errors = FieldErrors::new();
        let placed = self
            .positions()
            .to_map(origin, scenario.map_size_km)
            .map_err(|e| {
                let (o, units): (Vec<_>, Vec<_>) = e.into_iter().partition(|f| f.field == "origin");
                errors.extend(FieldErrors::from_iter(o));
                errors.extend(FieldErrors::from_iter(units.into_iter().map(|mut f| {
                    // `uavs[0]…` is `uavs[0].position…` here.
                    if let Some(end) = f.field.find(']') {
                        f.field.insert_str(end + 1, ".position");
                    }
                    f
                })));
            })
            .ok();
        let dt = scenario.dt_s;
        let step = whole_steps(self.elapsed_s, dt)
            .map_err(|m| errors.push("elapsed_s", m))
            .unwrap_or(0);
        let limited = scenario.flight.is_some();
        let uavs: Vec<UavNow> = (self.uavs.iter().enumerate())
            .map(|(i, u)| {
                let f = format!("uavs[{i}]");
                let alive = u.alive.unwrap_or(true);
                let heading_rad = match (u.heading_compass_deg, u.heading_math_rad) {
                    (Some(_), Some(_)) => {
                        errors.push(
                            format!("{f}.heading_compass_deg"),
                            "give heading_compass_deg or heading_math_rad, not both",
                        );
                        0.0
                    }
                    (Some(c), None) => crate::sim::action::wrap_pi((90.0 - c).to_radians()),
                    (None, Some(r)) => r,
                    (None, None) => {
                        if limited {
                            errors.push(
                                format!("{f}.heading_compass_deg"),
                                "a UAV under flight limits needs its heading \
                                 (heading_compass_deg or heading_math_rad; a lost one \
                                 the heading it last flew)",
                            );
                        }
                        0.0
                    }
                };
                let speed_mps = u.speed_mps.unwrap_or_else(|| {
                    if limited {
                        errors.push(
                            format!("{f}.speed_mps"),
                            "a UAV under flight limits needs its speed (a lost one the \
                             speed it last flew)",
                        );
                    }
                    0.0
                });
                UavNow {
                    pos: [0.0; 2],
                    heading_rad,
                    speed_mps,
                    alive,
                }
            })
            .collect();
        let sams: Vec<SamNow> = (self.sams.iter().enumerate())
            .map(|(j, s)| SamNow {
                pos: [0.0; 2],
                alive: s.alive.unwrap_or(true),
                cooldown_steps: whole_steps(s.cooldown_s.unwrap_or(0.0), dt)
                    .map_err(|m| errors.push(format!("sams[{j}].cooldown_s"), m))
                    .unwrap_or(0),
            })
            .collect();
        let Some((situation, origin)) = placed else {
            return Err(errors);
        };
        let mut now = Underway { step, uavs, sams };
        for (u, p) in now.uavs.iter_mut().zip(&situation.uavs) {
            u.pos = *p;
        }
        for (s, p) in now.sams.iter_mut().zip(&situation.sams) {
            s.pos = *p;
        }
        if !errors.is_empty() {
            // Every bad field at once: the state's own checks too (those of the time
            // aside, if the time itself is bad).
            let bad_time = errors.iter().any(|e| e.field == "elapsed_s");
            if bad_time {
                now.step = 1;
            }
            let more = now.problems(scenario).into_iter().filter(|e| {
                let known = errors.iter().any(|f| f.field == e.field);
                let time = bad_time && e.field == "elapsed_s";
                !known && !time
            });
            errors.extend(FieldErrors::from_iter(more.collect::<Vec<_>>()));
        }
        errors.or_ok((now, origin))
    }
}

/// The initial situation: where every unit starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SituationDto {
    /// UAV start positions in the scenario's order (`fighter-jammer`: fighter, jammer;
    /// `fighter-decoy`: fighter, decoy), each in km or in latitude and longitude.
    pub uavs: Vec<UnitPosition>,
    /// SAM positions, each in km or in latitude and longitude.
    pub sams: Vec<UnitPosition>,
}

impl SituationDto {
    fn units(&self) -> impl Iterator<Item = (String, &UnitPosition)> {
        let uavs = self
            .uavs
            .iter()
            .enumerate()
            .map(|(i, p)| (format!("uavs[{i}]"), p));
        let sams = self
            .sams
            .iter()
            .enumerate()
            .map(|(j, p)| (format!("sams[{j}]"), p));
        uavs.chain(sams)
    }

    /// The situation on the map, km, and the origin that places it on the Earth:
    /// `origin` if given; else, when any unit is given in degrees, the default of
    /// [`GeoOrigin::around`] those units; else none. Errors name the unit's field in
    /// the unit the client used (`uavs[0].lat_deg`, or `uavs[0]` for a unit in degrees
    /// that falls off the map).
    pub fn to_map(
        &self,
        origin: Option<GeoOrigin>,
        map_size_km: f64,
    ) -> Result<(Situation, Option<GeoOrigin>), FieldErrors> {
        let mut errors = FieldErrors::new();
        let mut geo = Vec::new();
        for (field, p) in self.units() {
            if let UnitPosition::Geo(g) = p {
                let e = crate::geo::check_lat_lon(g.lat_deg, g.lon_deg);
                if e.is_empty() {
                    geo.push((g.lat_deg, g.lon_deg));
                }
                errors.extend(e.under(&field));
            }
        }
        let origin = match origin {
            Some(o) => Some(o),
            None if geo.is_empty() => None,
            None => {
                let o = GeoOrigin::around(&geo, map_size_km);
                if o.is_none() && errors.is_empty() {
                    errors.push(
                        "origin",
                        "these units are too near a pole for the default origin: give one",
                    );
                }
                o
            }
        };
        if !errors.is_empty() {
            return Err(errors);
        }
        let place = |field: String, p: &UnitPosition, errors: &mut FieldErrors| match (p, origin) {
            (UnitPosition::Km(k), _) => [k.x_km, k.y_km],
            (UnitPosition::Geo(g), Some(o)) => {
                let m = o.to_map(g.lat_deg, g.lon_deg);
                let l = map_size_km;
                if !(0.0..=l).contains(&m[0]) || !(0.0..=l).contains(&m[1]) {
                    errors.push(
                        field,
                        format!(
                            "({}°, {}°) is at ({:.2}, {:.2}) km from the origin ({}°, {}°), \
                             outside the map [0, {l}]²",
                            g.lat_deg,
                            g.lon_deg,
                            m[0],
                            m[1],
                            o.lat_deg(),
                            o.lon_deg()
                        ),
                    );
                }
                m
            }
            (UnitPosition::Geo(_), None) => [f64::NAN, f64::NAN],
        };
        let uavs = (self.uavs.iter().enumerate())
            .map(|(i, p)| place(format!("uavs[{i}]"), p, &mut errors))
            .collect();
        let sams = (self.sams.iter().enumerate())
            .map(|(j, p)| place(format!("sams[{j}]"), p, &mut errors))
            .collect();
        errors.or_ok((Situation { uavs, sams }, origin))
    }
}

impl From<&Situation> for SituationDto {
    fn from(s: &Situation) -> Self {
        SituationDto {
            uavs: s.uavs.iter().map(|&p| p.into()).collect(),
            sams: s.sams.iter().map(|&p| p.into()).collect(),
        }
    }
}

/// The altitude each UAV flies at in ground-station files and waypoints, m above
/// its start (the simulator is 2-D): one number for every UAV, or one per UAV.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum AltitudeDto {
    /// The same for every UAV.
    All(f64),
    /// One per UAV, in the scenario's order.
    PerUav(Vec<f64>),
}

impl<'de> Deserialize<'de> for AltitudeDto {
    /// A number or an array of numbers, with an error that says so (an untagged enum
    /// would name itself instead).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match serde_json::Value::deserialize(d)? {
            serde_json::Value::Number(n) => n.as_f64().map(AltitudeDto::All),
            serde_json::Value::Array(v) => v
                .iter()
                .map(serde_json::Value::as_f64)
                .collect::<Option<Vec<f64>>>()
                .map(AltitudeDto::PerUav),
            _ => None,
        }
        .ok_or_else(|| {
            serde::de::Error::custom(
                "altitude_m must be a number of metres, or an array of them, one per UAV",
            )
        })
    }
}

/// Default altitude of every UAV, m above its start.
pub const DEFAULT_ALTITUDE_M: f64 = 1000.0;
/// Highest altitude accepted, m.
pub const MAX_ALTITUDE_M: f64 = 20_000.0;

impl AltitudeDto {
    /// The altitude of each of `n` UAVs, checked: finite, in (0, 20 000] m, one per UAV.
    pub fn per_uav(a: Option<&AltitudeDto>, n: usize) -> Result<Vec<f64>, FieldErrors> {
        let mut errors = FieldErrors::new();
        let v = match a {
            None => vec![DEFAULT_ALTITUDE_M; n],
            Some(AltitudeDto::All(h)) => vec![*h; n],
            Some(AltitudeDto::PerUav(v)) => {
                if v.len() != n {
                    errors.push(
                        "altitude_m",
                        format!("needs one altitude per UAV ({n}), got {}", v.len()),
                    );
                }
                v.clone()
            }
        };
        let per_uav = matches!(a, Some(AltitudeDto::PerUav(_)));
        for (i, h) in v.iter().enumerate() {
            if !(h.is_finite() && *h > 0.0 && *h <= MAX_ALTITUDE_M) {
                let field = if per_uav {
                    format!("altitude_m[{i}]")
                } else {
                    "altitude_m".to_string()
                };
                errors.push(
                    field,
                    format!("must be above 0 and at most {MAX_ALTITUDE_M} m (got {h})"),
                );
                if !per_uav {
                    break;
                }
            }
        }
        errors.or_ok(v)
    }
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
    /// Where the units start (a plan from t = 0). Give this or `state`.
    pub situation: Option<SituationDto>,
    /// A mission under way: the plan is the rest of it, from this state (re-planning).
    /// Give this or `situation`.
    pub state: Option<MissionStateDto>,
    /// Step cap (default the scenario's 1000; at most the server's limit).
    #[schema(example = 1000, minimum = 1)]
    pub max_steps: Option<u32>,
    /// `true` (default): the policy mean. `false`: sample from the policy with `seed`.
    pub deterministic: Option<bool>,
    /// Seed of the sampled actions when `deterministic` is false (0 to 2⁶³ − 1).
    #[schema(minimum = 0, maximum = 9_223_372_036_854_775_807_i64)]
    pub seed: Option<u64>,
    /// Where the map's (0, 0) corner is on the Earth. Needed for GeoJSON and the
    /// ground-station files unless a unit is given in degrees (then it defaults to the
    /// point 50√2 km south-west of the centre of those units, so that they sit around
    /// the map's centre). With an origin, the answer's decisions, trajectory, events
    /// and waypoints carry latitude and longitude too.
    pub origin: Option<GeoOriginDto>,
    /// The mission's start, RFC 3339 (e.g. `2026-12-14T09:30:00Z`): with it, every
    /// time in the answer is absolute too (`time`, UTC), and GeoJSON features carry
    /// RFC 3339 times.
    #[schema(example = "2026-12-14T09:30:00Z")]
    pub start_time: Option<String>,
    /// Altitude of each UAV in the ground-station files and waypoints, m above its
    /// start: one number, or one per UAV (default 1000; at most 20 000).
    #[schema(example = json!([1000.0, 1200.0]))]
    pub altitude_m: Option<AltitudeDto>,
    /// Planning by search (default: `auto`, with the server's default budget).
    pub search: Option<SearchRequest>,
    /// Position uncertainty: with it, the answer estimates the plan's success
    /// probability when the true positions differ.
    pub uncertainty: Option<UncertaintyDto>,
    /// Parts of the answer to leave out, for controllers that need less (the default
    /// answer is complete): `decisions`, `trajectory`, `events`, `waypoints`.
    #[schema(example = json!(["trajectory", "decisions"]))]
    pub omit: Option<Vec<AnswerPart>>,
}

/// A part of the plan's answer that a request may leave out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum AnswerPart {
    /// The per-step decision sequence.
    Decisions,
    /// The per-step positions of every UAV.
    Trajectory,
    /// The events.
    Events,
    /// The turn points.
    Waypoints,
}

/// When and how hard to search (see the README's "Planning by search").
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"mode": "best", "candidates": 64, "iterations": 8, "seed": 1}))]
pub struct SearchRequest {
    /// `none`: the policy's deterministic rollout. `auto` (default): that rollout, and a
    /// search only when it does not succeed. `best`: always search, for the shortest
    /// successful mission within the budget.
    pub mode: Option<SearchModeDto>,
    /// Candidates per iteration (default 64; at most the server's limit).
    #[schema(minimum = 1, example = 64)]
    pub candidates: Option<u32>,
    /// Iterations at most (default 8; at most the server's limit).
    #[schema(minimum = 1, example = 8)]
    pub iterations: Option<u32>,
    /// Seed of the candidates (0 to 2⁶³ − 1; default 0). The same request gives the
    /// same plan.
    #[schema(minimum = 0, maximum = 9_223_372_036_854_775_807_i64)]
    pub seed: Option<u64>,
    /// Multiplies the policy's own action noise for the first candidates (default 3,
    /// at most 20).
    #[schema(example = 3.0, exclusive_minimum = 0.0, maximum = 20.0)]
    pub temperature: Option<f64>,
}

/// The search mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum SearchModeDto {
    /// The deterministic rollout only.
    None,
    /// Search only when the deterministic rollout fails.
    Auto,
    /// Always search for the shortest mission.
    Best,
}

/// How uncertain the positions are.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"sam_pos_std_km": 2.0, "uav_pos_std_km": 0.5, "samples": 64}))]
pub struct UncertaintyDto {
    /// Standard deviation of every SAM's position, per axis, km (0 to 20).
    #[schema(minimum = 0.0, maximum = 20.0, example = 2.0)]
    pub sam_pos_std_km: f64,
    /// Standard deviation of every UAV's start, per axis, km (0 to 20).
    #[schema(minimum = 0.0, maximum = 20.0, example = 0.5)]
    pub uav_pos_std_km: f64,
    /// Monte-Carlo samples (default 64; at most the server's limit).
    #[schema(minimum = 1, example = 64)]
    pub samples: Option<u32>,
    /// Seed of the samples (default 0).
    #[schema(minimum = 0, maximum = 9_223_372_036_854_775_807_i64)]
    pub seed: Option<u64>,
}

impl PlanRequest {
    /// The request for `situation` of `scenario` with every option at its default: what
    /// `simulate` plans, so that its answer and its plan id are those of `POST /plan`.
    pub fn for_situation(scenario: &str, situation: &Situation) -> PlanRequest {
        PlanRequest {
            scenario: Some(scenario.to_string()),
            model: None,
            situation: Some(situation.into()),
            state: None,
            max_steps: None,
            deterministic: None,
            seed: None,
            origin: None,
            start_time: None,
            altitude_m: None,
            search: None,
            uncertainty: None,
            omit: None,
        }
    }
}

/// The id of the plan that `request` asks of the model whose ONNX file has SHA-256
/// `model_sha256`: a hash of both, so the same input gives the same id.
pub fn plan_id(request: &PlanRequest, model_sha256: &str) -> String {
    let mut hasher = Sha256::new();
    // A struct of plain fields always serialises.
    hasher.update(serde_json::to_vec(request).unwrap_or_default());
    hasher.update(model_sha256.as_bytes());
    format!("{:x}", hasher.finalize())[..32].to_string()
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

impl From<GeoOrigin> for GeoOriginDto {
    fn from(o: GeoOrigin) -> Self {
        GeoOriginDto {
            lat_deg: o.lat_deg(),
            lon_deg: o.lon_deg(),
        }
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

impl ModelRef {
    /// The reference of a loaded model.
    pub fn of(p: &OnnxPolicy) -> ModelRef {
        ModelRef {
            name: p.meta().model_name.clone(),
            version: p.meta().model_version.clone(),
            sha256: p.sha256().to_string(),
            algorithm: p.meta().algorithm.clone(),
        }
    }
}

/// How the mission ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OutcomeDto {
    /// `success`, `failure` or `truncated` (step cap reached).
    #[schema(example = "success")]
    #[schema(value_type = String)]
    pub status: Name,
    /// For failures: `shot_down` or `left_map`.
    #[schema(value_type = Option<String>)]
    pub reason: Option<Name>,
    /// For failures: the UAV lost.
    pub uav: Option<usize>,
    /// For `shot_down`: the SAM that fired.
    pub by_sam: Option<usize>,
}

impl From<&Outcome> for OutcomeDto {
    fn from(o: &Outcome) -> Self {
        let failure = o.failure();
        OutcomeDto {
            status: Name::Borrowed(o.status().as_str()),
            reason: failure.map(|f| Name::Borrowed(f.reason().as_str())),
            uav: failure.map(|f| f.uav()),
            by_sam: failure.and_then(|f| f.by_sam()),
        }
    }
}

/// One UAV's command for one step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CommandDto {
    /// UAV index.
    pub uav: usize,
    /// `fighter`, `jammer` or `decoy`.
    #[schema(value_type = String)]
    pub role: Name,
    /// Compass heading: degrees clockwise from north, [0, 360).
    pub heading_compass_deg: f64,
    /// Math heading: radians counter-clockwise from east (+x), (−π, π].
    pub heading_math_rad: f64,
    /// Ground speed, m/s.
    pub speed_mps: f64,
    /// Where the UAV is when the command starts: latitude, degrees, when the plan has
    /// an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat_deg: Option<f64>,
    /// Longitude there, degrees, when the plan has an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon_deg: Option<f64>,
}

/// The commands of one decision step, held for `dt_s` seconds from `t_start_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DecisionDto {
    /// Step, from 1.
    pub step: u32,
    /// Start of the step, s.
    pub t_start_s: f64,
    /// Start of the step on the clock (RFC 3339, UTC), when the request gave a
    /// `start_time`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_time: Option<String>,
    /// Commands of the UAVs alive at the start of the step.
    pub commands: Vec<CommandDto>,
}

/// A point of a track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TrackPoint {
    /// Time, s.
    pub t_s: f64,
    /// East, km.
    pub x_km: f64,
    /// North, km.
    pub y_km: f64,
    /// Latitude, degrees, when the plan has an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat_deg: Option<f64>,
    /// Longitude, degrees, when the plan has an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon_deg: Option<f64>,
    /// The same time on the clock (RFC 3339, UTC), when the request gave a `start_time`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
}

/// A UAV's trajectory, one point per step while alive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TrackDto {
    /// UAV index.
    pub uav: usize,
    /// Role.
    #[schema(value_type = String)]
    pub role: Name,
    /// Points from t = 0.
    pub points: Vec<TrackPoint>,
}

/// A turn point for a controller: fly from the previous waypoint to this one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Waypoint {
    /// Time of arrival, s.
    pub t_s: f64,
    /// East, km.
    pub x_km: f64,
    /// North, km.
    pub y_km: f64,
    /// Speed on the leg that ends here, m/s; for the start, the first leg's.
    pub speed_mps: f64,
    /// Latitude, degrees, when the plan has an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat_deg: Option<f64>,
    /// Longitude, degrees, when the plan has an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon_deg: Option<f64>,
    /// The same time on the clock (RFC 3339, UTC), when the request gave a `start_time`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
}

/// A UAV's route simplified to turn points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RouteDto {
    /// UAV index.
    pub uav: usize,
    /// Role.
    #[schema(value_type = String)]
    pub role: Name,
    /// Altitude to fly at, m above the start (the request's `altitude_m`).
    pub altitude_m: f64,
    /// Radius within which a waypoint counts as reached, m; flying the waypoints so
    /// stays within `fidelity_m` of the planned track.
    pub acceptance_radius_m: f64,
    /// Largest distance of such a flight from the planned track, m.
    pub fidelity_m: f64,
    /// Waypoints from the start to the last position.
    pub waypoints: Vec<Waypoint>,
}

/// Something that happened, with its time and place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EventDto {
    /// Step during which it happened (0 = at the start).
    pub step: u32,
    /// Mission time at the end of that step, s.
    pub time_s: f64,
    /// `jamming_on`, `jamming_off`, `sam_engaged`, `uav_destroyed`, `sam_ready`,
    /// `sam_destroyed`, `left_map`.
    #[schema(value_type = String)]
    pub kind: Name,
    /// The SAM concerned, if any (for `uav_destroyed`, the SAM that fired).
    pub sam: Option<usize>,
    /// The UAV concerned, if any (for `sam_destroyed`, the fighter that fired).
    pub uav: Option<usize>,
    /// Where it happened, east, km: jamming at the jammer, an engagement, a loss or
    /// leaving the map at the UAV, a reload or a destruction at the SAM.
    pub x_km: f64,
    /// Where it happened, north, km.
    pub y_km: f64,
    /// Where it happened, latitude (degrees), when the request gave an `origin`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat_deg: Option<f64>,
    /// Where it happened, longitude (degrees), when the request gave an `origin`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon_deg: Option<f64>,
    /// The same time on the clock (RFC 3339, UTC), when the request gave a `start_time`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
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
    "events": [{"step": 21, "time_s": 84.0, "kind": "jamming_on", "sam": 0, "uav": null, "x_km": 43.471, "y_km": 46.105},
               {"step": 37, "time_s": 148.0, "kind": "sam_destroyed", "sam": 0, "uav": 0, "x_km": 80.0, "y_km": 80.0}],
    "search": {"mode": "auto", "searched": false, "candidates": 0, "iterations": 0, "succeeded": 0, "winner": null,
               "deterministic_outcome": {"status": "success", "reason": null, "uav": null, "by_sam": null},
               "deterministic_steps": 37, "cut_short": false, "compute_ms": 0.0},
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
    /// The step the mission ended at (counted from t = 0, also for a re-plan).
    pub steps: u32,
    /// Seconds per step.
    pub dt_s: f64,
    /// Mission time at the end, s (from t = 0, also for a re-plan).
    pub mission_time_s: f64,
    /// Mission time this plan starts at, s: 0, or a re-plan's `state.elapsed_s` (its
    /// decisions, trajectory and events go on from there).
    #[serde(default)]
    pub start_s: f64,
    /// The origin that places the map on the Earth: the request's, or the default
    /// chosen for units given in degrees. Absent without either.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<GeoOriginDto>,
    /// The mission's start (RFC 3339, UTC), when the request gave one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_time: Option<String>,
    /// The decision sequence (absent when the request's `omit` names it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decisions: Option<Vec<DecisionDto>>,
    /// The trajectory of every UAV (absent when omitted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<Vec<TrackDto>>,
    /// Every event, with where it happened (absent when omitted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub events: Option<Vec<EventDto>>,
    /// Turn points per UAV for a controller (absent when omitted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waypoints: Option<Vec<RouteDto>>,
    /// What the search did.
    pub search: SearchDto,
    /// The plan's estimated success probability under the request's uncertainty.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robustness: Option<RobustnessDto>,
}

/// What planning by search did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SearchDto {
    /// `none`, `auto` or `best`.
    pub mode: SearchModeDto,
    /// Whether a search ran (`auto` searches only when the deterministic rollout fails).
    pub searched: bool,
    /// Candidates flown.
    pub candidates: usize,
    /// Iterations run.
    pub iterations: usize,
    /// Candidates that succeeded.
    pub succeeded: usize,
    /// The candidate the plan is (`null`: the deterministic rollout).
    pub winner: Option<WinnerDto>,
    /// How the policy's deterministic rollout ended.
    pub deterministic_outcome: OutcomeDto,
    /// After how many steps.
    pub deterministic_steps: u32,
    /// Whether the server's time limit stopped the search before its budget (the plan
    /// is then the best found so far, and may differ between identical requests).
    pub cut_short: bool,
    /// Time spent searching, ms (0 when no search ran; the only part of an answer that
    /// varies between identical requests).
    pub compute_ms: f64,
}

/// Which candidate won.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct WinnerDto {
    /// Iteration, from 0.
    pub iteration: usize,
    /// Candidate within the iteration, from 0.
    pub candidate: usize,
}

/// A success probability estimated by Monte Carlo.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EstimateDto {
    /// Samples that succeeded / samples.
    pub success_probability: f64,
    /// Lower end of the 95 % Wilson interval.
    pub ci95_low: f64,
    /// Upper end of the 95 % Wilson interval.
    pub ci95_high: f64,
    /// Samples that succeeded.
    pub successes: usize,
}

/// The plan under uncertain positions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RobustnessDto {
    /// Monte-Carlo samples of the true positions.
    pub samples: usize,
    /// Standard deviation of the SAMs' positions used, km.
    pub sam_pos_std_km: f64,
    /// Standard deviation of the UAVs' starts used, km.
    pub uav_pos_std_km: f64,
    /// The decision sequence flown as returned (a sample succeeds only within the
    /// plan's steps).
    pub open_loop: EstimateDto,
    /// The policy flown closed-loop from each sample.
    pub closed_loop: EstimateDto,
}

impl From<Estimate> for EstimateDto {
    fn from(e: Estimate) -> Self {
        EstimateDto {
            success_probability: e.p,
            ci95_low: e.ci95.0,
            ci95_high: e.ci95.1,
            successes: e.successes,
        }
    }
}

impl RobustnessDto {
    /// The estimates of `r` under `u`.
    pub fn new(r: &Robustness, u: &Uncertainty) -> RobustnessDto {
        RobustnessDto {
            samples: u.samples,
            sam_pos_std_km: u.sam_pos_std_km,
            uav_pos_std_km: u.uav_pos_std_km,
            open_loop: r.open_loop.into(),
            closed_loop: r.closed_loop.into(),
        }
    }
}

impl From<SearchMode> for SearchModeDto {
    fn from(m: SearchMode) -> Self {
        match m {
            SearchMode::None => SearchModeDto::None,
            SearchMode::Auto => SearchModeDto::Auto,
            SearchMode::Best => SearchModeDto::Best,
        }
    }
}

impl From<SearchModeDto> for SearchMode {
    fn from(m: SearchModeDto) -> Self {
        match m {
            SearchModeDto::None => SearchMode::None,
            SearchModeDto::Auto => SearchMode::Auto,
            SearchModeDto::Best => SearchMode::Best,
        }
    }
}

impl From<&SearchReport> for SearchDto {
    fn from(r: &SearchReport) -> Self {
        SearchDto {
            mode: r.mode.into(),
            searched: r.searched,
            candidates: r.candidates,
            iterations: r.iterations,
            succeeded: r.succeeded,
            winner: r.winner.map(|w| WinnerDto {
                iteration: w.iteration,
                candidate: w.candidate,
            }),
            deterministic_outcome: (&r.deterministic.0).into(),
            deterministic_steps: r.deterministic.1,
            cut_short: r.cut_short,
            compute_ms: r.compute.as_secs_f64() * 1e3,
        }
    }
}

/// Where and when a plan happens: what turns its km and seconds into degrees and
/// clock times, and each UAV's altitude.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Placement {
    /// The map's (0, 0) corner on the Earth.
    pub origin: Option<GeoOrigin>,
    /// The mission's start on the clock.
    pub start: Option<StartTime>,
    /// Each UAV's altitude, m above its start (default [`DEFAULT_ALTITUDE_M`]).
    pub altitudes_m: Vec<f64>,
}

impl Placement {
    /// Latitude and longitude of a map point, when there is an origin.
    pub fn lat_lon(&self, p: [f64; 2]) -> (Option<f64>, Option<f64>) {
        match self.origin {
            Some(o) => {
                let [lon, lat] = o.position(p);
                (Some(lat), Some(lon))
            }
            None => (None, None),
        }
    }

    /// The clock time `t_s` after the start, when there is a start.
    pub fn time(&self, t_s: f64) -> Option<String> {
        self.start.map(|s| s.at(t_s))
    }

    /// UAV `uav`'s altitude, m.
    pub fn altitude_m(&self, uav: usize) -> f64 {
        self.altitudes_m
            .get(uav)
            .copied()
            .unwrap_or(DEFAULT_ALTITUDE_M)
    }
}

impl PlanResponse {
    /// The answer for `plan` of `mission`, every part included, placed on the Earth
    /// and the clock by `place`.
    pub fn new(
        plan_id: String,
        mission: &Mission,
        model: ModelRef,
        deterministic: bool,
        searched: &Searched,
        place: &Placement,
    ) -> PlanResponse {
        Self::without(plan_id, mission, model, deterministic, searched, place, &[])
    }

    /// The answer without the parts in `omit` (they are not even built).
    pub fn without(
        plan_id: String,
        mission: &Mission,
        model: ModelRef,
        deterministic: bool,
        searched: &Searched,
        place: &Placement,
        omit: &[AnswerPart],
    ) -> PlanResponse {
        let keep = |p: AnswerPart| !omit.contains(&p);
        let plan = &searched.plan;
        let roles = Roles(mission);
        PlanResponse {
            plan_id,
            scenario: mission.scenario().name.clone(),
            model,
            deterministic,
            outcome: (&plan.outcome).into(),
            steps: plan.steps,
            dt_s: plan.dt_s,
            mission_time_s: plan.mission_time_s,
            start_s: plan.time_at(0),
            origin: place.origin.map(Into::into),
            start_time: place.time(0.0),
            decisions: keep(AnswerPart::Decisions).then(|| decisions(plan, &roles, place)),
            trajectory: keep(AnswerPart::Trajectory).then(|| trajectory(plan, &roles, place)),
            events: keep(AnswerPart::Events).then(|| events(mission, plan, place)),
            waypoints: keep(AnswerPart::Waypoints).then(|| routes(plan, &roles, place)),
            search: (&searched.report).into(),
            robustness: None,
        }
    }
}

/// The role name of each UAV.
struct Roles<'a>(&'a Mission);

impl Roles<'_> {
    fn of(&self, uav: usize) -> Name {
        Name::Borrowed(self.0.scenario().uavs[uav].role.as_str())
    }
}

fn decisions(plan: &Plan, roles: &Roles, place: &Placement) -> Vec<DecisionDto> {
    plan.decisions
        .iter()
        .enumerate()
        .map(|(k, d)| DecisionDto {
            step: d.step,
            t_start_s: d.t_start_s,
            start_time: place.time(d.t_start_s),
            commands: d
                .commands
                .iter()
                .map(|c| {
                    let (lat_deg, lon_deg) = match place.origin {
                        Some(_) => place.lat_lon(plan.tracks[c.uav][k]),
                        None => (None, None),
                    };
                    CommandDto {
                        uav: c.uav,
                        role: roles.of(c.uav),
                        heading_compass_deg: c.heading_compass_deg,
                        heading_math_rad: c.heading_math_rad,
                        speed_mps: c.speed_mps,
                        lat_deg,
                        lon_deg,
                    }
                })
                .collect(),
        })
        .collect()
}

fn trajectory(plan: &Plan, roles: &Roles, place: &Placement) -> Vec<TrackDto> {
    plan.tracks
        .iter()
        .enumerate()
        .map(|(i, t)| TrackDto {
            uav: i,
            role: roles.of(i),
            points: t
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    let (lat_deg, lon_deg) = place.lat_lon(*p);
                    TrackPoint {
                        t_s: plan.time_at(k),
                        x_km: p[0],
                        y_km: p[1],
                        lat_deg,
                        lon_deg,
                        time: place.time(plan.time_at(k)),
                    }
                })
                .collect(),
        })
        .collect()
}

fn events(mission: &Mission, plan: &Plan, place: &Placement) -> Vec<EventDto> {
    plan.events
        .iter()
        .map(|e| {
            let p = event_position(mission, plan, e);
            let (lat_deg, lon_deg) = place.lat_lon(p);
            EventDto {
                step: e.step,
                time_s: e.time_s,
                kind: Name::Borrowed(e.kind.name()),
                sam: e.kind.sam(),
                uav: e.kind.uav(),
                x_km: p[0],
                y_km: p[1],
                lat_deg,
                lon_deg,
                time: place.time(e.time_s),
            }
        })
        .collect()
}

fn routes(plan: &Plan, roles: &Roles, place: &Placement) -> Vec<RouteDto> {
    (0..plan.tracks.len())
        .map(|i| RouteDto {
            uav: i,
            role: roles.of(i),
            altitude_m: place.altitude_m(i),
            acceptance_radius_m: ACCEPTANCE_RADIUS_M,
            fidelity_m: ROUTE_FIDELITY_M,
            waypoints: waypoints(plan, i)
                .into_iter()
                .map(|w| {
                    let (lat_deg, lon_deg) = place.lat_lon(w.pos_km);
                    Waypoint {
                        t_s: w.t_s,
                        x_km: w.pos_km[0],
                        y_km: w.pos_km[1],
                        speed_mps: w.speed_mps,
                        lat_deg,
                        lon_deg,
                        time: place.time(w.t_s),
                    }
                })
                .collect(),
        })
        .collect()
}
