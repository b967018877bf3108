//! Loading and running exported policies with ONNX Runtime through `ort`.
//!
//! ONNX Runtime's shared library is loaded at run time (ort's `load-dynamic`) from the
//! file that `scripts/fetch-onnxruntime.sh` extracts from the PyPI wheel. Its path is
//! configurable; when the file is missing the error says where it looked and how to get
//! it (ort itself would panic on first use).
//!
//! A loaded [`OnnxPolicy`] has passed the contract: known metadata, the observation
//! layout and dimensions of its scenario, and the graph signature.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

use ort::environment::Environment;
use ort::session::Session;
use ort::value::TensorRef;
use sha2::{Digest, Sha256};

use super::contract::{ContractError, PolicyMeta, INPUT_OBS, OUTPUT_ACTION, OUTPUT_VALUE};
use super::export::{check_signature, inspect};
use crate::sim::Scenario;

/// Environment variable naming the ONNX Runtime library.
pub const LIB_ENV: &str = "SEAD_ORT_LIB";
/// Where the fetch script puts the library, relative to the project root.
pub const DEFAULT_LIB_RELATIVE: &str = ".cache/onnxruntime/libonnxruntime.so";

/// The library path to use: `SEAD_ORT_LIB`, else ort's own `ORT_DYLIB_PATH`, else the
/// fetch script's location under the current directory.
pub fn default_library_path() -> PathBuf {
    std::env::var_os(LIB_ENV)
        .or_else(|| std::env::var_os("ORT_DYLIB_PATH"))
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(DEFAULT_LIB_RELATIVE))
}

/// Errors of loading the runtime or a model, or of inference.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    /// The ONNX Runtime library file does not exist.
    #[error("ONNX Runtime library not found at {0}: run scripts/fetch-onnxruntime.sh, or set {LIB_ENV} to the libonnxruntime.so it extracts")]
    LibraryMissing(PathBuf),
    /// The library exists but could not be loaded or initialised.
    #[error("could not load ONNX Runtime from {path}: {why}")]
    LibraryLoad {
        /// The path tried.
        path: PathBuf,
        /// ort's message.
        why: String,
    },
    /// A model file could not be read.
    #[error("cannot read model {path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause (in the message, not a `source`, so it is not printed twice).
        cause: std::io::Error,
    },
    /// The bytes are not an ONNX model.
    #[error("{origin} is not a valid ONNX model: {why}")]
    Decode {
        /// File or description.
        origin: String,
        /// Protobuf decoder message.
        why: String,
    },
    /// The model does not meet the policy contract.
    #[error("{origin} does not meet the policy contract: {mismatch}")]
    Contract {
        /// File or description.
        origin: String,
        /// The mismatch (in the message, not a `source`, so it is not printed twice).
        mismatch: ContractError,
    },
    /// ONNX Runtime refused the model or failed to run it.
    #[error("ONNX Runtime: {0}")]
    Ort(String),
    /// The observation batch has the wrong length.
    #[error("observation batch of {got} values is not a multiple of obs_dim {obs_dim}")]
    BatchShape {
        /// Values given.
        got: usize,
        /// Observation length.
        obs_dim: usize,
    },
}

static ENVIRONMENT: OnceLock<Environment> = OnceLock::new();

/// Loads ONNX Runtime from `lib` (once per process; later calls with an existing file
/// return the same environment whatever path they name).
pub fn init_runtime(lib: &Path) -> Result<&'static Environment, RuntimeError> {
    disable_ort_telemetry();
    if !lib.is_file() {
        return Err(RuntimeError::LibraryMissing(lib.to_path_buf()));
    }
    if let Some(env) = ENVIRONMENT.get() {
        return Ok(env);
    }
    let lib_err = |why: String| RuntimeError::LibraryLoad {
        path: lib.to_path_buf(),
        why,
    };
    let env = ort::init_from(lib)
        .map_err(|e| lib_err(dlopen_error(lib).unwrap_or_else(|| e.to_string())))?
        .with_name("sead-planner")
        // Nothing leaves the process, and nothing is written for it.
        .with_telemetry(false)
        .build()
        .map_err(|e| lib_err(e.to_string()))?;
    Ok(ENVIRONMENT.get_or_init(|| env))
}

/// The environment variable that keeps ONNX Runtime's telemetry off (its uploader, its
/// events and the device id and event database it would write under the user's home).
const ORT_TELEMETRY_OFF: (&str, &str) = ("ORT_DISABLE_TELEMETRY", "1");

/// Turns ONNX Runtime's telemetry off for this process, before the library loads: it
/// reads the variable when it initialises. The binary calls it first thing in `main`,
/// before any thread exists; [`init_runtime`] calls it too (for tests and embedders),
/// and then changes the environment only if the variable is not already set so.
pub fn disable_ort_telemetry() {
    let (name, value) = ORT_TELEMETRY_OFF;
    if std::env::var_os(name).is_none_or(|v| v != value) {
        std::env::set_var(name, value);
    }
}

/// The operating system's reason `lib` cannot be loaded (e.g. "invalid ELF header",
/// a missing dependency), from `dlopen` itself: ort reports only "dlopen failed".
fn dlopen_error(lib: &Path) -> Option<String> {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let path = std::ffi::CString::new(lib.as_os_str().as_bytes()).ok()?;
        // SAFETY: a NUL-terminated path; a handle that opens is closed at once, and the
        // message dlerror returns is copied before any other dl* call.
        unsafe {
            let handle = libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
            if !handle.is_null() {
                libc::dlclose(handle);
                return None;
            }
            let msg = libc::dlerror();
            if msg.is_null() {
                return None;
            }
            Some(std::ffi::CStr::from_ptr(msg).to_string_lossy().into_owned())
        }
    }
    #[cfg(not(unix))]
    {
        let _ = lib;
        None
    }
}

/// A policy that passed the contract, with a pool of ONNX Runtime sessions.
pub struct OnnxPolicy {
    meta: PolicyMeta,
    scenario: Scenario,
    sha256: String,
    origin: String,
    /// One session per worker: `Session::run` needs `&mut self`, and a single
    /// `Mutex<Session>` shared by all workers was measured to halve throughput. Each
    /// session runs single-threaded (`intra_threads = 1`); parallelism comes from the pool.
    sessions: Vec<Mutex<Session>>,
    /// Round-robin start index for picking a free session.
    next: AtomicUsize,
}

impl std::fmt::Debug for OnnxPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxPolicy")
            .field("meta", &self.meta)
            .field("sha256", &self.sha256)
            .field("sessions", &self.sessions.len())
            .finish()
    }
}

impl OnnxPolicy {
    /// Loads and checks the model at `path` with `pool` sessions.
    pub fn load(env: &Environment, path: &Path, pool: usize) -> Result<OnnxPolicy, RuntimeError> {
        let bytes = std::fs::read(path).map_err(|cause| RuntimeError::Io {
            path: path.to_path_buf(),
            cause,
        })?;
        Self::from_bytes(env, &bytes, &path.display().to_string(), pool)
    }

    /// Checks the contract (metadata, layout, dimensions, graph signature) without
    /// starting ONNX Runtime. Returns the metadata and the scenario.
    pub fn check(bytes: &[u8], origin: &str) -> Result<(PolicyMeta, Scenario), RuntimeError> {
        let info = inspect(bytes).map_err(|e| RuntimeError::Decode {
            origin: origin.to_string(),
            why: e.to_string(),
        })?;
        let contract = |mismatch| RuntimeError::Contract {
            origin: origin.to_string(),
            mismatch,
        };
        let meta = PolicyMeta::from_props(&info.props).map_err(contract)?;
        check_signature(&info, &meta).map_err(contract)?;
        let scenario = meta.scenario().map_err(contract)?;
        Ok((meta, scenario))
    }

    /// Loads and checks a model from memory.
    pub fn from_bytes(
        env: &Environment,
        bytes: &[u8],
        origin: &str,
        pool: usize,
    ) -> Result<OnnxPolicy, RuntimeError> {
        let (meta, scenario) = Self::check(bytes, origin)?;
        let ort_err = |e: ort::Error| RuntimeError::Ort(format!("{origin}: {e}"));
        let mut sessions = Vec::with_capacity(pool.max(1));
        for _ in 0..pool.max(1) {
            let session = Session::builder(env)
                .map_err(ort_err)?
                .with_intra_threads(1)
                .map_err(|e| ort_err(e.into()))?
                .commit_from_memory(bytes)
                .map_err(ort_err)?;
            sessions.push(Mutex::new(session));
        }
        Ok(OnnxPolicy {
            meta,
            scenario,
            sha256: format!("{:x}", Sha256::digest(bytes)),
            origin: origin.to_string(),
            sessions,
            next: AtomicUsize::new(0),
        })
    }

    /// The model's metadata.
    pub fn meta(&self) -> &PolicyMeta {
        &self.meta
    }

    /// The scenario the model plays (built-in parameters, the model's layout).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// SHA-256 of the model file, hex.
    pub fn sha256(&self) -> &str {
        &self.sha256
    }

    /// Where the model came from.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// Number of sessions in the pool.
    pub fn pool_size(&self) -> usize {
        self.sessions.len()
    }

    /// Runs a batch of raw observations (`n × obs_dim`): deterministic actions
    /// (`n × act_dim`) and values (`n`). Blocks the calling thread: call it from a
    /// worker thread, never from an async task.
    pub fn infer(&self, obs: &[f32]) -> Result<(Vec<f32>, Vec<f32>), RuntimeError> {
        let d = self.meta.obs_dim;
        if obs.is_empty() || !obs.len().is_multiple_of(d) {
            return Err(RuntimeError::BatchShape {
                got: obs.len(),
                obs_dim: d,
            });
        }
        let n = obs.len() / d;
        let start = self.next.fetch_add(1, Ordering::Relaxed) % self.sessions.len();
        let mut guard = None;
        for k in 0..self.sessions.len() {
            if let Ok(g) = self.sessions[(start + k) % self.sessions.len()].try_lock() {
                guard = Some(g);
                break;
            }
        }
        // Every session busy: wait for ours. A poisoned lock only means another
        // thread panicked mid-run; the session itself holds no state between runs.
        let mut session = match guard {
            Some(g) => g,
            None => self.sessions[start]
                .lock()
                .unwrap_or_else(|p| p.into_inner()),
        };
        let ort_err = |e: ort::Error| RuntimeError::Ort(e.to_string());
        let input = TensorRef::from_array_view(([n, d], obs)).map_err(ort_err)?;
        let outputs = session
            .run(ort::inputs![INPUT_OBS => input])
            .map_err(ort_err)?;
        let (_, action) = outputs[OUTPUT_ACTION]
            .try_extract_tensor::<f32>()
            .map_err(ort_err)?;
        let (_, value) = outputs[OUTPUT_VALUE]
            .try_extract_tensor::<f32>()
            .map_err(ort_err)?;
        Ok((action.to_vec(), value.to_vec()))
    }
}
