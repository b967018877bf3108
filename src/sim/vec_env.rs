//! A vectorised environment: many independent episodes stepped together, with
//! Gymnasium's auto-reset, for the trainers and for batched evaluation.

use serde::{Deserialize, Serialize};

use super::engine::{Env, EnvError};
use super::events::Outcome;
use super::reward::RewardKind;
use super::scenario::{Scenario, UavRole};
use super::situation::Situation;
use super::state::State;
use crate::rng::Rng;

/// Rules a trainer may add to its environments' episodes; none changes the engine, and
/// planning never uses them. Off by default: the paper's episodes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainingRules {
    /// A failure pays exactly −1. Under the `shaped` reward the failing step also pays
    /// the shaping difference, and a shot-down fighter leaves the potential (its
    /// distance term vanishes, and a dead fighter counts as staged): about −0.86.
    pub exact_failure: bool,
    /// End an episode, as a failure paying −1, once the mission can no longer be won
    /// (see [`unwinnable`]) instead of flying on to the step cap.
    pub stop_unwinnable: bool,
    /// An extra cost paid every step (0: none). The `shaped` reward's own step cost is
    /// 0.001, and its shaping pays the same whatever the speed, so a mission 12 steps
    /// longer than it need be costs a learner only about 6 % of its success reward
    /// (γ = 0.995): too weak a pull toward the shortest mission.
    pub step_cost: f64,
    /// Potential-based shaping as Ng et al. (1999) define it, for the `shaped`
    /// reward: the shaping term becomes γΦ(s') − Φ(s) with Φ = 0 at every terminal
    /// state (γ from [`VecEnv::with_gamma`]), so a failure costs −1 − Φ(s) whenever it
    /// comes and the discounted return differs from the unshaped one by −Φ(s₀) alone.
    /// Off: the engine's undiscounted Φ(s') − Φ(s), which keeps the potential earned
    /// before a terminal step.
    pub potential_shaping: bool,
    /// Training's mixture of package sizes in one run of fixed rows: the chance that a
    /// random start leaves each optional unit and SAM out ([`Env::set_package_mixture`]).
    pub package_mixture: f64,
}

/// Failed starts a trainer replays: a share of the episodes that auto-reset start from
/// them, in turn, instead of a fresh draw (Jiang et al. 2021's prioritised level
/// replay, with failure as the priority). Empty by default.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Replay {
    /// The starts, replayed in turn.
    pub starts: Vec<Situation>,
    /// Share of resets taken from them.
    pub share: f64,
    /// The share accumulated so far (a reset replays when it reaches 1): the choice
    /// is deterministic, without a random stream of its own.
    acc: f64,
    /// The next start to replay.
    next: usize,
    /// Mid-episode states resumed at another share of the resets (before the starts
    /// get theirs), in turn: points on successful plans where the policy went wrong,
    /// so an episode practises from there on (Salimans & Chen 2018's starts along a
    /// demonstration). Empty by default.
    #[serde(default)]
    pub states: Vec<State>,
    /// Share of resets resumed from `states`.
    #[serde(default)]
    pub state_share: f64,
    /// As `acc`, for `states`.
    #[serde(default)]
    state_acc: f64,
    /// The next state to resume.
    #[serde(default)]
    state_next: usize,
}

/// Whether no sequence of actions can still win from `state`: some live SAM is ready
/// to fire, no expendable UAV is left to draw its shot, and every live fighter's attack
/// range is no longer than the shortest range that SAM can be brought down to (its
/// jammed range while a jammer lives). A fighter entering its attack range would then enter
/// the SAM's range in the same step, and the SAM fires first (rule 3 before rule 4).
/// Checked at the end of a step: a SAM whose reload has just ended is ready.
pub fn unwinnable(scenario: &Scenario, state: &State) -> bool {
    let live = |role: UavRole| state.live_units(scenario, role).next().is_some();
    if live(UavRole::Decoy) {
        return false;
    }
    let jammer = live(UavRole::Jammer);
    state.sams.iter().zip(&scenario.sams).any(|(s, spec)| {
        let reach = if jammer {
            spec.jammed_range_km
        } else {
            spec.range_km
        };
        s.alive
            && s.cooldown == 0
            && state
                .live_units(scenario, UavRole::Fighter)
                .all(|(_, us)| us.range_km <= reach)
    })
}

impl Replay {
    /// Starts `env`'s next episode: a replayed start when the share is due, else a
    /// fresh draw. Returns its first observation.
    fn reset(&mut self, env: &mut Env) -> Vec<f32> {
        if !self.states.is_empty() && self.state_share > 0.0 {
            self.state_acc += self.state_share;
            if self.state_acc >= 1.0 {
                self.state_acc -= 1.0;
                let k = self.state_next % self.states.len();
                self.state_next = k + 1;
                if let Ok(obs) = env.resume(self.states[k].clone()) {
                    return obs;
                }
            }
        }
        if !self.starts.is_empty() && self.share > 0.0 {
            self.acc += self.share;
            if self.acc >= 1.0 {
                self.acc -= 1.0;
                let k = self.next % self.starts.len();
                self.next = k + 1;
                if let Ok((obs, _)) = env.reset_to(&self.starts[k]) {
                    return obs;
                }
            }
        }
        env.reset(None).0
    }
}

/// The end of one episode inside a [`VecEnv`].
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeEnd {
    /// Which environment.
    pub env: usize,
    /// Undiscounted return.
    pub ret: f64,
    /// Steps taken.
    pub length: u32,
    /// How it ended (an episode cut short by [`TrainingRules::stop_unwinnable`] is
    /// recorded as `truncated`, with `cut_short` set).
    pub outcome: Outcome,
    /// Cut short as unwinnable.
    pub cut_short: bool,
}

/// The result of stepping every environment once.
#[derive(Clone, Debug, Default)]
pub struct VecStep {
    /// Observations after the step, `n × obs_dim`; for an ended episode, the first
    /// observation of the next one (auto-reset).
    pub obs: Vec<f32>,
    /// Rewards, one per environment.
    pub rewards: Vec<f32>,
    /// Terminal transitions (do not bootstrap).
    pub terminated: Vec<bool>,
    /// Truncated transitions (bootstrap from `final_obs`).
    pub truncated: Vec<bool>,
    /// For each truncated environment, the last observation of the ended episode.
    pub final_obs: Vec<Option<Vec<f32>>>,
    /// Episodes that ended on this step.
    pub ended: Vec<EpisodeEnd>,
}

/// `n` environments of one scenario.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct VecEnv {
    envs: Vec<Env>,
    returns: Vec<f64>,
    obs_dim: usize,
    act_dim: usize,
    #[serde(default)]
    rules: TrainingRules,
    /// The discount of [`TrainingRules::potential_shaping`].
    #[serde(default = "one")]
    gamma: f64,
    /// Failed starts replayed at resets.
    #[serde(default)]
    replay: Replay,
}

fn one() -> f64 {
    1.0
}

impl VecEnv {
    /// `n` environments of `scenario`.
    pub fn new(scenario: &Scenario, n: usize) -> Result<VecEnv, EnvError> {
        VecEnv::from_scenarios(&vec![scenario.clone(); n])
    }

    /// One environment per scenario (e.g. half `local`, half `wide` randomisation);
    /// all must share observation and action sizes.
    pub fn from_scenarios(scenarios: &[Scenario]) -> Result<VecEnv, EnvError> {
        let first = scenarios
            .first()
            .ok_or_else(|| EnvError::Scenario(vec!["no environments".into()]))?;
        let (obs_dim, act_dim) = (first.obs_dim(), first.act_dim());
        let mut envs = Vec::with_capacity(scenarios.len());
        for sc in scenarios {
            if sc.obs_dim() != obs_dim || sc.act_dim() != act_dim {
                return Err(EnvError::Scenario(vec![
                    "environments differ in observation or action size".into(),
                ]));
            }
            envs.push(Env::new(sc.clone())?);
        }
        Ok(VecEnv {
            returns: vec![0.0; envs.len()],
            envs,
            obs_dim,
            act_dim,
            rules: TrainingRules::default(),
            gamma: 1.0,
            replay: Replay::default(),
        })
    }

    /// The same environments under training `rules`.
    pub fn with_rules(mut self, rules: TrainingRules) -> VecEnv {
        for env in &mut self.envs {
            env.set_package_mixture(rules.package_mixture);
        }
        self.rules = rules;
        self
    }

    /// The same environments with `gamma` as the discount of potential-based shaping.
    pub fn with_gamma(mut self, gamma: f64) -> VecEnv {
        self.gamma = gamma;
        self
    }

    /// The failed starts replayed at resets.
    pub fn replay(&self) -> &Replay {
        &self.replay
    }

    /// Replays `starts` at a `share` of the resets from now on (the turn restarts).
    pub fn set_replay(&mut self, starts: Vec<Situation>, share: f64) {
        self.replay.starts = starts;
        self.replay.share = share;
        self.replay.next = 0;
    }

    /// Resumes `states` (mid-episode) at a `share` of the resets from now on (the turn
    /// restarts); they take their share before the replayed starts.
    pub fn set_resume_states(&mut self, states: Vec<State>, share: f64) {
        self.replay.states = states;
        self.replay.state_share = share;
        self.replay.state_next = 0;
    }

    /// As [`VecEnv::set_resume_states`], but the turn goes on from the state it had
    /// reached: `inserted` new states were put before the old ones (newest first), so
    /// its position moves with them. Over many calls every state gets its turn, where a
    /// restarted turn only ever reaches the first few.
    pub fn continue_resume_states(&mut self, states: Vec<State>, share: f64, inserted: usize) {
        let next = self.replay.state_next + inserted;
        self.replay.state_next = if states.is_empty() {
            0
        } else {
            next % states.len()
        };
        self.replay.states = states;
        self.replay.state_share = share;
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there are no environments.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Observation length of one environment.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action length of one environment.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// The environments (e.g. to read their states).
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// Resets environment `i` with a seed derived from `(seed, i)`; returns all
    /// observations.
    pub fn reset(&mut self, seed: u64) -> Vec<f32> {
        let mut obs = Vec::with_capacity(self.envs.len() * self.obs_dim);
        for (i, env) in self.envs.iter_mut().enumerate() {
            let s = Rng::derive(seed, i as u64).next_u64();
            obs.extend(env.reset(Some(s)).0);
            self.returns[i] = 0.0;
        }
        obs
    }

    /// Steps every environment; `actions` is `n × act_dim`.
    pub fn step(&mut self, actions: &[f32]) -> Result<VecStep, EnvError> {
        if actions.len() != self.envs.len() * self.act_dim {
            return Err(EnvError::ActionLength {
                expected: self.envs.len() * self.act_dim,
                got: actions.len(),
            });
        }
        let n = self.envs.len();
        let mut out = VecStep {
            obs: Vec::with_capacity(n * self.obs_dim),
            rewards: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            final_obs: vec![None; n],
            ended: Vec::new(),
        };
        for (i, env) in self.envs.iter_mut().enumerate() {
            let shaping =
                self.rules.potential_shaping && env.scenario().reward == RewardKind::Shaped;
            let phi_old = if shaping { env.potential_now() } else { 0.0 };
            let mut r = env.step(&actions[i * self.act_dim..(i + 1) * self.act_dim])?;
            let mut cut_short = false;
            // Failure's price: −1, less the potential held before it under
            // potential-based shaping (Φ is 0 at the terminal state).
            let fail = -1.0 - phi_old;
            if shaping {
                let phi_new = env.potential_now();
                // The engine paid Φ(s') − Φ(s); this pays γΦ(s') − Φ(s), or −Φ(s) at the end.
                r.reward -= phi_new * if r.terminated { 1.0 } else { 1.0 - self.gamma };
            }
            r.reward -= self.rules.step_cost;
            if self.rules.exact_failure && matches!(r.info.outcome, Some(Outcome::Failure { .. })) {
                r.reward = fail;
            }
            if self.rules.stop_unwinnable
                && r.info.outcome.is_none()
                && unwinnable(env.scenario(), env.state())
            {
                cut_short = true;
                r.reward = fail;
                r.terminated = true;
                r.info.outcome = Some(Outcome::Truncated);
            }
            self.returns[i] += r.reward;
            out.rewards.push(r.reward as f32);
            out.terminated.push(r.terminated);
            out.truncated.push(r.truncated);
            if let Some(outcome) = r.info.outcome {
                out.ended.push(EpisodeEnd {
                    env: i,
                    ret: self.returns[i],
                    length: r.info.step,
                    outcome,
                    cut_short,
                });
                self.returns[i] = 0.0;
                if r.truncated {
                    out.final_obs[i] = Some(r.obs);
                }
                out.obs.extend(self.replay.reset(env));
            } else {
                out.obs.extend(r.obs);
            }
        }
        Ok(out)
    }
}
