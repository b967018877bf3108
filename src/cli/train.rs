//! `train`: a run of PPO, A2C or TRPO from a config (or resumed), its held-out
//! evaluation, and optionally the exported model.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::evaluation::HELD_OUT_SEED;
use crate::train::{run, write_model, TrainConfig, TrainerState};

/// Arguments of `train`.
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
    /// A finished run directory to fine-tune from (overrides the config file's
    /// `init_from`).
    #[arg(long)]
    pub init_from: Option<PathBuf>,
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

/// Runs `train`.
pub fn run(args: TrainArgs) -> Result<()> {
    let state = if args.resume {
        let st = run::load_checkpoint(&run::RunDir(args.out.clone()).checkpoint())?;
        eprintln!(
            "resuming {} at round {} ({} steps)",
            args.out.display(),
            st.round,
            st.global_step
        );
        st
    } else {
        TrainerState::new(config(&args)?)?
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
    let net = state.final_net();
    std::fs::write(args.out.join("policy.json"), serde_json::to_vec(&net)?)?;
    eprintln!(
        "trained {} steps in {:.1} s this session ({:.1} s in all)",
        state.global_step,
        t0.elapsed().as_secs_f64(),
        state.wall_time_s
    );
    let report = if args.eval_episodes > 0 {
        let r = run::evaluate_net(&state.cfg, &net, args.eval_episodes, HELD_OUT_SEED)?;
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
            .unwrap_or_else(|| state.cfg.scenario.clone());
        let files = write_model(path, &name, &state, report.as_ref())?;
        eprintln!(
            "exported {}, its config {} and its card {}",
            files.onnx.display(),
            files.config.display(),
            files.card.display()
        );
    }
    Ok(())
}

/// The run configuration: the config file (or an algorithm's defaults), then the
/// command line's overrides.
fn config(args: &TrainArgs) -> Result<TrainConfig> {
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
        cfg.algorithm = a;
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
    if let Some(d) = &args.init_from {
        cfg.init_from = Some(d.clone());
    }
    Ok(cfg)
}
