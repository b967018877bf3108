//! The command-line interface: argument definitions and the subcommands' glue. Each
//! subcommand is a thin layer over the library (`sim`, `policy`, `planner`, ...).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};

use crate::planner::{plan, Controller, Plan, Scripted};
use crate::policy::{init_runtime, runtime::default_library_path, OnnxPolicy};
use crate::rng::Rng;
use crate::sim::{randomise::sample_situation, Randomisation, Scenario, Situation};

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

/// Start randomisation for drawn situations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RandomiseArg {
    /// Nominal ± 10 km.
    Local,
    /// Anywhere on the map.
    Wide,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Roll a policy forward from a situation and print the outcome.
    Simulate(SimulateArgs),
    /// Load ONNX policies, check them against the contract and print it.
    CheckModel(CheckModelArgs),
    /// Evaluate a policy (or the scripted tactic) on the held-out sets.
    Eval(EvalArgs),
    /// Train a policy (PPO, A2C or TRPO), evaluate it and optionally export it.
    #[cfg(feature = "train")]
    Train(TrainArgs),
    /// Aggregate runs into learning curves (mean ± std over seeds): CSV and SVG.
    #[cfg(feature = "train")]
    Plot(PlotArgs),
    /// Run the planning service.
    #[cfg(feature = "serve")]
    Serve(crate::service::ServeConfig),
    /// Print the OpenAPI document (the committed openapi/openapi.json).
    #[cfg(feature = "serve")]
    Openapi,
    /// Probe a running service (exit 0 if the URL answers 200): the container HEALTHCHECK.
    #[cfg(feature = "serve")]
    Healthcheck {
        /// URL to GET.
        #[arg(
            long,
            env = "SEAD_HEALTHCHECK_URL",
            default_value = "http://127.0.0.1:8080/readyz"
        )]
        url: String,
    },
}

/// Arguments of `eval`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// ONNX policy to evaluate, or `scripted` for the scripted tactic.
    #[arg(long)]
    pub policy: String,
    /// Scenario (default: the model's; required with `scripted`).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Situations per randomised set (`local`, `wide`).
    #[arg(long, default_value_t = 1000)]
    pub episodes: usize,
    /// Seed of the sets (default: the held-out seed no trainer uses).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// ONNX Runtime shared library.
    #[arg(long, env = "SEAD_ORT_LIB")]
    pub ort_lib: Option<PathBuf>,
}

/// Arguments of `plot`.
#[cfg(feature = "train")]
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// A curve: `label=run_dir[,run_dir...]` (one directory per seed); repeatable.
    #[arg(long = "curve", required = true)]
    pub curves: Vec<String>,
    /// Metric column of metrics.csv.
    #[arg(long, default_value = "charts/episodic_return")]
    pub metric: String,
    /// Trailing moving-average window, rows.
    #[arg(long, default_value_t = 20)]
    pub smooth: usize,
    /// Chart title.
    #[arg(long, default_value = "")]
    pub title: String,
    /// Output stem: writes `<out>.csv` and `<out>.svg`.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `train`.
#[cfg(feature = "train")]
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// TOML run configuration (fields of `TrainConfig`; missing ones take defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Algorithm (overrides the config file).
    #[arg(long, value_enum)]
    pub algorithm: Option<crate::train::Algorithm>,
    /// Scenario (overrides the config file).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Seed (overrides the config file).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Environment steps (overrides the config file).
    #[arg(long)]
    pub total_steps: Option<u64>,
    /// Run directory: config.toml, metrics.csv, checkpoint.json, eval.json, policy.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue from `<out>/checkpoint.json`.
    #[arg(long)]
    pub resume: bool,
    /// Export the trained policy to this ONNX file (and a model card beside it).
    #[arg(long)]
    pub export: Option<PathBuf>,
    /// Model name recorded in the export (default: the file stem).
    #[arg(long)]
    pub model_name: Option<String>,
    /// Situations per set in the final held-out evaluation (0 = skip it).
    #[arg(long, default_value_t = 1000)]
    pub eval_episodes: usize,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
    /// Stop after this many rounds (with a checkpoint); `--resume` continues.
    #[arg(long)]
    pub stop_after_rounds: Option<usize>,
}

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Scenario name.
    #[arg(long, default_value = "fighter-jammer")]
    pub scenario: String,
    /// JSON file `{"uavs": [[x, y], ...], "sams": [[x, y], ...]}` in km; default the
    /// scenario's nominal start.
    #[arg(long, conflicts_with = "randomise")]
    pub situation: Option<PathBuf>,
    /// Draw the situation at random instead (with `--seed`).
    #[arg(long, value_enum)]
    pub randomise: Option<RandomiseArg>,
    /// Seed for `--randomise`.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// `scripted`, the path of an ONNX policy, or a trainer's `policy.json` /
    /// `checkpoint.json`; default `models/<scenario>.onnx`.
    #[arg(long)]
    pub policy: Option<String>,
    /// Step cap (default the scenario's 1000).
    #[arg(long)]
    pub max_steps: Option<u32>,
    /// Print the whole plan as JSON instead of a summary.
    #[arg(long)]
    pub json: bool,
    /// Also draw the plan as an SVG picture to this file.
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Also draw the plan as a PNG picture to this file (feature `png`).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// ONNX Runtime shared library.
    #[arg(long, env = "SEAD_ORT_LIB")]
    pub ort_lib: Option<PathBuf>,
}

/// Arguments of `check-model`.
#[derive(Debug, clap::Args)]
pub struct CheckModelArgs {
    /// ONNX files to check.
    #[arg(required = true)]
    pub models: Vec<PathBuf>,
    /// Only check the metadata and signature; do not start ONNX Runtime.
    #[arg(long)]
    pub no_runtime: bool,
    /// ONNX Runtime shared library.
    #[arg(long, env = "SEAD_ORT_LIB")]
    pub ort_lib: Option<PathBuf>,
}

/// Sets up `tracing` on stderr (`RUST_LOG` filters, default `info`).
pub fn init_tracing(format: LogFormat) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| "info,ort=warn".into());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    let _ = match format {
        LogFormat::Human => builder.try_init(),
        LogFormat::Json => builder.json().try_init(),
    };
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate(args) => simulate(args),
        Command::CheckModel(args) => check_model(args),
        Command::Eval(args) => eval(args),
        #[cfg(feature = "train")]
        Command::Train(args) => train(args),
        #[cfg(feature = "train")]
        Command::Plot(args) => plot(args),
        #[cfg(feature = "serve")]
        Command::Serve(cfg) => serve(cfg),
        #[cfg(feature = "serve")]
        Command::Openapi => {
            print!("{}", crate::service::openapi::openapi_json());
            Ok(())
        }
        #[cfg(feature = "serve")]
        Command::Healthcheck { url } => {
            let code = crate::service::startup::probe(&url, std::time::Duration::from_secs(3))?;
            if code != 200 {
                bail!("{url} answered {code}");
            }
            Ok(())
        }
    }
}

/// A built-in scenario by name, or an error listing the known ones.
pub fn scenario_by_name(name: &str) -> Result<Scenario> {
    Scenario::by_name(name).with_context(|| {
        format!(
            "unknown scenario `{name}` (known: {})",
            crate::sim::scenario::SCENARIO_NAMES.join(", ")
        )
    })
}

fn load_policy(path: &Path, ort_lib: Option<PathBuf>, pool: usize) -> Result<OnnxPolicy> {
    let lib = ort_lib.unwrap_or_else(default_library_path);
    let env = init_runtime(&lib)?;
    Ok(OnnxPolicy::load(env, path, pool)?)
}

fn simulate(args: SimulateArgs) -> Result<()> {
    let mut scenario = scenario_by_name(&args.scenario)?;
    let situation = match (&args.situation, args.randomise) {
        (Some(path), _) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            serde_json::from_str::<Situation>(&text)
                .with_context(|| format!("parsing {}", path.display()))?
        }
        (None, Some(r)) => {
            let rnd = match r {
                RandomiseArg::Local => Randomisation::Local { radius_km: 10.0 },
                RandomiseArg::Wide => Randomisation::Wide,
            };
            sample_situation(&scenario, rnd, &mut Rng::seed_from_u64(args.seed))
        }
        (None, None) => Situation::nominal(&scenario),
    };
    if let Some(m) = args.max_steps {
        if m == 0 {
            bail!("--max-steps must be at least 1");
        }
        scenario.max_steps = m;
    }
    let policy_arg = args
        .policy
        .clone()
        .unwrap_or_else(|| format!("models/{}.onnx", scenario.name));
    let onnx;
    let rust_net;
    let mut model_name = None;
    let (controller, label): (&dyn Controller, String) = if policy_arg == "scripted" {
        (&Scripted, "scripted tactic".into())
    } else if policy_arg.ends_with(".json") {
        rust_net = load_rust_net(Path::new(&policy_arg))?;
        (&rust_net, format!("Rust network ({policy_arg})"))
    } else {
        let path = PathBuf::from(&policy_arg);
        if !path.is_file() {
            bail!(
                "no policy at {policy_arg} (pass --policy scripted, or the path of an ONNX policy)"
            );
        }
        onnx = load_policy(&path, args.ort_lib.clone(), 1)?;
        if onnx.meta().scenario != scenario.name {
            bail!(
                "policy {policy_arg} plays scenario `{}`, not `{}`",
                onnx.meta().scenario,
                scenario.name
            );
        }
        scenario.observation = onnx.meta().obs_layout;
        model_name = Some(onnx.meta().model_name.clone());
        (
            &onnx,
            format!("{} ({})", onnx.meta().model_name, policy_arg),
        )
    };
    let plan = plan(&scenario, &situation, controller)?;
    if args.svg.is_some() || args.png.is_some() {
        // Titled as the service titles `POST /plan/render` pictures.
        let title = match &model_name {
            Some(m) => format!("{} — model {m}", scenario.name),
            None => format!("{} — {label}", scenario.name),
        };
        let svg = crate::render::plan_svg(&scenario, &situation, &plan, &title);
        if let Some(path) = &args.svg {
            std::fs::write(path, &svg).with_context(|| format!("writing {}", path.display()))?;
        }
        if let Some(path) = &args.png {
            #[cfg(feature = "png")]
            std::fs::write(
                path,
                crate::render::svg_to_png(&svg).map_err(anyhow::Error::msg)?,
            )
            .with_context(|| format!("writing {}", path.display()))?;
            #[cfg(not(feature = "png"))]
            bail!(
                "--png needs the `png` feature ({} not written)",
                path.display()
            );
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&plan)?);
    } else {
        print_summary(&scenario, &situation, &plan, &label);
    }
    Ok(())
}

/// A trainer's `policy.json` (the network) or `checkpoint.json` (a whole run state).
fn load_rust_net(path: &Path) -> Result<crate::policy::ActorCritic> {
    let text = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    if let Ok(net) = serde_json::from_slice::<crate::policy::ActorCritic>(&text) {
        return Ok(net);
    }
    #[cfg(feature = "train")]
    if let Ok(state) = serde_json::from_slice::<crate::train::TrainerState>(&text) {
        return Ok(state.export_net());
    }
    bail!(
        "{} is neither a policy.json nor a checkpoint.json",
        path.display()
    )
}

fn print_summary(scenario: &Scenario, situation: &Situation, plan: &Plan, label: &str) {
    println!("scenario   {}", scenario.name);
    println!("policy     {label}");
    let units: Vec<String> = situation
        .uavs
        .iter()
        .zip(&scenario.uavs)
        .map(|(p, u)| format!("{} ({:.1}, {:.1})", u.role.as_str(), p[0], p[1]))
        .chain(
            situation
                .sams
                .iter()
                .map(|p| format!("sam ({:.1}, {:.1})", p[0], p[1])),
        )
        .collect();
    println!("start      {}", units.join(", "));
    println!(
        "outcome    {} after {} steps ({:.0} s)",
        serde_json::to_string(&plan.outcome).unwrap_or_default(),
        plan.steps,
        plan.mission_time_s
    );
    println!("events");
    for e in &plan.events {
        let kind = serde_json::to_value(&e.kind).unwrap_or_default();
        println!("  t = {:>6.0} s  step {:>4}  {}", e.time_s, e.step, kind);
    }
}

fn check_model(args: CheckModelArgs) -> Result<()> {
    let mut failed = 0;
    for path in &args.models {
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let origin = path.display().to_string();
        let checked = if args.no_runtime {
            OnnxPolicy::check(&bytes, &origin).map(|(meta, sc)| (meta, sc, None))
        } else {
            let lib = args.ort_lib.clone().unwrap_or_else(default_library_path);
            init_runtime(&lib)
                .and_then(|env| OnnxPolicy::from_bytes(env, &bytes, &origin, 1))
                .and_then(|p| {
                    // Probe: the nominal start's observation through ONNX Runtime.
                    let mut env = crate::sim::Env::new(p.scenario().clone()).map_err(|e| {
                        crate::policy::RuntimeError::Ort(format!("scenario of {origin}: {e}"))
                    })?;
                    let (obs, _) = env.reset(Some(0));
                    let (action, value) = p.infer(&obs)?;
                    Ok((
                        p.meta().clone(),
                        p.scenario().clone(),
                        Some((action, value[0], p.sha256().to_string())),
                    ))
                })
        };
        match checked {
            Ok((meta, sc, probe)) => {
                println!("{}: ok", path.display());
                println!(
                    "  model        {} v{} ({})",
                    meta.model_name, meta.model_version, meta.algorithm
                );
                println!("  scenario     {}", meta.scenario);
                println!(
                    "  observation  {} v{}, obs [N, {}]",
                    meta.obs_layout.name(),
                    meta.obs_layout.version(),
                    meta.obs_dim
                );
                println!(
                    "  action       {}, action [N, {}], value [N, 1]",
                    meta.action_layout, meta.act_dim
                );
                println!(
                    "  training     seed {}, {} env steps",
                    meta.train_seed, meta.train_steps
                );
                if let Some(e) = &meta.eval {
                    println!("  evaluation   {e}");
                }
                let _ = sc;
                if let Some((action, value, sha)) = probe {
                    println!("  sha256       {sha}");
                    println!("  probe        nominal start → action {action:?}, value {value:.4}");
                }
            }
            Err(e) => {
                failed += 1;
                println!("{}: REFUSED: {e}", path.display());
            }
        }
    }
    if failed > 0 {
        bail!("{failed} of {} models refused", args.models.len());
    }
    Ok(())
}

fn eval(args: EvalArgs) -> Result<()> {
    use crate::eval::{eval_sets, evaluate, HELD_OUT_SEED};
    let seed = args.seed.unwrap_or(HELD_OUT_SEED);
    let report = if args.policy == "scripted" {
        let name = args
            .scenario
            .as_deref()
            .context("--scenario is required with --policy scripted")?;
        let sc = scenario_by_name(name)?;
        evaluate(
            &sc,
            &Scripted,
            &eval_sets(&sc, args.episodes, seed),
            "scripted",
            seed,
        )?
    } else {
        let policy = load_policy(Path::new(&args.policy), args.ort_lib.clone(), 1)?;
        let sc = policy.scenario().clone();
        if let Some(name) = &args.scenario {
            if name != &sc.name {
                bail!("policy {} plays `{}`, not `{name}`", args.policy, sc.name);
            }
        }
        let label = format!("{} ({})", policy.meta().model_name, policy.meta().algorithm);
        evaluate(
            &sc,
            &policy,
            &eval_sets(&sc, args.episodes, seed),
            &label,
            seed,
        )?
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.table());
    }
    Ok(())
}

#[cfg(feature = "train")]
fn train(args: TrainArgs) -> Result<()> {
    use crate::eval::HELD_OUT_SEED;
    use crate::policy::{contract::PolicyMeta, export::to_onnx};
    use crate::train::{run, TrainConfig, TrainerState};

    let run_dir = run::RunDir(args.out.clone());
    let state = if args.resume {
        let st = run::load_checkpoint(&run_dir.checkpoint())?;
        eprintln!(
            "resuming {} at round {} ({} steps)",
            args.out.display(),
            st.round,
            st.global_step
        );
        st
    } else {
        let mut cfg = match (&args.config, args.algorithm) {
            (Some(path), _) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                toml::from_str::<TrainConfig>(&text)
                    .with_context(|| format!("parsing {}", path.display()))?
            }
            (None, Some(a)) => TrainConfig::for_algorithm(a),
            (None, None) => TrainConfig::default(),
        };
        if let Some(a) = args.algorithm {
            if args.config.is_some() {
                cfg.algorithm = a;
            }
        }
        if let Some(s) = &args.scenario {
            cfg.scenario = s.clone();
        }
        if let Some(s) = args.seed {
            cfg.seed = s;
        }
        if let Some(t) = args.total_steps {
            cfg.total_steps = t;
        }
        TrainerState::new(cfg)?
    };
    let t0 = std::time::Instant::now();
    let state = run::train_until(state, &args.out, !args.quiet, args.stop_after_rounds)?;
    if !state.finished() {
        eprintln!(
            "stopped at round {} of {}; continue with --resume",
            state.round,
            state.cfg.num_rounds()
        );
        return Ok(());
    }
    let cfg = state.cfg.clone();
    let net = state.export_net();
    std::fs::write(args.out.join("policy.json"), serde_json::to_vec(&net)?)?;
    eprintln!(
        "trained {} steps in {:.1} s this session ({:.1} s in all)",
        state.global_step,
        t0.elapsed().as_secs_f64(),
        state.wall_time_s
    );
    let report = if args.eval_episodes > 0 {
        let r = run::evaluate_net(&cfg, &net, args.eval_episodes, HELD_OUT_SEED)?;
        std::fs::write(args.out.join("eval.json"), serde_json::to_vec_pretty(&r)?)?;
        eprint!("{}", r.table());
        Some(r)
    } else {
        None
    };
    if let Some(path) = &args.export {
        let name = args
            .model_name
            .clone()
            .or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .unwrap_or_else(|| cfg.scenario.clone());
        let sc = run::base_scenario(&cfg)?;
        let algorithm = if cfg.bc_steps > 0 {
            format!("{}+bc", cfg.algorithm.as_str())
        } else {
            cfg.algorithm.as_str().to_string()
        };
        let mut meta = PolicyMeta::for_scenario(&sc, &name, &algorithm);
        meta.train_seed = cfg.seed;
        meta.train_steps = state.global_step;
        meta.eval = report.as_ref().map(serde_json::to_value).transpose()?;
        meta.config = Some(serde_json::to_value(&cfg)?);
        meta.log_std = Some(net.log_std.clone());
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(path, to_onnx(&net, &meta))?;
        std::fs::write(path.with_extension("toml"), toml::to_string_pretty(&cfg)?)?;
        let card = model_card(&name, &cfg, &state, report.as_ref(), path)?;
        std::fs::write(path.with_extension("md"), card)?;
        eprintln!(
            "exported {}, its config {} and its card {}",
            path.display(),
            path.with_extension("toml").display(),
            path.with_extension("md").display()
        );
    }
    Ok(())
}

#[cfg(feature = "train")]
fn model_card(
    name: &str,
    cfg: &crate::train::TrainConfig,
    state: &crate::train::TrainerState,
    report: Option<&crate::eval::EvalReport>,
    path: &Path,
) -> Result<String> {
    let mut s = format!("# Model card: `{name}`\n\n");
    s += &format!(
        "- scenario: `{}`\n- algorithm: `{}`\n",
        cfg.scenario,
        cfg.algorithm.as_str()
    );
    if cfg.bc_steps > 0 {
        s += &format!(
            "- warm start (beyond the paper): behaviour cloning of the scripted tactic on {} transitions × {} epochs before RL\n",
            cfg.bc_steps, cfg.bc_epochs
        );
        if cfg.dagger_rounds > 0 {
            s += &format!(
                "- then DAgger (beyond the paper): {} rounds of {} learner transitions labelled by the scripted tactic, {} epochs each\n",
                cfg.dagger_rounds, cfg.dagger_steps, cfg.dagger_epochs
            );
        }
    }
    s += &format!(
        "- seed: {}\n- environment steps: {}\n",
        cfg.seed, state.global_step
    );
    s += &format!(
        "- wall time: {:.0} s of training on this project's 2-core machine (single-threaded)\n",
        state.wall_time_s
    );
    s += &format!(
        "- network: hidden {:?}, shared trunk {}, observation `{}` v{}, reward `{:?}`\n",
        cfg.hidden,
        cfg.tricks.shared_trunk,
        cfg.observation.name(),
        cfg.observation.version(),
        cfg.reward
    );
    s += &format!("- file: `{}`\n\n", path.display());
    if let Some(r) = report {
        s += "## Held-out evaluation (deterministic actions)\n\n```text\n";
        s += &r.table();
        s += "```\n\n";
    }
    s += "## Retrain\n\n```sh\n";
    s += &format!(
        "cargo run --release -- train --config {} --out runs/{name} --export {}\n",
        path.with_extension("toml").display(),
        path.display()
    );
    s += "```\n\nTraining is single-threaded and seeded, so the command reproduces this model bit for bit on the same machine and build (`tests/it/train.rs` checks that two short runs are identical).\n\n";
    s += "## Configuration\n\n```toml\n";
    s += &toml::to_string_pretty(cfg)?;
    s += "```\n";
    Ok(s)
}

#[cfg(feature = "serve")]
fn serve(cfg: crate::service::ServeConfig) -> Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .max_blocking_threads(cfg.worker_count() + 4)
        .build()?;
    rt.block_on(async move {
        let app = crate::service::Application::build(cfg.clone()).await?;
        tracing::info!(addr = %cfg.addr, port = app.port(), workers = cfg.worker_count(), "serving");
        app.run(crate::service::startup::shutdown_signal()).await?;
        tracing::info!("stopped");
        Ok(())
    })
}

#[cfg(feature = "train")]
fn plot(args: PlotArgs) -> Result<()> {
    use crate::train::plot::{aggregate, to_csv, to_svg};
    let mut runs = std::collections::BTreeMap::new();
    let mut order = Vec::new();
    for c in &args.curves {
        let (label, dirs) = c
            .split_once('=')
            .context("--curve takes label=dir[,dir...]")?;
        order.push(label.to_string());
        runs.insert(
            label.to_string(),
            dirs.split(',').map(PathBuf::from).collect::<Vec<_>>(),
        );
    }
    let mut curves = aggregate(&runs, &args.metric, args.smooth)?;
    curves.sort_by_key(|c| order.iter().position(|l| l == &c.label));
    if let Some(parent) = args.out.parent() {
        std::fs::create_dir_all(parent)?;
    }
    let title = if args.title.is_empty() {
        args.metric.clone()
    } else {
        args.title.clone()
    };
    std::fs::write(args.out.with_extension("csv"), to_csv(&curves))?;
    std::fs::write(
        args.out.with_extension("svg"),
        to_svg(&curves, &title, &args.metric),
    )?;
    for c in &curves {
        println!(
            "{:<24} final {:>8.3} ± {:.3} (n={})",
            c.label,
            c.mean.last().unwrap_or(&0.0),
            c.std.last().unwrap_or(&0.0),
            c.seeds
        );
    }
    Ok(())
}
