//! Service configuration: every field a CLI flag and a `SEAD_*` environment variable.

use std::net::SocketAddr;
use std::path::PathBuf;

/// The default search step budget: about 5 s of one core's search on the machines the
/// benchmarks name (docs/benchmarks.md), so the largest search a request may ask for
/// answers well inside the request timeout.
pub const DEFAULT_MAX_SEARCH_STEPS: u64 = 8_000_000;

/// Configuration of `serve`.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeConfig {
    /// Address to listen on (port 0 picks a free port).
    #[arg(long, env = "SEAD_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// Model files or folders of `*.onnx` files to load (comma-separated).
    #[arg(
        long,
        env = "SEAD_MODELS",
        value_delimiter = ',',
        default_value = "models"
    )]
    pub models: Vec<PathBuf>,
    /// ONNX Runtime shared library.
    #[arg(long, env = "SEAD_ORT_LIB")]
    pub ort_lib: Option<PathBuf>,
    /// Worker threads for planning (0 = one per core).
    #[arg(long, env = "SEAD_WORKERS", default_value_t = 0)]
    pub workers: usize,
    /// Plans admitted at once (running + queued); beyond it the answer is 503 with
    /// Retry-After.
    #[arg(long, env = "SEAD_MAX_IN_FLIGHT", default_value_t = 256)]
    pub max_in_flight: usize,
    /// Largest accepted request body, bytes.
    #[arg(long, env = "SEAD_MAX_BODY_BYTES", default_value_t = 64 * 1024)]
    pub max_body_bytes: usize,
    /// Largest step cap a request may ask for.
    #[arg(long, env = "SEAD_MAX_STEPS", default_value_t = 5000)]
    pub max_steps: u32,
    /// Request timeout, seconds (408; the request's rollout stops at its next step).
    #[arg(long, env = "SEAD_REQUEST_TIMEOUT_S", default_value_t = 10.0)]
    pub request_timeout_s: f64,
    /// Largest search budget a request may ask for: candidates per iteration.
    #[arg(long, env = "SEAD_MAX_SEARCH_CANDIDATES", default_value_t = 1024)]
    pub max_search_candidates: u32,
    /// Largest search budget a request may ask for: iterations.
    #[arg(long, env = "SEAD_MAX_SEARCH_ITERATIONS", default_value_t = 32)]
    pub max_search_iterations: u32,
    /// Most Monte-Carlo samples a request's uncertainty may ask for.
    #[arg(long, env = "SEAD_MAX_UNCERTAINTY_SAMPLES", default_value_t = 1024)]
    pub max_uncertainty_samples: u32,
    /// Simulator steps one plan's search may run; a search it stops says `cut_short`.
    /// Work, not time: the same request is cut at the same iteration whatever the load,
    /// so it always gets the same plan (0: no budget but candidates × iterations).
    #[arg(long, env = "SEAD_MAX_SEARCH_STEPS", default_value_t = DEFAULT_MAX_SEARCH_STEPS)]
    pub max_search_steps: u64,
    /// Simulator steps the plans admitted at once may run at worst (a plan's worst case
    /// is every rollout it may fly at its full step cap); a plan beyond it waits for
    /// earlier ones to finish (until the request timeout: 408 with Retry-After), so a
    /// few maximal searches queue instead of timing each other out. 0: the workers ×
    /// the worst case of the largest plan the limits allow.
    #[arg(long, env = "SEAD_MAX_STEPS_IN_FLIGHT", default_value_t = 0)]
    pub max_steps_in_flight: u64,
    /// Most rows in one batched inference call of the engine.
    #[arg(long, env = "SEAD_MAX_BATCH", default_value_t = 1024)]
    pub max_batch: usize,
    /// With other plans in flight, microseconds an engine step may wait for newcomers
    /// to join its batch (0: never wait; a plan alone never waits).
    #[arg(long, env = "SEAD_BATCH_WAIT_US", default_value_t = 0)]
    pub batch_wait_us: u64,
    /// Most client connections open at once (also kept below the process's
    /// file-descriptor limit). At the cap, the longest-idle connection is closed to make
    /// room for a new one.
    #[arg(long, env = "SEAD_MAX_CONNECTIONS", default_value_t = 1024)]
    pub max_connections: usize,
    /// Seconds a client has to send a request's headers once it has started sending.
    #[arg(long, env = "SEAD_HEADER_TIMEOUT_S", default_value_t = 10.0)]
    pub header_timeout_s: f64,
    /// Seconds a client has to send a request's body once its headers are in (408
    /// after that). Kept below the request timeout, so a slow body cannot hold a
    /// connection, or a plan's place, for the whole of it.
    #[arg(long, env = "SEAD_BODY_TIMEOUT_S", default_value_t = 5.0)]
    pub body_timeout_s: f64,
    /// A second listener for `/healthz`, `/readyz` and `/metrics` only, with
    /// connections of its own: probes and scrapes never wait behind clients, even when
    /// the main listener is at its connection cap. None: they are served on `addr` only.
    #[arg(long, env = "SEAD_HEALTH_ADDR")]
    pub health_addr: Option<SocketAddr>,
    /// Seconds an open connection may sit with no request in progress (keep-alive).
    #[arg(long, env = "SEAD_IDLE_TIMEOUT_S", default_value_t = 60.0)]
    pub idle_timeout_s: f64,
    /// After SIGTERM/SIGINT, seconds to keep serving with readiness false before
    /// closing the listener (lets load balancers see the drain).
    #[arg(long, env = "SEAD_DRAIN_S", default_value_t = 5.0)]
    pub drain_s: f64,
    /// Allowed CORS origins for browser front ends (comma-separated; empty = none).
    #[arg(long, env = "SEAD_CORS_ORIGINS", value_delimiter = ',')]
    pub cors_origins: Vec<String>,
    /// File of bearer tokens, one per line; enables authentication of /plan and /models.
    #[arg(long, env = "SEAD_AUTH_TOKENS_FILE")]
    pub auth_tokens_file: Option<PathBuf>,
    /// A bearer token (alternative to the file); enables authentication.
    #[arg(long, env = "SEAD_AUTH_TOKEN", hide_env_values = true)]
    pub auth_token: Option<String>,
}

impl ServeConfig {
    /// Defaults with the given models, for tests and embedding.
    pub fn with_models(models: Vec<PathBuf>) -> ServeConfig {
        ServeConfig {
            addr: "127.0.0.1:0".parse().expect("literal address"),
            models,
            ort_lib: None,
            workers: 0,
            max_in_flight: 256,
            max_body_bytes: 64 * 1024,
            max_steps: 5000,
            request_timeout_s: 10.0,
            max_search_candidates: 1024,
            max_search_iterations: 32,
            max_uncertainty_samples: 1024,
            max_search_steps: DEFAULT_MAX_SEARCH_STEPS,
            max_steps_in_flight: 0,
            max_batch: 1024,
            batch_wait_us: 0,
            max_connections: 1024,
            header_timeout_s: 10.0,
            body_timeout_s: 5.0,
            health_addr: None,
            idle_timeout_s: 60.0,
            drain_s: 0.0,
            cors_origins: Vec::new(),
            auth_tokens_file: None,
            auth_token: None,
        }
    }

    /// The connection cap actually used: `max_connections`, kept 64 below the
    /// process's soft file-descriptor limit (the model files, the runtime and the logs
    /// need descriptors too), so that accepting never runs out of them.
    pub fn connection_cap(&self) -> usize {
        let cap = self.max_connections.max(1);
        match fd_limit() {
            Some(limit) => cap.min(limit.saturating_sub(64).max(1)),
            None => cap,
        }
    }

    /// Worker count with 0 resolved to the number of cores.
    pub fn worker_count(&self) -> usize {
        if self.workers > 0 {
            self.workers
        } else {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(2)
        }
    }
}

/// The soft limit on open file descriptors, where the platform says.
fn fd_limit() -> Option<usize> {
    #[cfg(unix)]
    {
        let mut l = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit writes into the struct we own; RLIMIT_NOFILE is valid.
        let ok = unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut l) } == 0;
        if ok && l.rlim_cur != libc::RLIM_INFINITY {
            return usize::try_from(l.rlim_cur).ok();
        }
    }
    None
}
