//! The seam between the simulator and whatever picks actions: [`Controller`] (an ONNX
//! policy, a Rust network, the scripted tactic, zeros, a replayed plan, a candidate's
//! offsets, seeded sampling), the errors of planning and the cancellation flag a
//! rollout checks between steps.

use crate::fields::FieldErrors;
use crate::policy::{ActorCritic, OnnxPolicy, RuntimeError};
use crate::sim::{tactic::scripted_action, Env, EnvError};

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
        if obs.len() == self.obs_dim {
            return Ok(self.forward_one(obs).0);
        }
        // One row per UAV (the `unit` layout): the same network on every row.
        Ok(self.forward(obs).action)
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

/// A decision sequence flown, then every UAV on along its last leg — its last heading
/// and speed, in whatever action frame the scenario has — which is what a vehicle does
/// at the end of a mission that has no end item. The open-loop robustness estimate
/// flies its samples so, up to the step cap: a sample whose SAM stands a little
/// further than believed still reaches it.
pub struct ReplayThenFlyOn(pub Vec<Vec<f32>>);

impl Controller for ReplayThenFlyOn {
    fn act(&self, env: &Env, _obs: &[f32]) -> Result<Vec<f32>, PlanError> {
        if let Some(a) = self.0.get(env.episode_step() as usize) {
            return Ok(a.clone());
        }
        let (sc, state) = (env.scenario(), env.state());
        let mut out = Vec::with_capacity(sc.act_dim());
        for (i, u) in state.uavs.iter().enumerate() {
            let c = u.last_command;
            out.extend(crate::sim::action::action_for(
                sc,
                state,
                i,
                c.heading_rad,
                c.speed_mps,
            ));
        }
        Ok(out)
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
    /// The situation does not fit the scenario (only from [`super::plan`]: a [`crate::sim::Mission`] is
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
