//! Planning: roll the simulator forward from a checked mission with a controller (an
//! ONNX policy, a Rust network, or the scripted tactic) and record the decision
//! sequence, the trajectory and the events. No I/O and no HTTP: the CLI, the
//! evaluation and the service all call [`plan_mission`] (or [`plan`], which checks the
//! situation first).
//!
//! # Layout
//! Files import down this list, never up (`scripts/module-cycles.py` checks it); this
//! module only declares and re-exports.
//! * [`controller`] — [`Controller`] and its implementations, [`PlanError`], [`Cancel`].
//! * [`record`] — [`Plan`], the recorded mission.
//! * [`summary`] — [`Summary`] and [`Horizon`], what an unrecorded rollout keeps.
//! * [`step`] — rollouts as state machines that ask for their rows' actions, so one
//!   driver or the service's engine (batching across requests) can run them.
//! * [`drive`](mod@drive) — those steppers run with one controller: a recorded plan
//!   ([`plan_mission`]), many rollouts in lockstep ([`run_lockstep`]).
//! * [`search`] — planning by search: the policy proposes, the simulator decides.
//! * [`robust`] — a plan's success probability when the true positions differ.
//! * [`geometry`] — what a plan looks like on the map: range rings, where each event
//!   happened, route simplification to waypoints. Pictures, GeoJSON and the API's
//!   answer all take their geometry from here.

pub mod controller;
pub mod drive;
pub mod geometry;
pub mod record;
pub mod robust;
pub mod search;
pub mod step;
pub mod summary;

pub use controller::{Cancel, Controller, Offset, PlanError, Replay, Scripted, Stochastic, Zero};
pub use drive::{drive, plan, plan_cancellable, plan_mission, run_lockstep};
pub use record::{Decision, Plan, UnitCommand};
pub use summary::{margin_km, Horizon, Summary};
