//! Planning: roll the simulator forward from a checked mission with a controller (an
//! ONNX policy, a Rust network, or the scripted tactic) and record the decision
//! sequence, the trajectory and the events. No I/O and no HTTP: the CLI, the
//! evaluation and the service all call [`plan_mission`] (or [`plan`], which checks the
//! situation first).
//!
//! # Layout
//! * this module — [`Controller`], [`Plan`] and the rollout that makes one.
//! * [`step`] — rollouts as state machines that ask for their rows' actions, so one
//!   driver or the service's engine (batching across requests) can run them.
//! * [`batch`] — many rollouts in lockstep, one batched inference per step.
//! * [`search`] — planning by search: the policy proposes, the simulator decides.
//! * [`robust`] — a plan's success probability when the true positions differ.
//! * [`geometry`] — what a plan looks like on the map: range rings, where each event
//!   happened, route simplification to waypoints. Pictures, GeoJSON and the API's
//!   answer all take their geometry from here.

pub mod batch;
pub mod geometry;
pub mod robust;
pub mod search;
pub mod step;

use serde::{Deserialize, Serialize};

use crate::fields::FieldErrors;
use crate::policy::{ActorCritic, OnnxPolicy, RuntimeError};
use crate::sim::{
    tactic::scripted_action, Env, EnvError, Event, Mission, Outcome, Scenario, Situation,
};

/// Something that picks actions: the seam between the simulator and a policy.
pub trait Controller {
    /// The action for the current state (`obs` is its observation).
    fn act(&self, env: &Env, obs: &[f32]) -> Result<Vec<f32>, PlanError>;

    /// The actions of many environments at once (`obs` holds their observations row
    /// by row), appended to `out`. One call per step of the batched engine; an ONNX
    /// policy answers it with one inference of the whole batch. A row's action must not
    /// depend on the other rows.
    fn act_batch(&self, envs: &[&Env], obs: &[f32], out: &mut Vec<f32>) -> Result<(), PlanError> {
        let d = obs.len() / envs.len().max(1);
        for (env, row) in envs.iter().zip(obs.chunks_exact(d.max(1))) {
            out.extend(self.act(env, row)?);
        }
        Ok(())
    }
}

/// The scripted expert tactic.
#[derive(Clone, Copy, Debug, Default)]
pub struct Scripted;

impl Controller for Scripted {
    fn act(&self, env: &Env, _obs: &[f32]) -> Result<Vec<f32>, PlanError> {
        Ok(scripted_action(env.scenario(), env.state()))
    }
}

impl Controller for ActorCritic {
    fn act(&self, _env: &Env, obs: &[f32]) -> Result<Vec<f32>, PlanError> {
        Ok(self.forward_one(obs).0)
    }
}

impl Controller for OnnxPolicy {
    fn act(&self, _env: &Env, obs: &[f32]) -> Result<Vec<f32>, PlanError> {
        Ok(self.infer(obs)?.0)
    }

    fn act_batch(&self, envs: &[&Env], obs: &[f32], out: &mut Vec<f32>) -> Result<(), PlanError> {
        if !envs.is_empty() {
            out.extend(self.infer(obs)?.0);
        }
        Ok(())
    }
}

/// No controller: every action zero (straight east at mid speed), for search that
/// takes no policy as its prior.
#[derive(Clone, Copy, Debug, Default)]
pub struct Zero;

impl Controller for Zero {
    fn act(&self, env: &Env, _obs: &[f32]) -> Result<Vec<f32>, PlanError> {
        Ok(vec![0.0; env.scenario().act_dim()])
    }
}

/// A recorded action sequence flown again by step (zeros past its end): a plan's
/// actions, open loop.
#[derive(Clone, Debug)]
pub struct Replay(pub Vec<Vec<f32>>);

impl Controller for Replay {
    fn act(&self, env: &Env, _obs: &[f32]) -> Result<Vec<f32>, PlanError> {
        Ok(self
            .0
            .get(env.episode_step() as usize)
            .cloned()
            .unwrap_or_else(|| vec![0.0; env.scenario().act_dim()]))
    }
}

/// A controller whose actions are offset by a fixed sequence: `inner`'s action at step
/// `t` plus `offsets[t]` (zero past the sequence's end). A search candidate, flown
/// again to record its plan.
pub struct Offset<'a> {
    /// The controller offset.
    pub inner: &'a dyn Controller,
    /// Per step, one offset per action value.
    pub offsets: &'a [Vec<f32>],
}

impl Controller for Offset<'_> {
    fn act(&self, env: &Env, obs: &[f32]) -> Result<Vec<f32>, PlanError> {
        let mut a = self.inner.act(env, obs)?;
        if let Some(d) = self.offsets.get(env.episode_step() as usize) {
            crate::sim::action::add_offset(env.scenario().action_frame, &mut a, d);
        }
        Ok(a)
    }
}

/// A policy's mean plus Gaussian noise of the policy's own standard deviation, seeded:
/// the stochastic plans of `deterministic: false`. The same seed gives the same plan.
pub struct Stochastic<'a> {
    inner: &'a dyn Controller,
    std: Vec<f32>,
    rng: std::cell::RefCell<crate::rng::Rng>,
}

impl<'a> Stochastic<'a> {
    /// Wraps `inner` with noise of standard deviation `exp(log_std)`.
    pub fn new(inner: &'a dyn Controller, log_std: Vec<f32>, seed: u64) -> Self {
        Stochastic {
            inner,
            std: log_std.iter().map(|l| l.exp()).collect(),
            rng: std::cell::RefCell::new(crate::rng::Rng::seed_from_u64(seed)),
        }
    }
}

impl Controller for Stochastic<'_> {
    fn act(&self, env: &Env, obs: &[f32]) -> Result<Vec<f32>, PlanError> {
        let mut a = self.inner.act(env, obs)?;
        let mut rng = self.rng.borrow_mut();
        for (x, s) in a.iter_mut().zip(self.std.iter().cycle()) {
            *x += s * rng.normal() as f32;
        }
        Ok(a)
    }
}

/// Errors of planning.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The situation does not fit the scenario (only from [`plan`]: a [`Mission`] is
    /// already checked).
    #[error("invalid situation: {0}")]
    Situation(FieldErrors),
    /// The controller broke the environment's contract (e.g. a wrong action length).
    #[error(transparent)]
    Env(#[from] EnvError),
    /// The policy failed to run.
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    /// The rollout was cancelled (its request was gone) after `steps` steps.
    #[error("cancelled after {steps} steps")]
    Cancelled {
        /// Steps simulated before it stopped.
        steps: u32,
    },
}

/// A cancellation flag a rollout checks between steps: set it (from any thread) and the
/// rollout stops at its next step with [`PlanError::Cancelled`], freeing its thread.
#[derive(Clone, Debug, Default)]
pub struct Cancel(std::sync::Arc<std::sync::atomic::AtomicBool>);

impl Cancel {
    /// A flag not yet set.
    pub fn new() -> Cancel {
        Cancel::default()
    }

    /// Asks the rollouts watching this flag to stop.
    pub fn cancel(&self) {
        self.0.store(true, std::sync::atomic::Ordering::Relaxed);
    }

    /// Whether [`Cancel::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// One UAV's command for one step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnitCommand {
    /// UAV index in the scenario.
    pub uav: usize,
    /// Compass heading, degrees clockwise from north, [0, 360).
    pub heading_compass_deg: f64,
    /// Math heading, radians counter-clockwise from east, (−π, π].
    pub heading_math_rad: f64,
    /// Commanded ground speed, m/s.
    pub speed_mps: f64,
}

/// The commands of one decision step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// Step number, from 1.
    pub step: u32,
    /// Mission time at the start of the step, s.
    pub t_start_s: f64,
    /// Commands of the UAVs alive at the start of the step.
    pub commands: Vec<UnitCommand>,
}

/// A planned mission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// How the rollout ended.
    pub outcome: Outcome,
    /// The step it started from: 0, or the step of the mission under way it re-plans.
    pub start_step: u32,
    /// The step it ended at (steps simulated since t = 0, counting the mission's own
    /// steps before a re-plan).
    pub steps: u32,
    /// Seconds per step (the scenario's).
    pub dt_s: f64,
    /// Mission time at the end, s.
    pub mission_time_s: f64,
    /// The decision sequence.
    pub decisions: Vec<Decision>,
    /// The raw action of every step, as the environment took it (the decisions are
    /// its meaning): what flies the plan again, exactly.
    pub actions: Vec<Vec<f32>>,
    /// Per UAV, its position at the start and after every step while alive, km: point
    /// `k` is the position at [`Plan::time_at`]`(k)`.
    pub tracks: Vec<Vec<[f64; 2]>>,
    /// Every event with its time.
    pub events: Vec<Event>,
}

impl Plan {
    /// Mission time after `k` steps of this plan, s: the time of track point `k`.
    pub fn time_at(&self, k: usize) -> f64 {
        (self.start_step as usize + k) as f64 * self.dt_s
    }

    /// Where UAV `uav` was after mission step `step` (its last position if it was lost
    /// or left the map earlier, its first if `step` is before the plan), km.
    pub fn position(&self, uav: usize, step: u32) -> [f64; 2] {
        let t = &self.tracks[uav];
        t[(step.saturating_sub(self.start_step) as usize).min(t.len() - 1)]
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
/// (checked before every step). (The [`step::Rollout`] stepper, driven by
/// `controller`.)
pub fn plan_cancellable(
    mission: &Mission,
    controller: &dyn Controller,
    cancel: &Cancel,
) -> Result<Plan, PlanError> {
    let mut rollout = step::Rollout::new(
        mission,
        step::Base::Policy,
        step::Post::None,
        cancel.clone(),
    );
    step::drive(&mut rollout, controller)?;
    Ok(rollout.into_plan().expect("a driven rollout is done"))
}
