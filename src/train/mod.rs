//! The offline trainer (cargo feature `train`): PPO with the paper's tricks, and A2C
//! and TRPO as baselines, on the same networks and environments.
//!
//! # Layout
//! Files import down this list, never up (`scripts/module-cycles.py` checks it): the
//! training loop ([`run`]) calls the algorithms, which take a [`learner::Learner`] and
//! never the loop's state.
//! * [`exit_config`] — the settings of search-guided training.
//! * [`config`] — the documented run configuration (paper Table 5 defaults), TOML.
//! * [`envs`] — a run's environments and its evaluation on the trainer's sets.
//! * [`grad`] — batched forward, backward and forward-mode passes of the network.
//! * [`stats`] — running statistics (eqs. 17, 19).
//! * [`optim`] — Adam, clipping, the supervised step.
//! * [`loss`] — the Gaussian policy's loss and its gradient (eqs. 6–10, 15, 16).
//! * [`collect`] — a round's transitions from the environments, GAE (eq. 11).
//! * [`learner`] — `Learner`, the small value every update takes.
//! * [`ppo`], [`a2c`], [`trpo`] — one update rule per algorithm.
//! * [`bc`] — optional warm start: behaviour cloning of the scripted tactic.
//! * [`exit`] — optional search-guided training: the plan-time search as teacher.
//! * [`improve`] — optional policy improvement at the policy's own states.
//! * [`curves`] — learning curves (mean ± std over seeds) as CSV and SVG.
//! * [`metrics_csv`] — a round's row of `metrics.csv`.
//! * [`init`] — fine-tuning from a finished run (`init_from`).
//! * [`best`] — checkpoint selection on the in-training evaluation (`keep_best`).
//! * [`run`] — the training loop: progress, evaluation, checkpoints.
//! * [`artifact`] — the trained model's files: ONNX with metadata, TOML, model card.

pub mod a2c;
pub mod artifact;
pub mod bc;
pub mod best;
pub mod collect;
pub mod config;
pub mod curves;
pub mod envs;
pub mod exit;
pub mod exit_config;
pub mod grad;
pub mod improve;
pub mod init;
pub mod learner;
pub mod loss;
pub mod metrics_csv;
pub mod optim;
pub mod ppo;
pub mod run;
pub mod stats;
pub mod trpo;

pub use artifact::{write_model, ModelFiles};
pub use config::{Algorithm, TrainConfig};
pub use run::{train, TrainerState};
