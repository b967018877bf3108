//! The 2-D SEAD simulator of the paper (§4.1–4.2, §5.1, §5.3) with the semantics of
//! `sead-model.md`. It does no I/O and knows nothing of HTTP or ONNX: a scenario is a
//! value, an environment is a deterministic state machine over it.
//!
//! # Layout
//! * [`scenario`] — scenarios as data, the built-in ones; [`flight`] — the fixed-wing
//!   flight limits; [`package`] — a strike package's make-up and the family's limits.
//! * [`bound`] — the physical lower bound on a mission's steps to success.
//! * [`action`] — the single mapping from policy outputs to flight commands.
//! * [`situation`] — where units start, its check, and [`Mission`] (the checked form).
//! * [`events`] — outcomes, failure reasons and events, each with its one name.
//! * [`state`] — the dynamic state of the UAVs and SAMs.
//! * [`rules`] — the engagement rules, one function each; [`engine`] — the environment,
//!   `reset` / `step`.
//! * [`clearance`] — the planning buffer around ready SAMs' ranges (rule 3's last check).
//! * [`observation`] — the `paper` and `markov` observation layouts.
//! * [`reward`] — the `paper` and `shaped` rewards.
//! * [`randomise`] — `local` and `wide` start randomisation.
//! * [`tactic`] — scripted expert tactics (baseline and test oracle); [`sequential`] —
//!   the `strike` family's sequential baseline.
//! * [`vec_env`] — many environments stepped together, with auto-reset.

pub mod action;
pub mod allocation;
pub mod bound;
pub mod clearance;
pub mod engine;
pub mod events;
pub mod flight;
pub mod observation;
pub mod package;
pub mod randomise;
pub mod reward;
pub mod rules;
pub mod scenario;
pub mod sequential;
pub mod situation;
pub mod state;
pub mod tactic;
pub mod unit_obs;
pub mod vec_env;

pub use action::{map_action, ActionFrame, Command};
pub use engine::{Env, EnvError, Info, StepResult};
pub use events::{Event, EventKind, Failure, FailureReason, Outcome, OutcomeStatus};
pub use observation::ObsLayout;
pub use reward::RewardKind;
pub use scenario::{Family, Package, Randomisation, Scenario, UavRole};
pub use situation::{Mission, Situation};
pub use state::State;
pub use vec_env::VecEnv;

/// Runs one episode from `situation` with a policy given as a closure from the
/// environment to an action, returning every step's result (the last one ends the
/// episode): the Gymnasium loop, for tests and experiments that want the rewards. Plans
/// (with their decisions and tracks) come from `planner::plan`.
pub fn rollout<F>(
    env: &mut Env,
    situation: &Situation,
    mut policy: F,
) -> Result<Vec<StepResult>, EnvError>
where
    F: FnMut(&Env, &[f32]) -> Vec<f32>,
{
    let (mut obs, _) = env.reset_to(situation)?;
    let mut steps = Vec::new();
    loop {
        let action = policy(env, &obs);
        let r = env.step(&action)?;
        obs = r.obs.clone();
        let done = r.terminated || r.truncated;
        steps.push(r);
        if done {
            return Ok(steps);
        }
    }
}
