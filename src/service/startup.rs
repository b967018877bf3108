//! Start-up and serving: `Application::build` loads and checks every model and binds
//! the listener (reading the real port back, so port 0 works in tests); `run` serves
//! (through [`crate::service::http::server`]) until the shutdown future resolves, then turns readiness
//! off, keeps serving for the drain period, stops accepting and lets in-flight requests
//! finish.

use std::future::Future;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use axum::extract::DefaultBodyLimit;
use axum::http::{HeaderValue, Method, StatusCode};
use axum::routing::{get, post};
use axum::Router;
use tokio::net::TcpListener;
use tokio::sync::Semaphore;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::TraceLayer;
use utoipa::OpenApi;
use utoipa_swagger_ui::SwaggerUi;

use crate::api::plan::Limits;
use crate::planner::robust::Uncertainty;
use crate::planner::search::{Actions, SearchMode, SearchOptions};
use crate::policy::runtime::default_library_path;
use crate::policy::{init_runtime, OnnxPolicy};
use crate::service::app::app_state::AppState;
use crate::service::app::registry::Registry;
use crate::service::app::tokens::TokenStore;
use crate::service::error::problem_layer;
use crate::service::http::auth::require_auth;
use crate::service::http::openapi::ApiDoc;
use crate::service::http::routes::{health, models, page, plan, scenarios};
use crate::service::http::server::ConnLimits;
use crate::service::settings::ServeConfig;

/// A built, bound, not yet running service.
pub struct Application {
    listener: TcpListener,
    router: Router,
    state: AppState,
    drain: Duration,
    limits: ConnLimits,
    /// The probes' own listener and router, when `--health-addr` is set.
    health: Option<(TcpListener, Router)>,
    /// SIGHUP, listened for from `build` on: a hang-up that comes once the service
    /// says it is serving reloads the tokens and never meets the default action (end).
    hangup: crate::service::app::tokens::Hangup,
}

/// Most connections the probes' listener keeps open: kubelets and scrapers open a few.
const HEALTH_CONNECTIONS: usize = 16;

fn model_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("reading model folder {}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x == "onnx"))
                .collect();
            found.sort();
            files.extend(found);
        } else if p.is_file() {
            files.push(p.clone());
        } else {
            bail!("model path {} does not exist", p.display());
        }
    }
    if files.is_empty() {
        bail!("no .onnx models found in {:?}", paths);
    }
    Ok(files)
}

/// The simulator steps admitted at once (see `ServeConfig::max_steps_in_flight`):
/// as configured, or the workers × the worst case of the largest plan `limits` allow;
/// at most `u32::MAX`, the most one wait can ask for.
fn work_capacity(cfg: &ServeConfig, limits: &Limits, workers: usize) -> u32 {
    let steps = if cfg.max_steps_in_flight > 0 {
        cfg.max_steps_in_flight
    } else {
        let largest = Actions::Mean(SearchOptions {
            mode: SearchMode::Best,
            candidates: limits.candidates as usize,
            iterations: limits.iterations as usize,
            step_budget: limits.search_steps,
            ..SearchOptions::default()
        });
        let uncertainty = Uncertainty {
            sam_pos_std_km: 0.0,
            uav_pos_std_km: 0.0,
            samples: limits.samples as usize,
            seed: 0,
        };
        largest
            .worst_case_steps(limits.max_steps, Some(&uncertainty))
            .saturating_mul(workers.max(1) as u64)
    };
    steps.clamp(1, u64::from(u32::MAX)) as u32
}

/// The probes' router: health, readiness and metrics only, with the security headers
/// and problem details of every answer.
fn health_router(state: AppState) -> Router {
    Router::new()
        .route("/healthz", get(health::healthz))
        .route("/readyz", get(health::readyz))
        .route("/metrics", get(health::metrics_text))
        .with_state(state)
        .layer(TimeoutLayer::with_status_code(
            StatusCode::REQUEST_TIMEOUT,
            Duration::from_secs(5),
        ))
        .layer(axum::middleware::from_fn(problem_layer))
        .layer(axum::middleware::from_fn(
            crate::service::http::layers::security_headers,
        ))
}

/// The CORS layer: none unless `cfg` names origins; then GET and POST with a JSON body
/// and a token, and the headers a front end reads off a file download.
fn cors(cfg: &ServeConfig) -> CorsLayer {
    if cfg.cors_origins.is_empty() {
        CorsLayer::new()
    } else {
        let origins: Vec<HeaderValue> = cfg
            .cors_origins
            .iter()
            .filter_map(|o| o.parse().ok())
            .collect();
        CorsLayer::new()
            .allow_origin(AllowOrigin::list(origins))
            .allow_methods([Method::GET, Method::POST])
            .allow_headers([
                axum::http::header::CONTENT_TYPE,
                axum::http::header::AUTHORIZATION,
            ])
            // A front end in another origin reads a file's name and where it ends.
            .expose_headers([
                axum::http::header::CONTENT_DISPOSITION,
                axum::http::HeaderName::from_static(
                    crate::service::http::routes::plan::MISSION_END,
                ),
            ])
    }
}

/// Builds the router over `state` (no listener: tests may drive it with `oneshot`).
pub fn router(state: AppState, cfg: &ServeConfig) -> Router {
    let guarded = Router::new()
        .route("/plan", post(plan::post_plan))
        .route("/plan/render", post(plan::post_plan_render))
        .route("/scenarios", get(scenarios::list_scenarios))
        .route("/models", get(models::list_models))
        .route("/models/{name}", get(models::get_model))
        .route_layer(axum::middleware::from_fn_with_state(
            state.clone(),
            require_auth,
        ));
    let open = Router::new()
        .route("/healthz", get(health::healthz))
        .route("/readyz", get(health::readyz))
        .route("/metrics", get(health::metrics_text))
        .route("/", get(page::index))
        .route("/assets/{file}", get(page::asset))
        .merge(SwaggerUi::new("/docs").url("/openapi.json", ApiDoc::openapi()));
    let cors = cors(cfg);
    // Outermost first: the access log and the security headers see every answer; the
    // metrics wrap the timeout, so 408s are counted; problem details wrap everything
    // that can answer an error; oversized bodies are refused before anything reads them.
    guarded
        .merge(open)
        .with_state(state)
        .layer(DefaultBodyLimit::max(cfg.max_body_bytes))
        .layer(axum::middleware::from_fn_with_state(
            cfg.max_body_bytes,
            crate::service::http::layers::refuse_oversized,
        ))
        .layer(axum::middleware::from_fn(
            crate::service::http::layers::refuse_codings,
        ))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::REQUEST_TIMEOUT,
            Duration::from_secs_f64(cfg.request_timeout_s.max(0.001)),
        ))
        .layer(cors)
        .layer(axum::middleware::from_fn(problem_layer))
        .layer(axum::middleware::from_fn(crate::service::metrics::track))
        .layer(axum::middleware::from_fn(
            crate::service::http::layers::security_headers,
        ))
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(|req: &axum::http::Request<_>| {
                    // The path only, and at most 200 bytes of it: a query or a long path
                    // is the client's to send, not the log's to keep.
                    let path = req.uri().path();
                    let path = &path[..path.floor_char_boundary(200)];
                    tracing::info_span!(
                        "request",
                        method = crate::service::metrics::method_label(req.method()),
                        path,
                        plan_id = tracing::field::Empty
                    )
                })
                // Error answers are logged where they arise (internal errors at ERROR,
                // load shedding rate-limited), not once more per 5xx here.
                .on_failure(()),
        )
}

/// Every model of `cfg.models`, loaded with `workers` sessions each.
fn load_models(
    cfg: &ServeConfig,
    env: &'static ort::environment::Environment,
    workers: usize,
) -> Result<Registry> {
    let mut registry = Registry::default();
    for file in model_files(&cfg.models)? {
        let policy = OnnxPolicy::load(env, &file, workers)
            .with_context(|| format!("loading model {}", file.display()))?;
        tracing::info!(
            model = %policy.meta().model_name,
            scenario = %policy.meta().scenario,
            sha256 = %policy.sha256(),
            file = %file.display(),
            "model loaded"
        );
        registry.insert(policy).map_err(anyhow::Error::msg)?;
    }
    Ok(registry)
}

/// The connection limits of `cfg` (the body timeout kept within the request timeout).
fn conn_limits(cfg: &ServeConfig) -> ConnLimits {
    let cap = cfg.connection_cap();
    if cap < cfg.max_connections {
        tracing::warn!(
            max_connections = cfg.max_connections,
            cap,
            "connection cap lowered to stay below the file-descriptor limit"
        );
    }
    let secs = |s: f64| Duration::from_secs_f64(s.max(0.001));
    let request_timeout = secs(cfg.request_timeout_s);
    ConnLimits {
        max_connections: cap,
        header_timeout: secs(cfg.header_timeout_s),
        body_timeout: secs(cfg.body_timeout_s).min(request_timeout),
        idle_timeout: secs(cfg.idle_timeout_s),
        grace: request_timeout + Duration::from_secs(5),
    }
}

impl Application {
    /// Loads ONNX Runtime and every model (failing fast with the reason), then binds.
    pub async fn build(cfg: ServeConfig) -> Result<Application> {
        // The recorder first: a gauge raised before it is installed is lost, and its
        // fall afterwards would count below zero.
        let _ = crate::service::metrics::handle();
        let lib = cfg.ort_lib.clone().unwrap_or_else(default_library_path);
        let env = init_runtime(&lib)?;
        let workers = cfg.worker_count();
        let registry = load_models(&cfg, env, workers)?;
        let stats = Arc::new(crate::service::compute::tally::Stats::default());
        let engine = crate::service::compute::batch_engine::Engine::start(
            crate::service::compute::batch_engine::EngineConfig {
                threads: workers,
                max_batch: cfg.max_batch.max(1),
                batch_wait: Duration::from_micros(cfg.batch_wait_us),
            },
            stats.clone(),
        )
        .context("starting the planning engine")?;
        let limits = Limits {
            max_steps: cfg.max_steps,
            candidates: cfg.max_search_candidates.max(1),
            iterations: cfg.max_search_iterations.max(1),
            samples: cfg.max_uncertainty_samples.max(1),
            search_steps: (cfg.max_search_steps > 0).then_some(cfg.max_search_steps),
            package: crate::sim::package::STRIKE_LIMITS,
        };
        let work_capacity = work_capacity(&cfg, &limits, workers);
        tracing::info!(
            max_search_steps = cfg.max_search_steps,
            steps_in_flight = work_capacity,
            "admission by work"
        );
        let state = AppState {
            registry: Arc::new(registry),
            ready: Arc::new(AtomicBool::new(false)),
            admission: Arc::new(Semaphore::new(cfg.max_in_flight.max(1))),
            work: Arc::new(Semaphore::new(work_capacity as usize)),
            work_capacity,
            workers: Arc::new(Semaphore::new(workers)),
            limits,
            max_in_flight: cfg.max_in_flight.max(1),
            tokens: TokenStore::open(cfg.auth_tokens_file.clone(), cfg.auth_token.clone())
                .map_err(anyhow::Error::msg)?
                .map(Arc::new),
            stats,
            engine: Arc::new(engine),
        };
        let listener = TcpListener::bind(cfg.addr)
            .await
            .with_context(|| format!("binding {}", cfg.addr))?;
        let router = router(state.clone(), &cfg);
        let health = match cfg.health_addr {
            Some(addr) => Some((
                TcpListener::bind(addr)
                    .await
                    .with_context(|| format!("binding the health listener {addr}"))?,
                health_router(state.clone()),
            )),
            None => None,
        };
        Ok(Application {
            hangup: crate::service::app::tokens::listen_for_hangup(),
            health,
            listener,
            router,
            state,
            drain: Duration::from_secs_f64(cfg.drain_s.max(0.0)),
            limits: conn_limits(&cfg),
        })
    }

    /// The bound port.
    pub fn port(&self) -> u16 {
        self.listener.local_addr().map(|a| a.port()).unwrap_or(0)
    }

    /// The probes' listener's port, when it has one.
    pub fn health_port(&self) -> Option<u16> {
        let (listener, _) = self.health.as_ref()?;
        listener.local_addr().map(|a| a.port()).ok()
    }

    /// The shared state (readiness, registry).
    pub fn state(&self) -> &AppState {
        &self.state
    }

    /// Serves until `shutdown` resolves, then drains: readiness off at once, planning
    /// requests still served for the drain period (load balancers stop sending as they
    /// see `/readyz` fail), then the listener closes and the requests in flight finish.
    pub async fn run(
        self,
        shutdown: impl Future<Output = ()> + Send + 'static,
    ) -> std::io::Result<()> {
        let ready = self.state.ready.clone();
        ready.store(true, Ordering::SeqCst);
        let drain = self.drain;
        let upkeep = tokio::spawn(async {
            let handle = crate::service::metrics::handle();
            let mut tick = tokio::time::interval(Duration::from_secs(5));
            loop {
                tick.tick().await;
                handle.run_upkeep();
            }
        });
        let signal = async move {
            shutdown.await;
            ready.store(false, Ordering::SeqCst);
            tracing::info!(
                drain_s = drain.as_secs_f64(),
                "shutdown requested: readiness off, draining"
            );
            tokio::time::sleep(drain).await;
            tracing::info!("closing the listener; finishing in-flight requests");
        };
        let hangup = tokio::spawn(crate::service::app::tokens::reload_on_hangup(
            self.hangup,
            self.state.tokens.clone(),
        ));
        // The probes' listener answers until the main one has drained: through the
        // drain, `/readyz` says 503 there too.
        let (served_tx, served_rx) = tokio::sync::oneshot::channel::<()>();
        let health = self.health.map(|(listener, router)| {
            let limits = ConnLimits {
                max_connections: HEALTH_CONNECTIONS,
                ..self.limits
            };
            tokio::spawn(crate::service::http::server::serve(
                listener,
                router,
                limits,
                async move {
                    let _ = served_rx.await;
                },
            ))
        });
        let result =
            crate::service::http::server::serve(self.listener, self.router, self.limits, signal)
                .await;
        let _ = served_tx.send(());
        if let Some(health) = health {
            let _ = health.await;
        }
        upkeep.abort();
        hangup.abort();
        result
    }
}

/// Resolves on SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
}

/// `GET url` over plain HTTP/1.1 with the standard library: the container's
/// HEALTHCHECK (`sead-planner healthcheck`), so the image needs no curl.
pub fn probe(url: &str, timeout: Duration) -> Result<u16> {
    use std::io::{Read, Write};
    let rest = url.strip_prefix("http://").context("only http:// URLs")?;
    let (host, path) = rest
        .split_once('/')
        .map(|(h, p)| (h, format!("/{p}")))
        .unwrap_or((rest, "/".into()));
    let addr = std::net::ToSocketAddrs::to_socket_addrs(host)?
        .next()
        .context("address does not resolve")?;
    let mut stream = std::net::TcpStream::connect_timeout(&addr, timeout)?;
    stream.set_read_timeout(Some(timeout))?;
    write!(
        stream,
        "GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    )?;
    let mut buf = Vec::new();
    stream.read_to_end(&mut buf)?;
    let head = String::from_utf8_lossy(&buf[..buf.len().min(64)]).to_string();
    let code = head
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .context("no HTTP status line")?;
    Ok(code)
}

/// Used by `serve` to resolve the default models folder relative to the binary's
/// working directory.
pub fn default_models() -> PathBuf {
    Path::new("models").to_path_buf()
}
