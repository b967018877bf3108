//! The batched rollout engine: many rollouts stepped in lockstep, with one
//! [`Controller::act_batch`] call over every live rollout's observation per step (one
//! ONNX Runtime call of batch K instead of K calls of batch 1). Finished rollouts drop
//! out. The search's candidates, Monte-Carlo samples of uncertain starts and (later)
//! plans from many requests all go through it.
//!
//! A rollout here keeps only its summary (outcome, steps, safety margin, return); the
//! plan of the one that matters is flown again by [`super::plan_cancellable`], which
//! records the decisions. Both take their actions from the same controller, and a
//! test checks that a row's actions do not depend on the batch around it, so the replay
//! is the rollout.

use crate::sim::{Env, Outcome, Scenario, State, UavRole};

use super::step::{drive, Base, Lockstep};
use super::{Cancel, Controller, PlanError};

/// How one rollout ended, or how far it got.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The outcome, `None` if the rollout was stopped at the horizon first.
    pub outcome: Option<Outcome>,
    /// Steps simulated since the rollout's start (a re-plan's start is mid-mission).
    pub steps: u32,
    /// The closest any fighter or jammer came to a live SAM's current engagement range,
    /// km (negative: inside it), over the rollout; `f64::INFINITY` if none was ever
    /// near a live SAM.
    pub margin_km: f64,
    /// Undiscounted return of the scenario's reward.
    pub ret: f64,
    /// For a rollout stopped at the horizon: the lower bound on the steps it still
    /// needed (`sim::bound`), so `steps + remaining` bounds when it could have
    /// succeeded. 0 otherwise.
    pub remaining: f64,
}

impl Summary {
    /// Whether the rollout succeeded.
    pub fn succeeded(&self) -> bool {
        matches!(self.outcome, Some(Outcome::Success))
    }
}

/// When lockstep rollouts stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Horizon {
    /// Each to the end of its episode.
    Episode,
    /// None beyond this many steps (a rollout still running there is stopped,
    /// `outcome: None`).
    Steps(u32),
    /// As `Steps`, and also none beyond the step at which the first one succeeds (a
    /// search for the fastest success needs nothing slower).
    FirstSuccess(u32),
}

/// The closest a non-expendable UAV is to a live SAM's current engagement range, km.
pub fn margin_km(scenario: &Scenario, state: &State) -> f64 {
    let mut m = f64::INFINITY;
    for (u, spec) in state.uavs.iter().zip(&scenario.uavs) {
        if !u.alive || spec.role == UavRole::Decoy {
            continue;
        }
        for (s, sspec) in state.sams.iter().zip(&scenario.sams) {
            if s.alive {
                m = m.min((u.pos - s.pos).norm() - s.current_range(sspec));
            }
        }
    }
    m
}

/// Steps every environment of `starts` (each with its current observation) in
/// lockstep with `controller`. `perturb(i, step, action)` may change rollout `i`'s
/// action for step `step` (from 0) after the controller chose it. Checks `cancel`
/// before every step. (The [`Lockstep`] stepper, driven by `controller`.)
pub fn run_lockstep(
    starts: Vec<(Env, Vec<f32>)>,
    controller: &dyn Controller,
    perturb: &mut dyn FnMut(usize, u32, &mut [f32]),
    horizon: Horizon,
    cancel: &Cancel,
) -> Result<Vec<Summary>, PlanError> {
    let mut run = Lockstep::new(starts, Base::Policy, perturb, horizon, cancel.clone());
    drive(&mut run, controller)?;
    Ok(run.into_parts().0)
}
