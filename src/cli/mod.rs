//! The command-line interface: the clap definitions of the binary and one file per
//! subcommand, each a thin layer over the library (`sim`, `policy`, `planner`, ...).
//!
//! # Layout
//! * this module — [`Cli`], [`Command`], logging set-up, and what several
//!   subcommands share: `--policy` parsed into a [`PolicyArg`], scenarios by name.
//! * [`simulate`], [`check_model`], [`eval`], [`train`], [`plot`], [`serve`] — one
//!   subcommand each (`serve` also holds `openapi` and `healthcheck`).

pub mod check_model;
pub mod eval;
#[cfg(feature = "train")]
pub mod plot;
#[cfg(feature = "serve")]
pub mod serve;
pub mod simulate;
#[cfg(feature = "train")]
pub mod train;

use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use sha2::{Digest, Sha256};

use crate::api::plan::SearchRequest;
use crate::api::ModelRef;
use crate::planner::search::{Prior, SearchMode, SearchOptions};
use crate::planner::{Controller, Scripted};
use crate::policy::{init_runtime, runtime::default_library_path, ActorCritic, OnnxPolicy};
use crate::render::PlannedBy;
use crate::sim::Scenario;

/// UAV SEAD mission planner: simulator, trainers and planning service.
#[derive(Debug, Parser)]
#[command(name = "sead-planner", version, about)]
pub struct Cli {
    /// Log format on stderr.
    #[arg(long, value_enum, default_value_t = LogFormat::Human, env = "SEAD_LOG_FORMAT", global = true)]
    pub log_format: LogFormat,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Log output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines.
    Human,
    /// One JSON object per line.
    Json,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Roll a policy forward from a situation and print the outcome.
    Simulate(Box<simulate::SimulateArgs>),
    /// Load ONNX policies, check them against the contract and print it.
    CheckModel(check_model::CheckModelArgs),
    /// Evaluate a policy (or the scripted tactic) on the held-out sets.
    Eval(eval::EvalArgs),
    /// Train a policy (PPO, A2C or TRPO), evaluate it and optionally export it.
    #[cfg(feature = "train")]
    Train(train::TrainArgs),
    /// Aggregate runs into learning curves (mean ± std over seeds): CSV and SVG.
    #[cfg(feature = "train")]
    Plot(plot::PlotArgs),
    /// Run the planning service.
    #[cfg(feature = "serve")]
    Serve(crate::service::ServeConfig),
    /// Print the OpenAPI document (the committed openapi/openapi.json).
    #[cfg(feature = "serve")]
    Openapi,
    /// Probe a running service (exit 0 if the URL answers 200): the container HEALTHCHECK.
    #[cfg(feature = "serve")]
    Healthcheck {
        /// URL to GET; default `/readyz` on the port of `SEAD_ADDR` (the service's own
        /// listen address, so a changed address needs no change here).
        #[arg(long, env = "SEAD_HEALTHCHECK_URL")]
        url: Option<String>,
        /// The service's listen address, when no URL is given.
        #[arg(long, env = "SEAD_ADDR", default_value = "127.0.0.1:8080")]
        addr: std::net::SocketAddr,
    },
}

/// Sets up `tracing` on stderr (`RUST_LOG` filters, default `info`).
pub fn init_tracing(format: LogFormat) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| "info,ort=warn".into());
    use std::io::IsTerminal;
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr);
    let _ = match format {
        LogFormat::Human => builder.try_init(),
        LogFormat::Json => builder.json().try_init(),
    };
}

impl Command {
    /// Whether the command serves clients over sockets: a client that hangs up mid-answer
    /// must cost that connection only, so the process ignores SIGPIPE (the others let
    /// it end them quietly, as `simulate | head` expects).
    pub fn writes_to_sockets(&self) -> bool {
        #[cfg(feature = "serve")]
        if matches!(self, Command::Serve(_)) {
            return true;
        }
        false
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate(args) => simulate::run(*args),
        Command::CheckModel(args) => check_model::run(args),
        Command::Eval(args) => eval::run(args),
        #[cfg(feature = "train")]
        Command::Train(args) => train::run(args),
        #[cfg(feature = "train")]
        Command::Plot(args) => plot::run(args),
        #[cfg(feature = "serve")]
        Command::Serve(cfg) => serve::serve(cfg),
        #[cfg(feature = "serve")]
        Command::Openapi => {
            print!("{}", crate::service::http::openapi::openapi_json());
            Ok(())
        }
        #[cfg(feature = "serve")]
        Command::Healthcheck { url, addr } => {
            serve::healthcheck(&url.unwrap_or_else(|| serve::readyz_url(addr)))
        }
    }
}

/// A built-in scenario by name, or an error listing the known ones.
pub fn scenario_by_name(name: &str) -> Result<Scenario> {
    Scenario::by_name(name).with_context(|| {
        format!(
            "unknown scenario `{name}` (known: {})",
            crate::sim::scenario::SCENARIO_NAMES
                .iter()
                .chain(&crate::sim::scenario::STRIKE_NAMES)
                .copied()
                .collect::<Vec<_>>()
                .join(", ")
        )
    })
}

/// The search options shared by `simulate` and `eval` (see `planner::search`).
#[derive(Debug, Clone, clap::Args)]
pub struct SearchArgs {
    /// When to search (`simulate`: `auto`, as the service; `eval`: `none`, the
    /// policy's own protocol).
    #[arg(long, value_enum)]
    pub search: Option<SearchMode>,
    /// Candidates per search iteration.
    #[arg(long, default_value_t = SearchOptions::default().candidates)]
    pub candidates: usize,
    /// Search iterations at most.
    #[arg(long, default_value_t = SearchOptions::default().iterations)]
    pub iterations: usize,
    /// Multiplies the policy's action noise for the first candidates.
    #[arg(long, default_value_t = SearchOptions::default().temperature)]
    pub temperature: f32,
    /// Seed of the candidates.
    #[arg(long, default_value_t = 0)]
    pub search_seed: u64,
    /// What candidates start from.
    #[arg(long, value_enum, default_value_t = Prior::Policy)]
    pub prior: Prior,
}

impl SearchArgs {
    /// The options these arguments ask for; `default_mode` when `--search` is not given.
    pub fn options(&self, default_mode: SearchMode) -> SearchOptions {
        SearchOptions {
            mode: self.search.unwrap_or(default_mode),
            candidates: self.candidates.max(1),
            iterations: self.iterations.max(1),
            seed: self.search_seed,
            temperature: self.temperature,
            prior: self.prior,
            step_budget: None,
            robust: None,
        }
    }

    /// The `search` of the `POST /plan` request asking for the same: `None` when every
    /// option is the default (as a request that leaves `search` out).
    pub fn request(&self) -> Option<SearchRequest> {
        let d = SearchOptions::default();
        let given = SearchRequest {
            mode: self.search,
            candidates: (self.candidates != d.candidates).then_some(self.candidates as u32),
            iterations: (self.iterations != d.iterations).then_some(self.iterations as u32),
            seed: (self.search_seed != 0).then_some(self.search_seed),
            temperature: (self.temperature != d.temperature).then_some(self.temperature as f64),
        };
        (given != SearchRequest::default()).then_some(given)
    }
}

/// What `--policy` names: the scripted tactic, an ONNX policy, or a trainer's network.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PolicyArg {
    /// `scripted`: the expert tactic.
    Scripted,
    /// An ONNX policy file.
    Onnx(PathBuf),
    /// A trainer's `policy.json` (the network) or `checkpoint.json` (a whole run).
    TrainerJson(PathBuf),
}

impl FromStr for PolicyArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "scripted" {
            return Ok(PolicyArg::Scripted);
        }
        let path = PathBuf::from(s);
        if !path.is_file() {
            return Err(format!(
                "no policy at {s} (give `scripted`, an ONNX file, or a trainer's \
                 policy.json or checkpoint.json)"
            ));
        }
        Ok(if s.ends_with(".json") {
            PolicyArg::TrainerJson(path)
        } else {
            PolicyArg::Onnx(path)
        })
    }
}

/// A policy loaded from a [`PolicyArg`].
pub enum LoadedPolicy {
    /// The scripted tactic.
    Scripted,
    /// A checked ONNX model.
    Onnx(Box<OnnxPolicy>),
    /// A trainer's network, with the file it came from and, when its run's
    /// configuration says, the scenario it was trained on (layout and action frame).
    Net(Box<ActorCritic>, PathBuf, Option<Box<Scenario>>),
}

impl LoadedPolicy {
    /// Loads `arg` (ONNX models through the runtime at `ort_lib`, or the default one).
    pub fn load(arg: &PolicyArg, ort_lib: Option<PathBuf>) -> Result<LoadedPolicy> {
        Ok(match arg {
            PolicyArg::Scripted => LoadedPolicy::Scripted,
            PolicyArg::Onnx(path) => LoadedPolicy::Onnx(Box::new(load_onnx(path, ort_lib, 1)?)),
            PolicyArg::TrainerJson(path) => {
                let (net, sc) = load_rust_net(path)?;
                LoadedPolicy::Net(Box::new(net), path.clone(), sc.map(Box::new))
            }
        })
    }

    /// The controller that flies it.
    pub fn controller(&self) -> &dyn Controller {
        match self {
            LoadedPolicy::Scripted => &Scripted,
            LoadedPolicy::Onnx(p) => p.as_ref(),
            LoadedPolicy::Net(n, ..) => n.as_ref(),
        }
    }

    /// The policy's action noise (log σ per action value), where it records one.
    pub fn log_std(&self) -> Option<Vec<f32>> {
        match self {
            LoadedPolicy::Scripted => None,
            LoadedPolicy::Onnx(p) => p.meta().log_std.clone(),
            LoadedPolicy::Net(n, ..) => Some(n.log_std.clone()),
        }
    }

    /// The scenario an ONNX model plays, or a trainer's network was trained on (with
    /// its observation layout and action frame); `None` for the others, which fly any
    /// scenario's default layout.
    pub fn scenario(&self) -> Option<&Scenario> {
        match self {
            LoadedPolicy::Onnx(p) => Some(p.scenario()),
            LoadedPolicy::Net(_, _, sc) => sc.as_deref(),
            LoadedPolicy::Scripted => None,
        }
    }

    /// Checks that the policy plays `scenario` (only ONNX models say).
    pub fn expect_scenario(&self, scenario: &str) -> Result<()> {
        if let LoadedPolicy::Onnx(p) = self {
            p.meta()
                .expect_scenario(scenario)
                .map_err(anyhow::Error::msg)?;
        }
        Ok(())
    }

    /// What planned, for a picture's title.
    pub fn planned_by(&self) -> PlannedBy {
        match self {
            LoadedPolicy::Scripted => PlannedBy::Other("scripted tactic".into()),
            LoadedPolicy::Onnx(p) => PlannedBy::Model(p.meta().model_name.clone()),
            LoadedPolicy::Net(_, path, _) => {
                PlannedBy::Other(format!("Rust network ({})", path.display()))
            }
        }
    }

    /// A one-line description for summaries and evaluation tables.
    pub fn label(&self) -> String {
        match self {
            LoadedPolicy::Scripted => "scripted".into(),
            LoadedPolicy::Onnx(p) => format!("{} ({})", p.meta().model_name, p.meta().algorithm),
            LoadedPolicy::Net(_, path, _) => format!("Rust network ({})", path.display()),
        }
    }

    /// The `model` of a plan's answer: a loaded model's reference; for the scripted
    /// tactic and trainer networks, a reference that says what they are.
    pub fn model_ref(&self) -> Result<ModelRef> {
        Ok(match self {
            LoadedPolicy::Onnx(p) => ModelRef::of(p),
            LoadedPolicy::Scripted => ModelRef {
                name: "scripted".into(),
                version: env!("CARGO_PKG_VERSION").into(),
                sha256: String::new(),
                algorithm: "scripted".into(),
            },
            LoadedPolicy::Net(_, path, _) => ModelRef {
                name: path.display().to_string(),
                version: "-".into(),
                sha256: format!("{:x}", Sha256::digest(std::fs::read(path)?)),
                algorithm: "rust-network".into(),
            },
        })
    }
}

/// Loads and checks an ONNX policy with `pool` sessions.
pub fn load_onnx(path: &Path, ort_lib: Option<PathBuf>, pool: usize) -> Result<OnnxPolicy> {
    let lib = ort_lib.unwrap_or_else(default_library_path);
    let env = init_runtime(&lib)?;
    Ok(OnnxPolicy::load(env, path, pool)?)
}

/// A trainer's `policy.json` (the network) or `checkpoint.json` (a whole run state),
/// with the scenario of the run's configuration (`config.toml` beside a `policy.json`)
/// when there is one.
fn load_rust_net(path: &Path) -> Result<(ActorCritic, Option<Scenario>)> {
    let text = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    if let Ok(net) = serde_json::from_slice::<ActorCritic>(&text) {
        #[cfg(feature = "train")]
        {
            let cfg_path = path.with_file_name("config.toml");
            if cfg_path.is_file() {
                let cfg: crate::train::TrainConfig =
                    toml::from_str(&std::fs::read_to_string(&cfg_path)?)
                        .with_context(|| format!("parsing {}", cfg_path.display()))?;
                let sc = crate::train::config::base_scenario(&cfg)?;
                return Ok((net, Some(sc)));
            }
        }
        return Ok((net, None));
    }
    #[cfg(feature = "train")]
    if let Ok(state) = serde_json::from_slice::<crate::train::TrainerState>(&text) {
        let sc = crate::train::config::base_scenario(&state.cfg)?;
        return Ok((state.final_net(), Some(sc)));
    }
    bail!(
        "{} is neither a policy.json nor a checkpoint.json",
        path.display()
    )
}
