//! `eval`: a policy (or the scripted tactic) on the held-out sets.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::{scenario_by_name, LoadedPolicy, PolicyArg, SearchArgs};
use crate::evaluation::{eval_sets, evaluate_planner, EvalOptions, HELD_OUT_SEED};
use crate::planner::search::{plan_with_search, SearchMode};
use crate::planner::Cancel;

/// Arguments of `eval`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// `scripted` for the scripted tactic, an ONNX policy, or a trainer's
    /// `policy.json` / `checkpoint.json`.
    #[arg(long)]
    pub policy: PolicyArg,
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
    /// Planning by search (default none: the deterministic rollout).
    #[command(flatten)]
    pub search: SearchArgs,
    /// Also report the median and 99th-percentile planning time per set.
    #[arg(long)]
    pub timed: bool,
    /// Also list every start that did not succeed (its situation and outcome).
    #[arg(long)]
    pub failures: bool,
}

/// Runs `eval`.
pub fn run(args: EvalArgs) -> Result<()> {
    let seed = args.seed.unwrap_or(HELD_OUT_SEED);
    let policy = LoadedPolicy::load(&args.policy, args.ort_lib.clone())?;
    let sc = match (policy.scenario(), &args.scenario) {
        (Some(sc), _) => sc.clone(),
        (None, Some(name)) => scenario_by_name(name)?,
        (None, None) => anyhow::bail!("--scenario is required with --policy {}", policy.label()),
    };
    if let Some(name) = &args.scenario {
        policy.expect_scenario(name)?;
    }
    let opts = args.search.options(SearchMode::None);
    let log_std = policy.log_std();
    let label = match opts.mode {
        SearchMode::None => policy.label(),
        m => format!(
            "{} + search {} ({} × {})",
            policy.label(),
            m.as_str(),
            opts.candidates,
            opts.iterations
        ),
    };
    let cancel = Cancel::new();
    let report = evaluate_planner(
        &sc,
        &eval_sets(&sc, args.episodes, seed),
        &label,
        seed,
        EvalOptions {
            timed: args.timed,
            failures: args.failures,
            bound: true,
        },
        &mut |m| plan_with_search(m, policy.controller(), log_std.as_deref(), &opts, &cancel),
    )
    .context("evaluating")?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.table());
        for set in &report.sets {
            for f in &set.failures {
                println!(
                    "failed {}[{}]: {} after {} steps from {}",
                    set.name,
                    f.index,
                    f.outcome.caption(),
                    f.steps,
                    serde_json::to_string(&f.situation)?
                );
            }
        }
    }
    Ok(())
}
