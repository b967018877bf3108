//! The handlers, the JSON extractor that reports body errors as problem details, and
//! the bearer-token check.

use std::sync::atomic::Ordering;
use std::time::Instant;

use axum::body::Body;
use axum::extract::rejection::JsonRejection;
use axum::extract::{FromRequest, Path, Request, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::Json;
use sha2::{Digest, Sha256};

use super::dto::{
    plan_response, scenario_info, Health, ModelInfoDto, ModelList, ModelRef, PlanFormat,
    PlanGeoJson, PlanQuery, PlanRequest, PlanResponse, ScenarioList,
};
use super::error::{ApiError, FieldError, Problem};
use super::state::AppState;
use tokio::sync::OwnedSemaphorePermit;

use crate::geo::{self, GeoOrigin};
use crate::planner::{plan, Controller, Plan, PlanError, Stochastic};
use crate::policy::OnnxPolicy;
use crate::render;
use crate::sim::Situation;

/// `Json` whose rejections are [`ApiError`]s.
pub struct AppJson<T>(pub T);

impl<S, T> FromRequest<S> for AppJson<T>
where
    Json<T>: FromRequest<S, Rejection = JsonRejection>,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        match Json::<T>::from_request(req, state).await {
            Ok(Json(v)) => Ok(AppJson(v)),
            Err(JsonRejection::JsonSyntaxError(e)) => Err(ApiError::MalformedJson(e.body_text())),
            Err(JsonRejection::JsonDataError(e)) => Err(ApiError::Schema(e.body_text())),
            Err(JsonRejection::MissingJsonContentType(_)) => Err(ApiError::UnsupportedMediaType),
            Err(JsonRejection::BytesRejection(e))
                if e.status() == StatusCode::PAYLOAD_TOO_LARGE =>
            {
                Err(ApiError::TooLarge)
            }
            Err(e) => Err(ApiError::MalformedJson(e.body_text())),
        }
    }
}

/// Requires `Authorization: Bearer <token>` when authentication is on.
pub async fn require_auth(
    State(state): State<AppState>,
    req: Request<Body>,
    next: Next,
) -> Response {
    if let Some(tokens) = &state.tokens {
        let token = req
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        if !token.is_some_and(|t| tokens.accepts(t)) {
            return ApiError::Unauthorized.into_response();
        }
    }
    next.run(req).await
}

fn model_ref(p: &OnnxPolicy) -> ModelRef {
    ModelRef {
        name: p.meta().model_name.clone(),
        version: p.meta().model_version.clone(),
        sha256: p.sha256().to_string(),
        algorithm: p.meta().algorithm.clone(),
    }
}

fn model_info(state: &AppState, p: &OnnxPolicy) -> ModelInfoDto {
    let m = p.meta();
    ModelInfoDto {
        name: m.model_name.clone(),
        version: m.model_version.clone(),
        scenario: m.scenario.clone(),
        default_for_scenario: state.registry.defaults.get(&m.scenario) == Some(&m.model_name),
        algorithm: m.algorithm.clone(),
        sha256: p.sha256().to_string(),
        observation: format!("{}/{}", m.obs_layout.name(), m.obs_layout.version()),
        obs_dim: m.obs_dim,
        action_layout: m.action_layout.clone(),
        act_dim: m.act_dim,
        train_seed: m.train_seed,
        train_steps: m.train_steps,
        eval: m.eval.clone(),
    }
}

/// `Query` whose rejections are [`ApiError`]s.
pub struct AppQuery<T>(pub T);

impl<S, T> axum::extract::FromRequestParts<S> for AppQuery<T>
where
    T: serde::de::DeserializeOwned,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut axum::http::request::Parts,
        state: &S,
    ) -> Result<Self, Self::Rejection> {
        axum::extract::Query::<T>::from_request_parts(parts, state)
            .await
            .map(|q| AppQuery(q.0))
            .map_err(|e| ApiError::BadQuery(e.body_text()))
    }
}

/// A checked request, ready to roll out.
struct Prepared {
    plan_id: String,
    policy: std::sync::Arc<OnnxPolicy>,
    scenario: crate::sim::Scenario,
    situation: Situation,
    deterministic: bool,
    seed: u64,
    origin: Option<GeoOrigin>,
}

/// A finished plan with what produced it.
struct Planned {
    prep: Prepared,
    plan: Plan,
}

/// Resolves the model and checks every field of the request, reporting every problem
/// at once. `need_origin`: the output is GeoJSON, so `origin` is required.
fn prepare(state: &AppState, req: &PlanRequest, need_origin: bool) -> Result<Prepared, ApiError> {
    if !state.ready.load(Ordering::SeqCst) {
        return Err(ApiError::NotReady);
    }
    // Which model.
    let name = match (&req.model, &req.scenario) {
        (Some(m), _) => m.clone(),
        (None, Some(s)) => state.registry.defaults.get(s).cloned().ok_or_else(|| {
            let known: Vec<&String> = state.registry.defaults.keys().collect();
            ApiError::NotFound(format!(
                "no model for scenario `{s}` (scenarios served: {known:?})"
            ))
        })?,
        (None, None) => {
            return Err(ApiError::InvalidSituation(vec![FieldError {
                field: "scenario".into(),
                message: "give `scenario` or `model`".into(),
            }]))
        }
    };
    let policy = state.registry.models.get(&name).cloned().ok_or_else(|| {
        let known: Vec<&String> = state.registry.models.keys().collect();
        ApiError::NotFound(format!("no model named `{name}` (loaded: {known:?})"))
    })?;
    let mut scenario = policy.scenario().clone();
    if let Some(s) = &req.scenario {
        if s != &scenario.name {
            return Err(ApiError::InvalidSituation(vec![FieldError {
                field: "model".into(),
                message: format!("model `{name}` plays `{}`, not `{s}`", scenario.name),
            }]));
        }
    }
    // Options and situation, every problem reported at once.
    let mut errors = Vec::new();
    if let Some(m) = req.max_steps {
        if m == 0 || m > state.max_steps {
            errors.push(FieldError {
                field: "max_steps".into(),
                message: format!("must be between 1 and {} (got {m})", state.max_steps),
            });
        } else {
            scenario.max_steps = m;
        }
    }
    if req.seed.is_some_and(|s| s > i64::MAX as u64) {
        errors.push(FieldError {
            field: "seed".into(),
            message: format!("must be between 0 and {}", i64::MAX),
        });
    }
    let deterministic = req.deterministic.unwrap_or(true);
    if !deterministic && policy.meta().log_std.is_none() {
        errors.push(FieldError {
            field: "deterministic".into(),
            message: format!(
                "model `{name}` records no policy standard deviation; only deterministic plans"
            ),
        });
    }
    let origin = match req.origin {
        Some(o) => match GeoOrigin::new(o.lat_deg, o.lon_deg) {
            Ok(o) => Some(o),
            Err(bad) => {
                errors.extend(bad.into_iter().map(|(f, message)| FieldError {
                    field: format!("origin.{f}"),
                    message,
                }));
                None
            }
        },
        None => {
            if need_origin {
                errors.push(FieldError {
                    field: "origin".into(),
                    message: "GeoJSON output needs the map's geographic origin \
                              ({\"lat_deg\": …, \"lon_deg\": …})"
                        .into(),
                });
            }
            None
        }
    };
    let situation = Situation {
        uavs: req
            .situation
            .uavs
            .iter()
            .map(|p| [p.x_km, p.y_km])
            .collect(),
        sams: req
            .situation
            .sams
            .iter()
            .map(|p| [p.x_km, p.y_km])
            .collect(),
    };
    for (field, message) in situation.problems(&scenario) {
        errors.push(FieldError {
            field: format!("situation.{field}"),
            message,
        });
    }
    if !errors.is_empty() {
        return Err(ApiError::InvalidSituation(errors));
    }
    let mut hasher = Sha256::new();
    hasher.update(serde_json::to_vec(req).map_err(|e| ApiError::Internal(e.to_string()))?);
    hasher.update(policy.sha256().as_bytes());
    let plan_id = format!("{:x}", hasher.finalize())[..32].to_string();
    tracing::Span::current().record("plan_id", plan_id.as_str());
    Ok(Prepared {
        plan_id,
        policy,
        scenario,
        situation,
        deterministic,
        seed: req.seed.unwrap_or(0),
        origin,
    })
}

/// The permits any CPU task of a request holds while it runs on the blocking pool:
/// admission (refused at once with 503 beyond `max_in_flight`), then a worker (waited
/// for; `workers` of them bound the CPU in use).
async fn cpu_permits(
    state: &AppState,
) -> Result<(OwnedSemaphorePermit, OwnedSemaphorePermit), ApiError> {
    let admitted = state
        .admission
        .clone()
        .try_acquire_owned()
        .map_err(|_| ApiError::Overloaded(state.max_in_flight))?;
    let worker = state
        .workers
        .clone()
        .acquire_owned()
        .await
        .map_err(|e| ApiError::Internal(e.to_string()))?;
    Ok((admitted, worker))
}

/// Admission, then a worker, then the rollout on the blocking pool; records metrics.
async fn execute(state: &AppState, prep: Prepared) -> Result<Planned, ApiError> {
    let (admitted, worker) = cpu_permits(state).await?;
    metrics::gauge!("sead_plans_in_flight").increment(1.0);
    let _in_flight = scopeguard(|| metrics::gauge!("sead_plans_in_flight").decrement(1.0));
    let sc = prep.scenario.clone();
    let situation = prep.situation.clone();
    let pol = prep.policy.clone();
    let (deterministic, seed) = (prep.deterministic, prep.seed);
    // The permits move into the task: if the request times out and this future is
    // dropped, the rollout still runs to its end on the blocking pool, and its worker
    // stays taken until then, so timeouts cannot over-subscribe the CPU.
    let result = tokio::task::spawn_blocking(move || {
        let _permits = (admitted, worker);
        let t0 = Instant::now();
        let timed = Timed::new(pol.as_ref());
        let out = if deterministic {
            plan(&sc, &situation, &timed)
        } else {
            let log_std = pol.meta().log_std.clone().unwrap_or_default();
            let stochastic = Stochastic::new(&timed, log_std, seed);
            plan(&sc, &situation, &stochastic as &dyn Controller)
        };
        metrics::histogram!("sead_inference_seconds").record(timed.total().as_secs_f64());
        (out, t0.elapsed())
    })
    .await
    .map_err(|e| ApiError::Internal(format!("planning task failed: {e}")))?;
    let (plan_result, elapsed) = result;
    let p = plan_result.map_err(|e| match e {
        PlanError::Env(e) => ApiError::InvalidSituation(vec![FieldError {
            field: "situation".into(),
            message: e.to_string(),
        }]),
        PlanError::Runtime(e) => ApiError::Internal(e.to_string()),
    })?;
    metrics::histogram!("sead_plan_compute_seconds").record(elapsed.as_secs_f64());
    metrics::counter!("sead_plans_total", "scenario" => prep.scenario.name.clone(), "outcome" => p.outcome.label()).increment(1);
    metrics::counter!("sead_steps_simulated_total").increment(p.steps as u64);
    tracing::info!(
        plan_id = prep.plan_id,
        outcome = p.outcome.label(),
        steps = p.steps,
        compute_us = elapsed.as_micros() as u64,
        "planned"
    );
    Ok(Planned { prep, plan: p })
}

/// Media types named in an `Accept` header, in order, without those refused by `q=0`.
fn accepted(headers: &HeaderMap) -> Vec<String> {
    headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .filter_map(|item| {
            let mut parts = item.split(';').map(str::trim);
            let media = parts.next()?.to_ascii_lowercase();
            let refused = parts.any(|p| {
                p.strip_prefix("q=")
                    .and_then(|q| q.trim().parse::<f32>().ok())
                    == Some(0.0)
            });
            (!media.is_empty() && !refused).then_some(media)
        })
        .collect()
}

/// Media type of GeoJSON (RFC 7946).
pub const GEO_JSON: &str = "application/geo+json";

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
    /// Overloaded or not ready; retry after the Retry-After seconds.
    #[response(status = 503, content_type = "application/problem+json")]
    Unavailable(Problem),
}

/// Plan a mission.
///
/// Returns the decision sequence, trajectory, events and waypoints as JSON; with
/// `format=geojson` (or `Accept: application/geo+json`) and an `origin`, the plan as a
/// GeoJSON FeatureCollection instead.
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
        })))
    )),
    responses(
        (status = 200, description = "The plan (JSON, or GeoJSON with format=geojson)", content(
            (PlanResponse = "application/json"),
            (PlanGeoJson = "application/geo+json")
        )),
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
    let geojson = match query.format {
        Some(f) => f == PlanFormat::Geojson,
        None => accepted(&headers).first().is_some_and(|m| m == GEO_JSON),
    };
    let prep = prepare(&state, &req, geojson)?;
    let done = execute(&state, prep).await?;
    let Planned { prep, plan: p } = done;
    if geojson {
        let origin = prep
            .origin
            .ok_or_else(|| ApiError::Internal("origin checked but missing".into()))?;
        let body = geo::plan_geojson(&prep.scenario, &prep.situation, &p, origin, &prep.plan_id);
        return Ok(([(header::CONTENT_TYPE, GEO_JSON)], Json(body)).into_response());
    }
    Ok(Json(plan_response(
        prep.plan_id,
        &prep.scenario,
        model_ref(&prep.policy),
        prep.deterministic,
        &p,
    ))
    .into_response())
}

/// Which picture format an `Accept` header asks for: the first of SVG or PNG it names
/// (`image/*`, `*/*` or no header mean SVG).
fn picture_format(headers: &HeaderMap) -> Result<bool, ApiError> {
    let media = accepted(headers);
    if media.is_empty() {
        return Ok(false);
    }
    for m in &media {
        match m.as_str() {
            "image/svg+xml" | "image/*" | "*/*" => return Ok(false),
            "image/png" => return Ok(true),
            _ => {}
        }
    }
    Err(ApiError::NotAcceptable("image/svg+xml, image/png"))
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
    let png = picture_format(&headers)?;
    #[cfg(not(feature = "png"))]
    if png {
        return Err(ApiError::NotAcceptable(
            "image/svg+xml (this build has no PNG renderer)",
        ));
    }
    let prep = prepare(&state, &req, false)?;
    let Planned { prep, plan: p } = execute(&state, prep).await?;
    let title = format!(
        "{} — model {}",
        prep.scenario.name,
        prep.policy.meta().model_name
    );
    // Drawing (and above all rasterising: ~20–30 ms for a PNG) is CPU work: off the
    // async threads, and under the same admission and worker limits as a rollout.
    let permits = cpu_permits(&state).await?;
    let picture =
        tokio::task::spawn_blocking(move || -> Result<(Vec<u8>, &'static str), String> {
            let _permits = permits;
            let svg = render::plan_svg(&prep.scenario, &prep.situation, &p, &title);
            if png {
                #[cfg(feature = "png")]
                return render::svg_to_png(&svg).map(|b| (b, "image/png"));
            }
            Ok((svg.into_bytes(), "image/svg+xml"))
        })
        .await
        .map_err(|e| ApiError::Internal(format!("render task failed: {e}")))?
        .map_err(ApiError::Internal)?;
    let (bytes, media) = picture;
    Ok(([(header::CONTENT_TYPE, media)], bytes).into_response())
}

/// The scenarios served, with their units, ranges and nominal starts (what a front end
/// needs to set up a situation).
#[utoipa::path(get, path = "/scenarios", tag = "planning",
    responses(
        (status = 200, description = "Scenarios served", body = ScenarioList),
        (status = 401, description = "Missing or wrong bearer token", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn list_scenarios(State(state): State<AppState>) -> Json<ScenarioList> {
    Json(ScenarioList {
        scenarios: state
            .registry
            .defaults
            .values()
            .filter_map(|m| state.registry.models.get(m))
            .map(|p| scenario_info(p.scenario(), &p.meta().model_name))
            .collect(),
    })
}

/// A controller that sums the time spent inside another (ONNX inference), for the
/// `sead_inference_seconds` metric.
struct Timed<'a> {
    inner: &'a dyn Controller,
    total: std::cell::Cell<std::time::Duration>,
}

impl<'a> Timed<'a> {
    fn new(inner: &'a dyn Controller) -> Self {
        Timed {
            inner,
            total: std::cell::Cell::new(std::time::Duration::ZERO),
        }
    }
    fn total(&self) -> std::time::Duration {
        self.total.get()
    }
}

impl Controller for Timed<'_> {
    fn act(&self, env: &crate::sim::Env, obs: &[f32]) -> Result<Vec<f32>, PlanError> {
        let t0 = Instant::now();
        let a = self.inner.act(env, obs);
        self.total.set(self.total.get() + t0.elapsed());
        a
    }
}

struct Guard<F: FnMut()>(F);
impl<F: FnMut()> Drop for Guard<F> {
    fn drop(&mut self) {
        (self.0)()
    }
}
fn scopeguard<F: FnMut()>(f: F) -> Guard<F> {
    Guard(f)
}

/// List the loaded models with their contract and evaluation.
#[utoipa::path(get, path = "/models", tag = "models",
    responses(
        (status = 200, description = "Loaded models", body = ModelList),
        (status = 401, description = "Missing or wrong bearer token", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn list_models(State(state): State<AppState>) -> Json<ModelList> {
    Json(ModelList {
        models: state
            .registry
            .models
            .values()
            .map(|p| model_info(&state, p))
            .collect(),
    })
}

/// One loaded model.
#[utoipa::path(get, path = "/models/{name}", tag = "models",
    params(("name" = String, Path, description = "Model name")),
    responses(
        (status = 200, description = "The model", body = ModelInfoDto),
        (status = 401, description = "Missing or wrong bearer token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such model", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn get_model(
    State(state): State<AppState>,
    Path(name): Path<String>,
) -> Result<Json<ModelInfoDto>, ApiError> {
    state
        .registry
        .models
        .get(&name)
        .map(|p| Json(model_info(&state, p)))
        .ok_or_else(|| ApiError::NotFound(format!("no model named `{name}`")))
}

/// Liveness: the process is up.
#[utoipa::path(get, path = "/healthz", tag = "health",
    responses((status = 200, description = "Alive", body = Health)))]
pub async fn healthz(State(state): State<AppState>) -> Json<Health> {
    Json(Health {
        status: "ok".into(),
        models: state.registry.models.len(),
    })
}

/// Readiness: models loaded and not draining (the KServe v2 live/ready split).
#[utoipa::path(get, path = "/readyz", tag = "health",
    responses(
        (status = 200, description = "Ready", body = Health),
        (status = 503, description = "Draining or no models", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Health>, ApiError> {
    if state.is_ready() {
        Ok(Json(Health {
            status: "ready".into(),
            models: state.registry.models.len(),
        }))
    } else {
        Err(ApiError::NotReady)
    }
}

/// Prometheus metrics, text format.
#[utoipa::path(get, path = "/metrics", tag = "health",
    responses((status = 200, description = "Prometheus text exposition", body = String, content_type = "text/plain")))]
pub async fn metrics_text() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/plain; version=0.0.4")],
        super::metrics::handle().render(),
    )
}
