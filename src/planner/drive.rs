//! Running steppers with one controller: [`drive`] (any [`Stepper`]), the single
//! recorded rollout of a plan ([`plan_mission`], [`plan_cancellable`], [`plan`], which
//! checks a situation first) and the batched lockstep engine ([`run_lockstep`]): many
//! rollouts in lockstep, with one [`Controller::act_batch`] call over every live
//! rollout's observation per step (one ONNX Runtime call of batch K instead of K calls
//! of batch 1). Finished rollouts drop out. The search's candidates and Monte-Carlo
//! samples of uncertain starts go through it.
//!
//! A lockstep rollout keeps only its summary (outcome, steps, safety margin, return);
//! the plan of the one that matters is flown again by [`plan_cancellable`], which
//! records the decisions. Both take their actions from the same controller, and a
//! test checks that a row's actions do not depend on the batch around it, so the replay
//! is the rollout.

use crate::sim::{Env, Mission, Scenario, Situation};

use super::controller::{Cancel, Controller, PlanError};
use super::record::Plan;
use super::step::{Base, Lockstep, Need, Post, Recorder, Stepper};
use super::summary::{Horizon, Summary};

/// Runs `stepper` to its end, `policy` answering every row.
pub fn drive(stepper: &mut dyn Stepper, policy: &dyn Controller) -> Result<(), PlanError> {
    let mut obs = Vec::new();
    let mut actions = Vec::new();
    loop {
        obs.clear();
        match stepper.next_rows(&mut obs)? {
            Need::Done => return Ok(()),
            Need::Rows(0) => {}
            Need::Rows(_) => {
                actions.clear();
                stepper.answer(policy, &obs, &mut actions)?;
                stepper.feed(&actions)?;
            }
        }
    }
}

/// Plans from `situation` on `scenario` with `controller`, checking the situation
/// first.
pub fn plan(
    scenario: &Scenario,
    situation: &Situation,
    controller: &dyn Controller,
) -> Result<Plan, PlanError> {
    let mission =
        Mission::new(scenario.clone(), situation.clone()).map_err(PlanError::Situation)?;
    plan_mission(&mission, controller)
}

/// Plans `mission` with `controller`: one rollout to the end of the episode.
pub fn plan_mission(mission: &Mission, controller: &dyn Controller) -> Result<Plan, PlanError> {
    plan_cancellable(mission, controller, &Cancel::new())
}

/// [`plan_mission`], stopping early with [`PlanError::Cancelled`] once `cancel` is set
/// (checked before every step). (The [`Recorder`] stepper, driven by
/// `controller`.)
pub fn plan_cancellable(
    mission: &Mission,
    controller: &dyn Controller,
    cancel: &Cancel,
) -> Result<Plan, PlanError> {
    let mut rollout = Recorder::new(mission, Base::Policy, Post::None, cancel.clone());
    drive(&mut rollout, controller)?;
    Ok(rollout.into_plan().expect("a driven rollout is done"))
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
