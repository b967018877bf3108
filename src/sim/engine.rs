//! The engine: the environment, its state at t = 0, the engagement rules of
//! `sead-model.md` ([`super::rules`]) applied in their fixed order, and the
//! Gymnasium-style `reset` / `step` contract.
//!
//! One step, in this order: (1) every live UAV moves by its command (eq. 12; a UAV
//! that leaves the map takes no further part); (2) jamming is recomputed (a jammer
//! covers every SAM within its jam range); (3) SAM fire, simultaneous: each ready SAM
//! picks the nearest UAV within its current range among those alive when the phase
//! began (ties: lowest index), every pick is destroyed and every SAM that fired stays
//! busy for its re-engagement; (4) fighter fire, simultaneous: each live fighter with a
//! weapon left destroys the nearest live SAM within its attack range; (5) the outcome:
//! failure if a non-expendable UAV was lost or any UAV left the map (failure wins over
//! success in the same step), success if every SAM is destroyed, failure
//! `out_of_weapons` if the live fighters' weapons left are fewer than the live SAMs,
//! truncation at the step cap. With one SAM and one fighter (the paper's scenarios)
//! the simultaneous rules are the sequential ones. With a clearance (a planning buffer, [`super::clearance`]), rule 3 ends with its
//! check: a fighter or jammer within it of a SAM ready during the step fails
//! `too_close`.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::action::Command;
use super::allocation::Allocation;
use super::clearance::StepStart;
use super::events::{Event, Outcome};
use super::observation::ObsLayout;
use super::randomise::sample_situation;
use super::reward::{potential, potential_under, step_reward};
pub use super::rules::update_jamming_quietly;
use super::rules::{self, update_jamming};
use super::scenario::Scenario;
use super::situation::{Mission, Situation};
use super::state::{SamState, State, UavState};
use crate::fields::FieldErrors;
use crate::rng::Rng;

/// Side information of `reset` and `step`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Info {
    /// Steps taken so far.
    pub step: u32,
    /// Events of this step (of `reset`: none).
    pub events: Vec<Event>,
    /// Set when the episode ended on this step.
    pub outcome: Option<Outcome>,
}

/// What `step` returns: Gymnasium's `(obs, reward, terminated, truncated, info)`.
#[derive(Clone, Debug, PartialEq)]
pub struct StepResult {
    /// Observation after the step.
    pub obs: Vec<f32>,
    /// Reward of the transition.
    pub reward: f64,
    /// A terminal state was reached (success or failure): do not bootstrap.
    pub terminated: bool,
    /// The step cap was reached: bootstrap from `obs`.
    pub truncated: bool,
    /// Events and outcome.
    pub info: Info,
}

/// Errors of the environment API.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EnvError {
    /// The scenario is inconsistent.
    #[error("invalid scenario: {}", .0.join("; "))]
    Scenario(Vec<String>),
    /// The situation (or resumed state) does not fit the scenario.
    #[error("invalid situation: {0}")]
    Situation(FieldErrors),
    /// The action vector has the wrong length.
    #[error("action has {got} values, the scenario needs {expected}")]
    ActionLength {
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
}

/// One SEAD environment. Deterministic: the same scenario, seed (or situation) and
/// actions give the same episode, bit for bit. No I/O.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Env {
    scenario: Scenario,
    state: State,
    rng: Rng,
    /// Shaping potential of the current state (cached for the shaped reward).
    potential: f64,
    done: bool,
    /// The step the episode began at: 0 from a start, the state's step when resumed
    /// mid-mission (so that a plan's step-indexed offsets count from its own start).
    #[serde(default)]
    started_at: u32,
    /// The `strike` allocation the `unit_target` layout shows the policy: proposed at
    /// every start, or the mission's own ([`Mission::with_allocation`]: the planner's search).
    #[serde(default)]
    allocation: Option<Allocation>,
    /// Training's mixture of package sizes ([`Env::set_package_mixture`]): the chance
    /// that a random start leaves each optional unit and SAM out. 0: none.
    #[serde(default)]
    package_mixture: f64,
}

/// Spread of the log-normal factor on the allocation's costs at a training start.
pub const ALLOCATION_NOISE: f64 = 0.3;

impl Env {
    /// A new environment at the nominal start (call `reset` before stepping).
    pub fn new(scenario: Scenario) -> Result<Env, EnvError> {
        scenario.validate().map_err(EnvError::Scenario)?;
        let nominal = Situation::nominal(&scenario);
        Ok(Env::at(scenario, &nominal))
    }

    /// An environment started at a checked mission: nothing left to validate.
    pub fn start(mission: &Mission) -> (Env, Vec<f32>, Info) {
        let mut env = Env::at(mission.scenario().clone(), mission.situation());
        let info = match mission.resumed() {
            None => env.begin(mission.situation()),
            Some(state) => {
                env.resume_checked(state.clone());
                Info {
                    step: state.step,
                    ..Info::default()
                }
            }
        };
        if let Some(a) = mission.allocation() {
            env.allocation = Some(a.clone());
            env.potential = env.potential_now();
        }
        let obs = env.observe();
        (env, obs, info)
    }

    /// Takes `state` as the current one (its counts fit the scenario).
    fn resume_checked(&mut self, state: State) {
        self.started_at = state.step;
        self.state = state;
        self.done = false;
        self.propose_allocation(None);
        self.potential = self.potential_now();
    }

    /// An environment started at `situation` without the start's check: for
    /// Monte-Carlo samples of true positions, which may put a unit anywhere (the
    /// caller keeps them on the map). The counts must fit the scenario.
    pub fn start_at(scenario: &Scenario, situation: &Situation) -> (Env, Vec<f32>, Info) {
        let mut env = Env::at(scenario.clone(), situation);
        let info = env.begin(situation);
        let obs = env.observe();
        (env, obs, info)
    }

    fn at(scenario: Scenario, situation: &Situation) -> Env {
        let state = initial_state(&scenario, situation);
        let mut env = Env {
            scenario,
            state,
            rng: Rng::seed_from_u64(0),
            potential: 0.0,
            done: false,
            started_at: 0,
            allocation: None,
            package_mixture: 0.0,
        };
        env.potential = potential(&env.scenario, &env.state);
        env
    }

    /// Training's mixture of package sizes: from now on every random start leaves each
    /// fighter but one, each SAM but one and each jammer or decoy out with chance `p`
    /// (lost before the start; at least one jammer or decoy stays when there was one),
    /// so that one run of fixed rows sees every smaller package, a decoy-only one among
    /// them. Planning never sets it.
    pub fn set_package_mixture(&mut self, p: f64) {
        self.package_mixture = p.clamp(0.0, 1.0);
    }

    /// The random start's units and SAMs left out by [`Env::set_package_mixture`].
    fn leave_units_out(&mut self) {
        let p = self.package_mixture;
        let sc = &self.scenario;
        let st = &mut self.state;
        let mut first_fighter = true;
        let mut supports = Vec::new();
        for (i, spec) in sc.uavs.iter().enumerate() {
            let out = self.rng.uniform() < p;
            match spec.role {
                super::scenario::UavRole::Fighter => {
                    if !first_fighter && out {
                        st.uavs[i].alive = false;
                    }
                    first_fighter = false;
                }
                _ => {
                    supports.push(i);
                    if out {
                        st.uavs[i].alive = false;
                    }
                }
            }
        }
        if !supports.is_empty() && supports.iter().all(|&i| !st.uavs[i].alive) {
            let k = (self.rng.uniform() * supports.len() as f64) as usize;
            st.uavs[supports[k.min(supports.len() - 1)]].alive = true;
        }
        for j in 1..st.sams.len() {
            if self.rng.uniform() < p {
                st.sams[j].alive = false;
            }
        }
        rules::update_jamming_quietly(sc, st);
        self.propose_allocation(None);
        self.potential = self.potential_now();
    }

    /// Under the `unit_target` layout, the allocation proposed for the current state
    /// (`noise`: a candidate off the proposal); no allocation under any other.
    fn propose_allocation(&mut self, noise: Option<(&mut Rng, f64)>) {
        self.allocation = (self.scenario.observation == ObsLayout::UnitTarget)
            .then(|| Allocation::propose(&self.scenario, &self.state, noise));
    }

    /// The shaping potential Φ of the current state, under its allocation if any.
    pub fn potential_now(&self) -> f64 {
        potential_under(&self.scenario, &self.state, self.allocation.as_ref())
    }

    /// The allocation the observation shows (the `unit_target` layout's).
    pub fn allocation(&self) -> Option<&Allocation> {
        self.allocation.as_ref()
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Steps taken since the episode began (its start or the state it resumed from).
    pub fn episode_step(&self) -> u32 {
        self.state.step - self.started_at
    }

    /// Whether the episode has ended (terminated or truncated).
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// Re-seeds the generator the random starts are drawn from (Gymnasium's
    /// `reset(seed=…)` with a situation given: the later starts follow the seed).
    pub fn set_seed(&mut self, seed: u64) {
        self.rng = Rng::seed_from_u64(seed);
    }

    /// How the next random starts are drawn (Gymnasium's `reset` option
    /// `randomise`): the scenario's randomisation, changed.
    pub fn set_randomisation(&mut self, randomisation: super::scenario::Randomisation) {
        self.scenario.randomisation = randomisation;
    }

    /// Gymnasium `reset`: draws a start by the scenario's randomisation. With a seed the
    /// generator is re-seeded; without, it continues its stream.
    pub fn reset(&mut self, seed: Option<u64>) -> (Vec<f32>, Info) {
        if let Some(s) = seed {
            self.rng = Rng::seed_from_u64(s);
        }
        let situation =
            sample_situation(&self.scenario, self.scenario.randomisation, &mut self.rng);
        let info = self.begin(&situation);
        if self.package_mixture > 0.0 {
            self.leave_units_out();
        }
        if self.allocation.is_some() {
            // Training's variety: every start's allocation a little off the proposal,
            // as the planner's searched candidates are.
            let noise = Some((&mut self.rng, ALLOCATION_NOISE));
            self.allocation = Some(Allocation::propose(&self.scenario, &self.state, noise));
            self.potential = self.potential_now();
        }
        (self.observe(), info)
    }

    /// Starts an episode from a given situation, checking it first (a [`Mission`] is
    /// the checked form: see [`Env::start`]).
    pub fn reset_to(&mut self, situation: &Situation) -> Result<(Vec<f32>, Info), EnvError> {
        let problems = situation.problems(&self.scenario);
        if !problems.is_empty() {
            return Err(EnvError::Situation(problems));
        }
        let info = self.begin(situation);
        Ok((self.observe(), info))
    }

    /// Resumes from an arbitrary mid-episode `state` (replays, tests of single rules).
    /// Only the unit counts are checked: unlike a start, a mid-episode state may have
    /// units inside a SAM's range.
    pub fn resume(&mut self, state: State) -> Result<Vec<f32>, EnvError> {
        if state.uavs.len() != self.scenario.uavs.len()
            || state.sams.len() != self.scenario.sams.len()
        {
            let mut e = FieldErrors::new();
            e.push("state", "unit counts do not match the scenario");
            return Err(EnvError::Situation(e));
        }
        self.resume_checked(state);
        Ok(self.observe())
    }

    fn begin(&mut self, situation: &Situation) -> Info {
        self.state = initial_state(&self.scenario, situation);
        self.started_at = 0;
        // Jamming at t = 0, so that the first observation already says it; its events
        // carry step 0.
        let mut events = Vec::new();
        update_jamming(&self.scenario, &mut self.state, &mut events);
        self.done = false;
        self.propose_allocation(None);
        self.potential = self.potential_now();
        Info {
            step: 0,
            events,
            outcome: None,
        }
    }

    /// The observation of the current state.
    pub fn observe(&self) -> Vec<f32> {
        let mut out = vec![0.0; self.scenario.obs_dim()];
        self.observe_into(&mut out);
        out
    }

    /// Writes the observation of the current state into `out` (length `obs_dim`).
    pub fn observe_into(&self, out: &mut [f32]) {
        self.scenario
            .observation
            .write(&self.scenario, &self.state, self.allocation.as_ref(), out);
    }

    /// Gymnasium `step`: the rules of the module docs, in their order. Stepping an
    /// ended episode is a no-op that repeats the end.
    pub fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError> {
        let expected = self.scenario.act_dim();
        if action.len() != expected {
            return Err(EnvError::ActionLength {
                expected,
                got: action.len(),
            });
        }
        if self.done {
            return Ok(StepResult {
                obs: self.observe(),
                reward: 0.0,
                terminated: true,
                truncated: false,
                info: Info {
                    step: self.state.step,
                    ..Info::default()
                },
            });
        }
        let sc = &self.scenario;
        let st = &mut self.state;
        st.step += 1;
        let mut events = Vec::new();
        // Only a clearance needs the step's start (no allocation per step without).
        let start = (sc.clearance_km > 0.0).then(|| StepStart::of(st));
        rules::move_uavs(sc, st, action, &mut events); // 1.
        rules::update_jamming(sc, st, &mut events); // 2.
        let shot_down = rules::sam_fire(sc, st, &mut events, start.as_ref()); // 3.
        rules::fighter_fire(sc, st, &mut events); // 4.
        let outcome = rules::outcome(sc, st, shot_down); // 5.
        let time_s = st.step as f64 * sc.dt_s;
        for e in &mut events {
            e.step = st.step;
            e.time_s = time_s;
        }
        let terminated = matches!(outcome, Some(Outcome::Success | Outcome::Failure { .. }));
        let truncated = matches!(outcome, Some(Outcome::Truncated));
        let new_potential = potential_under(sc, st, self.allocation.as_ref());
        let reward = step_reward(sc, st, outcome.as_ref(), self.potential, new_potential);
        self.potential = new_potential;
        self.done = terminated || truncated;
        Ok(StepResult {
            obs: self.observe(),
            reward,
            terminated,
            truncated,
            info: Info {
                step: self.state.step,
                events,
                outcome,
            },
        })
    }
}

/// The state at t = 0. Under flight limits every UAV is already flying, toward its
/// nearest SAM at the start speed; otherwise it has flown nothing yet.
fn initial_state(sc: &Scenario, situation: &Situation) -> State {
    let sams: Vec<Vector2<f64>> = situation
        .sams
        .iter()
        .map(|p| Vector2::new(p[0], p[1]))
        .collect();
    let start = |pos: Vector2<f64>| match &sc.flight {
        None => Command {
            heading_rad: 0.0,
            speed_mps: 0.0,
        },
        Some(f) => {
            let to = sams
                .iter()
                .map(|s| s - pos)
                .min_by(|a, b| a.norm().total_cmp(&b.norm()))
                .unwrap_or_else(|| Vector2::new(1.0, 0.0));
            Command {
                heading_rad: super::action::wrap_pi(to.y.atan2(to.x)),
                speed_mps: f.start_speed_mps,
            }
        }
    };
    State {
        step: 0,
        uavs: situation
            .uavs
            .iter()
            .zip(&sc.uavs)
            .map(|(p, spec)| {
                let pos = Vector2::new(p[0], p[1]);
                UavState {
                    pos,
                    alive: true,
                    left_map: false,
                    last_command: start(pos),
                    weapons: spec.weapons,
                }
            })
            .collect(),
        sams: situation
            .sams
            .iter()
            .map(|p| SamState {
                pos: Vector2::new(p[0], p[1]),
                alive: true,
                jammed: false,
                cooldown: 0,
            })
            .collect(),
    }
}
