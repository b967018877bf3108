//! `sead_planner`: a UAV suppression-of-enemy-air-defence (SEAD) mission planner built
//! on deep reinforcement learning, after Yue et al., "Deep Reinforcement Learning for
//! UAV Intelligent Mission Planning".
//!
//! A PPO policy is trained offline in a deterministic 2-D simulator, exported to ONNX,
//! and an online planner rolls the simulator forward with that policy to turn an
//! initial situation into a decision sequence that a controller can fly.
//!
//! # Layout
//! * [`rng`] — the seeded generator behind every random draw.
//! * [`fields`] — field-level validation errors, the one shape every check reports.
//! * [`sim`] — the simulator: scenarios, engine, observations, rewards,
//!   randomisation, scripted tactics, vectorised environments. No I/O.
//! * [`policy`] — the policy contract: the actor-critic network, its ONNX export and
//!   the ONNX Runtime loader that checks a model before serving it.
//! * [`evaluation`] — the evaluation protocol: held-out sets, success rates, breakdowns.
//! * [`train`] — (feature `train`) PPO, A2C and TRPO trainers.
//! * [`planner`] — rolls a controller forward from a mission into a plan; the plan's
//!   geometry (rings, event positions, waypoints).
//! * [`render`] — SVG (and PNG) pictures of plans in the paper's style.
//! * [`geo`] — the map on the Earth: a checked geographic origin and its projection.
//! * [`api`] — the JSON vocabulary of requests and answers (plan, GeoJSON, scenarios),
//!   shared by the service and the CLI.
//! * [`service`] — (feature `serve`) the HTTP planning service.
//! * [`cli`] — the command-line interface behind the binary.

pub mod api;
pub mod cli;
pub mod evaluation;
pub mod fields;
pub mod geo;
pub mod planner;
pub mod policy;
pub mod render;
pub mod rng;
#[cfg(feature = "serve")]
pub mod service;
pub mod sim;
#[cfg(feature = "train")]
pub mod train;
