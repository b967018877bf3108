//! The files of a trained model: the ONNX policy with its metadata, the TOML run
//! configuration that retrains it, and the model card, written side by side
//! (`<stem>.onnx`, `<stem>.toml`, `<stem>.md`).

use std::path::{Path, PathBuf};

use anyhow::Result;

use super::config::base_scenario;
use super::config::TrainConfig;
use super::run::TrainerState;
use crate::evaluation::EvalReport;
use crate::policy::{contract::PolicyMeta, export::to_onnx};

/// The paths [`write_model`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModelFiles {
    /// The ONNX model (the `path` given).
    pub onnx: PathBuf,
    /// The run configuration beside it (`path` with extension `toml`).
    pub config: PathBuf,
    /// The model card beside it (`path` with extension `md`).
    pub card: PathBuf,
}

/// The algorithm a model records: the trainer's (`ppo`, `a2c`, `trpo`; left out when
/// `rl` is off), with `+bc` after a behaviour-cloning warm start from the scripted
/// tactic, `+exit` with search-guided training, `+improve` with policy improvement at
/// the policy's own states (so a model that learned without the tactic never says
/// `bc`) and `+tuned` when it started from another run's network.
pub fn algorithm_name(cfg: &TrainConfig) -> String {
    let mut parts = Vec::new();
    if cfg.rl {
        parts.push(cfg.algorithm.as_str());
    }
    if cfg.bc_steps > 0 {
        parts.push("bc");
    }
    if cfg.exit.every > 0 {
        parts.push("exit");
    }
    if cfg.improve.every > 0 {
        parts.push("improve");
    }
    if cfg.init_from.is_some() {
        parts.push("tuned");
    }
    parts.join("+")
}

/// The metadata embedded in the exported model of `state`: the scenario's contract,
/// `name`, the algorithm ([`algorithm_name`]), the run's seed and environment steps,
/// the held-out `report` if any, the whole configuration and the policy's log σ.
pub fn model_meta(
    name: &str,
    state: &TrainerState,
    report: Option<&EvalReport>,
) -> Result<PolicyMeta> {
    let cfg = &state.cfg;
    let net = state.final_net();
    let sc = base_scenario(cfg)?;
    let algorithm = algorithm_name(cfg);
    let mut meta = PolicyMeta::for_scenario(&sc, name, &algorithm);
    meta.train_seed = cfg.seed;
    meta.train_steps = state.global_step;
    meta.eval = report.map(serde_json::to_value).transpose()?;
    meta.config = Some(serde_json::to_value(cfg)?);
    meta.log_std = Some(net.log_std.clone());
    Ok(meta)
}

/// Writes the trained model of `state` as `name`: the exported network (current
/// normalisation frozen in; the best on the in-training evaluation with `keep_best`, see [`TrainerState::final_net`]) as ONNX at `path` with
/// [`model_meta`], the run configuration as TOML at `path.with_extension("toml")`, and
/// the [`model_card`] at `path.with_extension("md")`. Creates `path`'s parent
/// directory; overwrites existing files. `report` is the held-out evaluation to record
/// (in the metadata and the card), if one was run. Returns the three paths.
pub fn write_model(
    path: &Path,
    name: &str,
    state: &TrainerState,
    report: Option<&EvalReport>,
) -> Result<ModelFiles> {
    let cfg = &state.cfg;
    let net = state.final_net();
    let meta = model_meta(name, state, report)?;
    let files = ModelFiles {
        onnx: path.to_path_buf(),
        config: path.with_extension("toml"),
        card: path.with_extension("md"),
    };
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)?;
    }
    std::fs::write(&files.onnx, to_onnx(&net, &meta))?;
    std::fs::write(&files.config, toml::to_string_pretty(cfg)?)?;
    let card = model_card(name, cfg, state, report, path)?;
    std::fs::write(&files.card, card)?;
    Ok(files)
}

/// The model card (markdown) of the model at `path`: what it plays, how it was
/// trained, its held-out evaluation if any, the command that retrains it from the TOML
/// beside it, and the configuration.
///
/// Long because it is the card's markdown template, section after section.
pub fn model_card(
    name: &str,
    cfg: &TrainConfig,
    state: &TrainerState,
    report: Option<&EvalReport>,
    path: &Path,
) -> Result<String> {
    let mut s = format!("# Model card: `{name}`\n\n");
    s += &format!(
        "- scenario: `{}`\n- algorithm: `{}`\n",
        cfg.scenario,
        algorithm_name(cfg)
    );
    if let Some(dir) = &cfg.init_from {
        s += &format!(
            "- fine-tuned (beyond the paper): started from the exported network of the run `{}`\n",
            dir.display()
        );
    }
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
    if cfg.exit.every > 0 {
        s += &format!(
            "- search-guided (beyond the paper, no scripted tactic): every {} rounds, {} starts; where the policy fails, the plan-time search ({} candidates × {} iterations) labels its plan, {} supervised minibatches per round",
            cfg.exit.every, cfg.exit.starts, cfg.exit.candidates, cfg.exit.iterations, cfg.exit.minibatches
        );
        if let Some(e) = &state.exit {
            s += &format!(
                "; over the run {} starts drawn, {} searched, {} solved",
                e.drawn, e.searched, e.solved
            );
            if !cfg.exit.rewind.is_empty() {
                s += &format!(
                    " ({} of them from the policy's own plan rewound {:?} steps before its failure)",
                    e.rewound, cfg.exit.rewind
                );
            }
            if cfg.exit.anchor {
                s += &format!(", {} wins of the policy kept as labels", e.anchored);
            }
        }
        s += "\n";
    }
    if cfg.improve.every > 0 {
        let i = &cfg.improve;
        s += &format!(
            "- policy improvement at its own states (beyond the paper, no scripted tactic): every {} rounds, {} fresh starts and up to {} replayed failures; along up to {} failed or slow (> {}× the bound) rollouts, {} candidates at up to {} states each, the best labelled where it beats the policy; imitation λ = {} inside the PPO loss; {} of the resets from the replayed failures",
            i.every, i.starts, i.replay, i.max_improved, i.slow_factor,
            i.holds.len() * (i.heading_offsets.len() + i.speed_offsets.len()) * (state.net.act_dim / 2),
            i.states, i.coef, i.replay_share
        );
        if i.max_slow > 0 {
            s += &format!(", and up to {} more slow ones", i.max_slow);
        }
        if let Some(e) = &state.improve {
            s += &format!(
                "; over the run {} rollouts improved, {} states labelled ({} failures turned into successes)",
                e.improved, e.labelled_states, e.fixed
            );
        }
        s += "\n";
    }
    if cfg.ema > 0.0 {
        s += &format!(
            "- exported weights: moving average over rounds, β = {}\n",
            cfg.ema
        );
    }
    if let Some(b) = state.best.as_ref().filter(|_| cfg.keep_best) {
        s += &format!(
            "- checkpoint: the best on the in-training evaluation set ({} + {} situations of the trainer's seed), after round {} of {}\n",
            cfg.eval_episodes, cfg.eval_episodes, b.round, state.round
        );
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
        "- network: hidden {:?}, shared trunk {}, observation `{}` v{}, action frame `{}`, reward `{:?}`\n",
        cfg.hidden,
        cfg.tricks.shared_trunk,
        cfg.observation.name(),
        cfg.observation.version(),
        cfg.action_frame.as_str(),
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
    if let Some(dir) = &cfg.init_from {
        s += &format!(
            "It starts from the finished run `{}` (its `checkpoint.json`), which has to be there, and be the same run, for the command to reproduce this model.\n\n",
            dir.display()
        );
    }
    s += "## Configuration\n\n```toml\n";
    s += &toml::to_string_pretty(cfg)?;
    s += "```\n";
    Ok(s)
}
