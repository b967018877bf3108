//! Rollouts as state machines. A [`Stepper`] says which observation rows it needs the
//! policy's actions for ([`Stepper::next_rows`]), then takes them
//! ([`Stepper::feed`]); between the two it is just data. So whoever holds the policy
//! decides how to run the inference: [`super::drive()`] runs one stepper with a controller (the
//! CLI, evaluation, tests), and the service's engine runs many at once, with one
//! inference per model over the rows of all of them (batching across requests).
//!
//! * [`Recorder`] records a plan (decisions, tracks, events) as it goes;
//! * [`Lockstep`] steps many environments together and keeps only their summaries
//!   (search candidates, Monte-Carlo samples).
//!
//! A stepper whose actions need no policy ([`Base::Direct`]: the scripted tactic, a
//! recorded plan, zeros) computes them itself and needs no rows.

use crate::rng::Rng;
use crate::sim::action::{add_offset, ActionFrame};
use crate::sim::bound::remaining_steps;
use crate::sim::{Env, Mission, Outcome};

use super::controller::{Cancel, Controller, PlanError};
use super::record::{Decision, Plan, UnitCommand};
use super::summary::{margin_km, Horizon, Summary};

/// What a stepper needs next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Need {
    /// Actions for this many rows, which it appended to the buffer.
    Rows(usize),
    /// Nothing: it is done.
    Done,
}

/// A rollout (or many) advanced one step at a time by whoever has the actions.
pub trait Stepper {
    /// Appends the observations it needs actions for now to `obs` (row by row) and
    /// says how many; `Need::Done` once finished. Checks cancellation.
    fn next_rows(&mut self, obs: &mut Vec<f32>) -> Result<Need, PlanError>;

    /// The environments of the rows last asked for, in order (for controllers that
    /// read the state, such as the scripted tactic).
    fn pending_envs(&self) -> Vec<&Env>;

    /// The actions of the rows last asked for (`rows × act_dim`).
    fn feed(&mut self, actions: &[f32]) -> Result<(), PlanError>;

    /// `policy`'s actions for the rows last asked for (`obs`), appended to `out`.
    fn answer(
        &self,
        policy: &dyn Controller,
        obs: &[f32],
        out: &mut Vec<f32>,
    ) -> Result<(), PlanError> {
        policy.act_batch(&self.pending_envs(), obs, out)
    }
}

/// Where a stepper's actions come from before any change.
pub enum Base {
    /// The policy: rows to be answered (by [`super::drive()`]'s controller or the engine).
    Policy,
    /// A controller of its own that needs no rows.
    Direct(Box<dyn Controller + Send + Sync>),
}

/// How a rollout's actions are changed after the base chose them.
#[derive(Clone, Debug)]
pub enum Post {
    /// Not at all.
    None,
    /// Plus a fixed offset per step (headings wrapped), zero past the sequence's end:
    /// a search candidate flown again.
    Offsets(Vec<Vec<f32>>),
    /// Plus Gaussian noise of these standard deviations (cycled), seeded: the policy
    /// sampled.
    Noise {
        /// Per action value.
        std: Vec<f32>,
        /// The noise's generator.
        rng: Rng,
    },
}

impl Post {
    fn apply(&mut self, frame: ActionFrame, step: u32, action: &mut [f32]) {
        match self {
            Post::None => {}
            Post::Offsets(offsets) => {
                if let Some(d) = offsets.get(step as usize) {
                    add_offset(frame, action, d);
                }
            }
            Post::Noise { std, rng } => {
                for (x, s) in action.iter_mut().zip(std.iter().cycle()) {
                    *x += s * rng.normal() as f32;
                }
            }
        }
    }
}

/// One rollout that records its plan.
pub struct Recorder {
    env: Env,
    obs: Vec<f32>,
    base: Base,
    post: Post,
    cancel: Cancel,
    events: Vec<crate::sim::Event>,
    tracks: Vec<Vec<[f64; 2]>>,
    decisions: Vec<Decision>,
    actions: Vec<Vec<f32>>,
    plan: Option<Plan>,
    start_step: u32,
}

impl Recorder {
    /// A rollout of `mission` from its start.
    pub fn new(mission: &Mission, base: Base, post: Post, cancel: Cancel) -> Recorder {
        let (env, obs, info) = Env::start(mission);
        Recorder {
            env,
            obs,
            base,
            post,
            cancel,
            events: info.events,
            tracks: mission.situation().uavs.iter().map(|p| vec![*p]).collect(),
            decisions: Vec::new(),
            actions: Vec::new(),
            plan: None,
            start_step: mission.start_step(),
        }
    }

    /// The plan, once done.
    pub fn into_plan(self) -> Option<Plan> {
        self.plan
    }

    fn check(&self) -> Result<(), PlanError> {
        if self.cancel.is_cancelled() {
            return Err(PlanError::Cancelled {
                steps: self.env.state().step,
            });
        }
        Ok(())
    }

    /// One step with `action` (the base's), recorded.
    fn apply(&mut self, mut action: Vec<f32>) -> Result<(), PlanError> {
        let scenario = self.env.scenario();
        let dt = scenario.dt_s;
        let n = scenario.uavs.len();
        self.post
            .apply(scenario.action_frame, self.env.episode_step(), &mut action);
        let alive: Vec<bool> = self.env.state().uavs.iter().map(|u| u.alive).collect();
        let t_start_s = self.env.state().step as f64 * dt;
        let r = self.env.step(&action)?;
        self.actions.push(action);
        let st = self.env.state();
        let commands = (0..n)
            .filter(|&i| alive[i])
            .map(|i| {
                let c = st.uavs[i].last_command;
                UnitCommand {
                    uav: i,
                    heading_compass_deg: c.compass_deg(),
                    heading_math_rad: c.heading_rad,
                    speed_mps: c.speed_mps,
                }
            })
            .collect();
        self.decisions.push(Decision {
            step: r.info.step,
            t_start_s,
            commands,
        });
        for (i, u) in st.uavs.iter().enumerate() {
            if alive[i] {
                self.tracks[i].push([u.pos.x, u.pos.y]);
            }
        }
        self.events.extend(r.info.events);
        if let Some(outcome) = r.info.outcome {
            self.plan = Some(Plan {
                outcome,
                start_step: self.start_step,
                steps: r.info.step,
                dt_s: dt,
                mission_time_s: r.info.step as f64 * dt,
                decisions: std::mem::take(&mut self.decisions),
                actions: std::mem::take(&mut self.actions),
                tracks: std::mem::take(&mut self.tracks),
                events: std::mem::take(&mut self.events),
            });
        }
        self.obs = r.obs;
        Ok(())
    }
}

impl Stepper for Recorder {
    fn next_rows(&mut self, obs: &mut Vec<f32>) -> Result<Need, PlanError> {
        loop {
            if self.plan.is_some() {
                return Ok(Need::Done);
            }
            self.check()?;
            match &self.base {
                Base::Policy => {
                    obs.extend_from_slice(&self.obs);
                    return Ok(Need::Rows(1));
                }
                Base::Direct(c) => {
                    let a = c.act(&self.env, &self.obs)?;
                    self.apply(a)?;
                }
            }
        }
    }

    fn pending_envs(&self) -> Vec<&Env> {
        vec![&self.env]
    }

    fn feed(&mut self, actions: &[f32]) -> Result<(), PlanError> {
        let d = self.env.scenario().act_dim();
        self.apply(actions[..d].to_vec())
    }

    fn answer(
        &self,
        policy: &dyn Controller,
        obs: &[f32],
        out: &mut Vec<f32>,
    ) -> Result<(), PlanError> {
        // One row: the controller's own answer, no batch around it.
        out.extend(policy.act(&self.env, obs)?);
        Ok(())
    }
}

/// Changes rollout `i`'s action for step `step` (from 0) after its base chose it.
pub trait Perturb {
    /// Changes `action` in place.
    fn perturb(&mut self, i: usize, step: u32, action: &mut [f32]);
}

impl<F: FnMut(usize, u32, &mut [f32])> Perturb for F {
    fn perturb(&mut self, i: usize, step: u32, action: &mut [f32]) {
        self(i, step, action)
    }
}

/// No change.
#[derive(Clone, Copy, Debug, Default)]
pub struct Unchanged;

impl Perturb for Unchanged {
    fn perturb(&mut self, _i: usize, _step: u32, _action: &mut [f32]) {}
}

/// Many environments stepped in lockstep, keeping their summaries; finished ones drop
/// out.
pub struct Lockstep<P: Perturb> {
    envs: Vec<Env>,
    /// The live rollouts' observations, in `live` order.
    obs: Vec<f32>,
    /// Indices of the live rollouts, in order.
    live: Vec<usize>,
    summaries: Vec<Summary>,
    base: Base,
    perturb: P,
    cap: u32,
    first_success: bool,
    step: u32,
    finished: bool,
    cancel: Cancel,
}

impl<P: Perturb> Lockstep<P> {
    /// The environments of `starts` (each with its current observation) under
    /// `horizon`.
    pub fn new(
        starts: Vec<(Env, Vec<f32>)>,
        base: Base,
        perturb: P,
        horizon: Horizon,
        cancel: Cancel,
    ) -> Lockstep<P> {
        let n = starts.len();
        let (cap, first_success) = match horizon {
            Horizon::Episode => (u32::MAX, false),
            Horizon::Steps(s) => (s, false),
            Horizon::FirstSuccess(s) => (s, true),
        };
        let summaries = starts
            .iter()
            .map(|(env, _)| Summary {
                outcome: None,
                steps: 0,
                margin_km: margin_km(env.scenario(), env.state()),
                ret: 0.0,
                remaining: 0.0,
            })
            .collect();
        let mut envs = Vec::with_capacity(n);
        let mut obs = Vec::new();
        for (env, o) in starts {
            envs.push(env);
            obs.extend_from_slice(&o);
        }
        Lockstep {
            envs,
            obs,
            live: (0..n).collect(),
            summaries,
            base,
            perturb,
            cap,
            first_success,
            step: 0,
            finished: false,
            cancel,
        }
    }

    /// The summaries and the perturbation, once done.
    pub fn into_parts(self) -> (Vec<Summary>, P) {
        (self.summaries, self.perturb)
    }

    /// Whether it has stopped; on stopping, the rollouts still running get their
    /// remaining-steps bound.
    fn stopped(&mut self) -> bool {
        if self.finished {
            return true;
        }
        if self.live.is_empty() || self.step >= self.cap {
            self.finish();
        }
        self.finished
    }

    fn finish(&mut self) {
        for &i in &self.live {
            self.summaries[i].remaining =
                remaining_steps(self.envs[i].scenario(), self.envs[i].state());
        }
        self.finished = true;
    }

    fn apply(&mut self, actions: &mut [f32]) -> Result<(), PlanError> {
        let act_dim = self.envs.first().map_or(0, |e| e.scenario().act_dim());
        let mut next_live = Vec::with_capacity(self.live.len());
        let mut next_obs = Vec::with_capacity(self.obs.len());
        let mut any_success = false;
        for (row, &i) in self.live.iter().enumerate() {
            let a = &mut actions[row * act_dim..(row + 1) * act_dim];
            self.perturb.perturb(i, self.step, a);
            let r = self.envs[i].step(a)?;
            let s = &mut self.summaries[i];
            // Steps since the rollout's start (a re-plan starts mid-mission), the unit
            // of the lockstep's own cap.
            s.steps = self.envs[i].episode_step();
            s.ret += r.reward;
            s.margin_km = s
                .margin_km
                .min(margin_km(self.envs[i].scenario(), self.envs[i].state()));
            match r.info.outcome {
                Some(o) => {
                    any_success |= o == Outcome::Success;
                    s.outcome = Some(o);
                }
                None => {
                    next_live.push(i);
                    next_obs.extend_from_slice(&r.obs);
                }
            }
        }
        self.step += 1;
        self.live = next_live;
        self.obs = next_obs;
        if any_success && self.first_success {
            self.finish();
        }
        Ok(())
    }
}

impl<P: Perturb> Stepper for Lockstep<P> {
    fn next_rows(&mut self, obs: &mut Vec<f32>) -> Result<Need, PlanError> {
        loop {
            if self.stopped() {
                return Ok(Need::Done);
            }
            if self.cancel.is_cancelled() {
                return Err(PlanError::Cancelled { steps: self.step });
            }
            match &self.base {
                Base::Policy => {
                    obs.extend_from_slice(&self.obs);
                    return Ok(Need::Rows(self.live.len()));
                }
                Base::Direct(c) => {
                    let mut actions = Vec::new();
                    let envs: Vec<&Env> = self.live.iter().map(|&i| &self.envs[i]).collect();
                    c.act_batch(&envs, &self.obs, &mut actions)?;
                    self.apply(&mut actions)?;
                }
            }
        }
    }

    fn pending_envs(&self) -> Vec<&Env> {
        self.live.iter().map(|&i| &self.envs[i]).collect()
    }

    fn feed(&mut self, actions: &[f32]) -> Result<(), PlanError> {
        let mut a = actions.to_vec();
        self.apply(&mut a)
    }
}
