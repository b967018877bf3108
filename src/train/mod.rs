//! The offline trainer (cargo feature `train`): PPO with the paper's tricks, and A2C
//! and TRPO as baselines, on the same networks and environments.
//!
//! # Layout
//! * [`config`] — the documented run configuration (paper Table 5 defaults), TOML.
//! * [`grad`] — batched forward, backward and forward-mode passes of the network.
//! * [`common`] — Adam, clipping, running statistics, rollouts, GAE, the losses.
//! * [`ppo`], [`a2c`], [`trpo`] — one update rule per algorithm.
//! * [`bc`] — optional warm start: behaviour cloning of the scripted tactic.
//! * [`exit`] — optional search-guided training: the plan-time search as teacher.
//! * [`plot`] — learning curves (mean ± std over seeds) as CSV and SVG.
//! * [`run`] — the training loop: metrics CSV, progress, evaluation, checkpoints.
//! * [`artifact`] — the trained model's files: ONNX with metadata, TOML, model card.

pub mod a2c;
pub mod artifact;
pub mod bc;
pub mod common;
pub mod config;
pub mod exit;
pub mod grad;
pub mod plot;
pub mod ppo;
pub mod run;
pub mod trpo;

pub use artifact::{write_model, ModelFiles};
pub use config::{Algorithm, TrainConfig};
pub use run::{train, TrainerState};
