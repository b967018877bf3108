//! Service configuration: every field a CLI flag and a `SEAD_*` environment variable.

use std::net::SocketAddr;
use std::path::PathBuf;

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
    /// Request timeout, seconds.
    #[arg(long, env = "SEAD_REQUEST_TIMEOUT_S", default_value_t = 10.0)]
    pub request_timeout_s: f64,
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
            drain_s: 0.0,
            cors_origins: Vec::new(),
            auth_tokens_file: None,
            auth_token: None,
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
