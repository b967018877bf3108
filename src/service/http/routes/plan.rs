//! `POST /plan` and `POST /plan/render`: plan a mission, answer it as JSON, GeoJSON or
//! a picture.

use axum::extract::State;
use axum::http::{header, HeaderMap};
use axum::response::{IntoResponse, Response};
use axum::Json;

use crate::api::ground::{uav_index, FileOptions, Firmware, GroundMission};
use crate::api::plan::{ModelRef, PlanRequest, PlanResponse, RobustnessDto};
use crate::api::PlanGeoJson;
use crate::geo::GeoOrigin;
use crate::planner::search::Searched;
use crate::render::{picture_title, plan_svg, PlannedBy};
use crate::service::app::app_state::AppState;
use crate::service::app::plan_job::PlanJob;
use crate::service::app::planning::{self, Planned};
use crate::service::error::{ApiError, Problem};
use crate::service::http::extract::{AppJson, AppQuery};
use crate::service::http::negotiate::{picture_form, plan_form, AnswerForm, PlanQuery};

/// The error answers shared by every route that plans (`/plan`, `/plan/render`), for
/// the OpenAPI document: one list, so the routes cannot drift apart.
#[derive(utoipa::IntoResponses)]
#[allow(dead_code)] // Only the OpenAPI document reads it.
enum PlanErrors {
    /// Malformed JSON or query.
    #[response(status = 400, content_type = "application/problem+json")]
    BadRequest(Problem),
    /// Missing or wrong bearer token (when authentication is on).
    #[response(status = 401, content_type = "application/problem+json")]
    Unauthorized(Problem),
    /// Unknown scenario or model.
    #[response(status = 404, content_type = "application/problem+json")]
    NotFound(Problem),
    /// Request timeout.
    #[response(status = 408, content_type = "application/problem+json")]
    Timeout(Problem),
    /// Body too large.
    #[response(status = 413, content_type = "application/problem+json")]
    TooLarge(Problem),
    /// Not JSON.
    #[response(status = 415, content_type = "application/problem+json")]
    NotJson(Problem),
    /// Invalid situation or options, each field named.
    #[response(status = 422, content_type = "application/problem+json")]
    Invalid(Problem),
    /// Overloaded; retry after the Retry-After seconds.
    #[response(status = 503, content_type = "application/problem+json")]
    Unavailable(Problem),
}

/// `Server-Timing` (W3C): how long the search took, for browsers' and proxies' tools.
fn server_timing(searched: &Searched) -> (header::HeaderName, String) {
    (
        header::HeaderName::from_static("server-timing"),
        format!(
            "search;dur={:.3}",
            searched.report.compute.as_secs_f64() * 1e3
        ),
    )
}

/// Checks the request and plans it.
async fn plan_request(
    state: &AppState,
    req: &PlanRequest,
    form: AnswerForm,
) -> Result<Planned, ApiError> {
    // Served while draining too: readiness tells load balancers to stop sending, and
    // what they still send is answered until the listener closes.
    let job = PlanJob::new(&state.registry, &state.limits, req, form.needs_origin())?;
    planning::plan(state, job).await
}

/// Plan a mission.
///
/// Returns the decision sequence, trajectory, events and waypoints as JSON. Units may
/// be given in km or in latitude and longitude (WGS 84). With a geographic origin (the
/// request's `origin`, or the default for units in degrees): `format=geojson` (or
/// `Accept: application/geo+json`) gives the plan as a GeoJSON FeatureCollection;
/// `format=qgc` one UAV's QGroundControl `.plan` file and `format=wpl` its MAVLink
/// `QGC WPL 110` waypoint file (choose the UAV with `uav`, by index or role).
#[utoipa::path(
    post,
    path = "/plan",
    tag = "planning",
    params(PlanQuery),
    request_body(content = PlanRequest, examples(
        ("nominal" = (summary = "Nominal fighter-jammer start", value = json!({
            "scenario": "fighter-jammer",
            "situation": {"uavs": [{"x_km": 40.0, "y_km": 40.0}, {"x_km": 30.0, "y_km": 30.0}], "sams": [{"x_km": 80.0, "y_km": 80.0}]}
        }))),
        ("geojson" = (summary = "With a geographic origin, for format=geojson", value = json!({
            "scenario": "fighter-decoy",
            "situation": {"uavs": [{"x_km": 20.0, "y_km": 20.0}, {"x_km": 30.0, "y_km": 30.0}], "sams": [{"x_km": 80.0, "y_km": 80.0}]},
            "origin": {"lat_deg": 54.3, "lon_deg": 10.1}
        }))),
        ("degrees" = (summary = "Units in latitude and longitude, a start time and altitudes (for format=qgc or wpl too)", value = json!({
            "scenario": "fighter-jammer",
            "situation": {"uavs": [{"lat_deg": 54.66, "lon_deg": 10.72}, {"lat_deg": 54.57, "lon_deg": 10.57}], "sams": [{"lat_deg": 55.02, "lon_deg": 11.35}]},
            "origin": {"lat_deg": 54.3, "lon_deg": 10.1},
            "start_time": "2026-12-14T09:30:00Z",
            "altitude_m": [1000.0, 1200.0]
        }))),
        ("fixed_wing" = (summary = "A fixed-wing variant: turns and speed changes within its flight limits", value = json!({
            "scenario": "fighter-decoy-fixed-wing",
            "situation": {"uavs": [{"x_km": 40.0, "y_km": 40.0}, {"x_km": 30.0, "y_km": 30.0}], "sams": [{"x_km": 80.0, "y_km": 80.0}]}
        }))),
        ("replan" = (summary = "Re-plan the rest of a mission under way: 80 s in, the SAM found elsewhere", value = json!({
            "scenario": "fighter-decoy-fixed-wing",
            "state": {
                "elapsed_s": 80.0,
                "uavs": [
                    {"position": {"x_km": 52.1, "y_km": 49.8}, "heading_compass_deg": 45.0, "speed_mps": 180.0},
                    {"position": {"x_km": 44.0, "y_km": 41.5}, "heading_compass_deg": 50.0, "speed_mps": 150.0}
                ],
                "sams": [{"position": {"x_km": 85.0, "y_km": 78.0}, "cooldown_s": 0.0}]
            }
        })))
    )),
    responses(
        (status = 200, description = "The plan: JSON; GeoJSON with format=geojson; one UAV's QGroundControl .plan (JSON as application/vnd.qgroundcontrol.plan+json, `Content-Disposition: attachment`) with format=qgc, or its `QGC WPL 110` waypoint file (text) with format=wpl; a file's `Sead-Mission-End` header says where it ends and why (`loiter; t_s=96.0; lat_deg=…; lon_deg=…; why=\"circles at the last waypoint, where the plan has it lost to sam0\"`)", content(
            (PlanResponse = "application/json"),
            (PlanGeoJson = "application/geo+json"),
            (crate::api::ground::QgcPlan = "application/vnd.qgroundcontrol.plan+json"),
            (String = "text/plain", example = json!("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t54.6597281\t10.7219032\t0\t1\n"))
        )),
        (status = 406, description = "The Accept header allows neither JSON nor GeoJSON", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "format=qgc or wpl of a plan that does not succeed, without allow_unsuccessful=true: the outcome is named", body = Problem, content_type = "application/problem+json"),
        PlanErrors,
    ),
    security((), ("bearer" = []))
)]
pub async fn post_plan(
    State(state): State<AppState>,
    headers: HeaderMap,
    AppQuery(query): AppQuery<PlanQuery>,
    AppJson(req): AppJson<PlanRequest>,
) -> Result<Response, ApiError> {
    let form = plan_form(&query, &headers)?;
    let ground = GroundFile::of(&query, form)?;
    let Planned {
        job,
        searched,
        robustness,
    } = plan_request(&state, &req, form).await?;
    let timing = server_timing(&searched);
    let planned = Planned {
        job,
        searched,
        robustness,
    };
    match (form, planned.job.plan.place.origin) {
        (AnswerForm::GeoJson, Some(origin)) => {
            geojson_answer(&state, planned, origin, timing).await
        }
        (AnswerForm::Qgc | AnswerForm::Wpl, Some(origin)) => {
            let which = ground.ok_or_else(|| ApiError::Internal("no ground file".into()))?;
            ground_answer(&state, planned, origin, which, timing).await
        }
        (AnswerForm::GeoJson | AnswerForm::Qgc | AnswerForm::Wpl, None) => {
            Err(ApiError::Internal("origin checked but missing".into()))
        }
        _ => Ok(([timing], Json(json_answer(planned))).into_response()),
    }
}

/// The plan as the JSON answer.
fn json_answer(
    Planned {
        job,
        searched,
        robustness,
    }: Planned,
) -> PlanResponse {
    let mut answer = PlanResponse::without(
        job.plan.plan_id.clone(),
        &job.plan.mission,
        ModelRef::of(&job.policy),
        job.plan.deterministic(),
        &searched,
        &job.plan.place,
        &job.plan.omit,
    );
    if let (Some(r), Some(u)) = (&robustness, &job.plan.uncertainty) {
        answer.robustness = Some(RobustnessDto::new(r, u));
    }
    answer
}

/// The plan as GeoJSON. The geographic answers cost a geodesic solution per point (a
/// GeoJSON answer about 4× its JSON one): built and serialised off the async threads.
async fn geojson_answer(
    state: &AppState,
    Planned { job, searched, .. }: Planned,
    origin: GeoOrigin,
    timing: (header::HeaderName, String),
) -> Result<Response, ApiError> {
    let body = planning::on_cpu(state, move || {
        serde_json::to_vec(&PlanGeoJson::new(
            &job.plan.mission,
            &searched.plan,
            origin,
            job.plan.place.start,
            &job.plan.plan_id,
        ))
    })
    .await?
    .map_err(|e| ApiError::Internal(e.to_string()))?;
    let media = AnswerForm::GeoJson.media_type().to_string();
    Ok(([(header::CONTENT_TYPE, media), timing], body).into_response())
}

/// Which ground-station file a request asks for.
struct GroundFile {
    /// `Qgc` or `Wpl`.
    form: AnswerForm,
    /// The UAV, by index or role (`None`: the first).
    uav: Option<String>,
    /// The QGroundControl plan's firmware.
    firmware: Firmware,
    /// How the mission ends, and the acceptance radius.
    options: FileOptions,
    /// Give the file of a plan that does not succeed.
    allow_unsuccessful: bool,
}

impl GroundFile {
    /// The ground-station file `query` asks for with `form` (none for the other
    /// forms: they refuse `uav` and `firmware`, and the file's other parameters have
    /// no effect on them).
    fn of(query: &PlanQuery, form: AnswerForm) -> Result<Option<GroundFile>, ApiError> {
        if form != AnswerForm::Qgc && query.firmware.is_some() {
            return Err(ApiError::BadQuery(
                "`firmware` is for QGroundControl plans: use it with format=qgc".into(),
            ));
        }
        // The numbers are checked whatever the form (the schema states their ranges);
        // with another form than a ground file they have no effect.
        let within = |name: &str, v: Option<f64>, lo: f64, hi: f64, unit: &str| match v {
            Some(x) if !(lo..=hi).contains(&x) => Err(ApiError::BadQuery(format!(
                "`{name}` must be between {lo} and {hi} {unit} (got {x})"
            ))),
            v => Ok(v),
        };
        let radius = within(
            "acceptance_radius_m",
            query.acceptance_radius_m,
            10.0,
            5000.0,
            "m",
        )?;
        let takeoff = within(
            "takeoff_alt_m",
            query.takeoff_alt_m,
            10.0,
            20_000.0,
            "m above home",
        )?;
        let home = query.home.as_deref().map(parse_home).transpose()?;
        if !matches!(form, AnswerForm::Qgc | AnswerForm::Wpl) {
            if query.uav.is_some() {
                return Err(ApiError::BadQuery(
                    "`uav` chooses the UAV of a ground-station file: use it with format=qgc or format=wpl"
                        .into(),
                ));
            }
            return Ok(None);
        }
        Ok(Some(GroundFile {
            form,
            uav: query.uav.clone(),
            firmware: query.firmware.unwrap_or_default(),
            options: FileOptions {
                end: query.end,
                acceptance_radius_m: radius.unwrap_or(FileOptions::default().acceptance_radius_m),
                takeoff_alt_m: takeoff,
                home,
            },
            allow_unsuccessful: query.allow_unsuccessful.unwrap_or(false),
        }))
    }
}

/// `lat,lon` degrees as a home position `[lat, lon]` (400 naming what is wrong).
fn parse_home(s: &str) -> Result<[f64; 2], ApiError> {
    let bad = |why: String| ApiError::BadQuery(format!("`home`: {why}"));
    let (lat, lon) = s
        .split_once(',')
        .ok_or_else(|| bad("give it as lat,lon in degrees (54.66,10.72)".into()))?;
    // Decimal degrees as the schema's pattern writes them: a sign, no leading zeros,
    // no exponent.
    let num = |v: &str| {
        let digits = v.strip_prefix('-').unwrap_or(v);
        let (int, frac) = digits.split_once('.').unwrap_or((digits, "0"));
        let plain = |d: &str| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit());
        if !(plain(int) && plain(frac) && (int == "0" || !int.starts_with('0'))) {
            return Err(bad(format!("{v:?} is not decimal degrees")));
        }
        v.parse::<f64>()
            .map_err(|_| bad(format!("{v:?} is not a number")))
    };
    let (lat, lon) = (num(lat)?, num(lon)?);
    let errors = crate::geo::check_lat_lon(lat, lon);
    match errors.iter().next() {
        Some(e) => Err(bad(format!("{} {}", e.field, e.message))),
        None => Ok([lat, lon]),
    }
}

/// The header of a ground-station file that says where the file ends and why
/// ([`MissionEnd::header_value`](crate::api::ground::MissionEnd::header_value)).
pub const MISSION_END: &str = "sead-mission-end";

/// One UAV's ground-station file, as an attachment, built off the async threads.
async fn ground_answer(
    state: &AppState,
    Planned { job, searched, .. }: Planned,
    origin: GeoOrigin,
    which: GroundFile,
    timing: (header::HeaderName, String),
) -> Result<Response, ApiError> {
    let i = uav_index(&job.plan.mission, which.uav.as_deref()).map_err(ApiError::BadQuery)?;
    let outcome = &searched.plan.outcome;
    if !outcome.is_success() && !which.allow_unsuccessful {
        return Err(ApiError::Unsuccessful(outcome.caption()));
    }
    let form = which.form;
    let (body, name, end) = planning::on_cpu(state, move || {
        let m = GroundMission::new(
            &job.plan.mission,
            &searched.plan,
            origin,
            &job.plan.place,
            i,
            which.options,
        );
        // A file of a plan that does not succeed says so in its name.
        let ext = |e: &str| GroundMission::marked_ext(&searched.plan.outcome, e);
        let end = m.end.header_value();
        if form == AnswerForm::Qgc {
            serde_json::to_vec_pretty(&m.to_qgc(which.firmware))
                .map(|b| (b, m.file_name(&job.plan.plan_id, &ext("plan")), end))
        } else {
            Ok((
                m.to_wpl().into_bytes(),
                m.file_name(&job.plan.plan_id, &ext("waypoints")),
                end,
            ))
        }
    })
    .await?
    .map_err(|e| ApiError::Internal(e.to_string()))?;
    let disposition = format!("attachment; filename=\"{name}\"");
    Ok((
        [
            (header::CONTENT_TYPE, form.media_type().to_string()),
            (header::CONTENT_DISPOSITION, disposition),
            (header::HeaderName::from_static(MISSION_END), end),
            timing,
        ],
        body,
    )
        .into_response())
}

/// Draw a mission plan.
///
/// Plans like `POST /plan` and returns the picture in the paper's style (Figs. 7, 9,
/// 11, 13): the map grid in km, each unit's start and track, the SAM's ranges
/// (unjammed and jammed), the fighter's attack and the jammer's jam range, the events
/// with their times and the outcome. SVG by default; PNG with `Accept: image/png`.
#[utoipa::path(
    post,
    path = "/plan/render",
    tag = "planning",
    request_body(content = PlanRequest, examples(
        ("nominal" = (summary = "Nominal fighter-decoy start", value = json!({
            "scenario": "fighter-decoy",
            "situation": {"uavs": [{"x_km": 20.0, "y_km": 20.0}, {"x_km": 30.0, "y_km": 30.0}], "sams": [{"x_km": 80.0, "y_km": 80.0}]}
        })))
    )),
    responses(
        (status = 200, description = "The picture", content(
            (String = "image/svg+xml", example = json!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"920\" height=\"720\">…</svg>")),
            (Vec<u8> = "image/png")
        )),
        (status = 406, description = "The Accept header allows neither SVG nor PNG", body = Problem, content_type = "application/problem+json"),
        PlanErrors,
    ),
    security((), ("bearer" = []))
)]
pub async fn post_plan_render(
    State(state): State<AppState>,
    headers: HeaderMap,
    AppJson(req): AppJson<PlanRequest>,
) -> Result<Response, ApiError> {
    let form = picture_form(&headers)?;
    #[cfg(not(feature = "png"))]
    if form == AnswerForm::Png {
        return Err(ApiError::NotAcceptable(
            "image/svg+xml (this build has no PNG renderer)",
        ));
    }
    let Planned { job, searched, .. } = plan_request(&state, &req, form).await?;
    let plan = searched.plan;
    let title = picture_title(
        &job.plan.mission.scenario().name,
        &PlannedBy::Model(job.policy.meta().model_name.clone()),
    );
    // Drawing (and above all rasterising: ~20–30 ms for a PNG) is CPU work: off the
    // async threads, and under the same admission and worker limits as a rollout.
    let bytes = planning::on_cpu(&state, move || -> Result<Vec<u8>, String> {
        let svg = plan_svg(&job.plan.mission, &plan, &title);
        #[cfg(feature = "png")]
        if form == AnswerForm::Png {
            return crate::render::svg_to_png(&svg);
        }
        Ok(svg.into_bytes())
    })
    .await?
    .map_err(ApiError::Internal)?;
    Ok(([(header::CONTENT_TYPE, form.media_type())], bytes).into_response())
}
