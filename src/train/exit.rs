//! Search-guided training (beyond the paper): expert iteration (Anthony et al., 2017,
//! "Thinking fast and slow"; AlphaZero's policy target). The plan-time search of
//! [`crate::planner::search`] is the teacher, the scripted tactic is not used.
//!
//! Every `every` rounds the trainer draws `starts` situations from its environments'
//! own randomisations (a seed stream of its own) and flies the current policy mean on
//! each through the exact simulator. Where it does not succeed, the search — with the
//! current policy as its prior and the simulator as judge — looks for a plan that does;
//! every step of a found plan is replayed to label its observation with the action the
//! search flew. The labels go into a bounded buffer (oldest out), and after every PPO
//! round `minibatches` supervised steps regress the policy mean onto them (the periodic
//! heading loss of [`super::bc`], squared on speeds) with an Adam of their own. PPO
//! keeps learning from its own experience alongside (unless `rl = false`: then the
//! search is only distilled). The buffer holds successes only: the search's plans from
//! the starts the policy failed, with `rewind` the policy's failed plans corrected a few
//! steps before their failure, and with `anchor` the policy's own wins.
//!
//! Off unless `exit.every > 0`. Deterministic, like the rest of the trainer.

use serde::{Deserialize, Serialize};

use super::bc::imitation_loss;
use super::grad::forward;
use super::learner::Learner;
use super::optim::{supervised_step, Adam};
use crate::planner::search::{plan_with_search, Prior, SearchMode, SearchOptions};
use crate::planner::{plan_mission, Cancel};
use crate::rng::Rng;
use crate::sim::bound::remaining_steps;
use crate::sim::randomise::sample_situation;
use crate::sim::situation::Underway;
use crate::sim::{ActionFrame, Env, Mission, Outcome};

/// What search-guided training keeps between rounds (saved in checkpoints).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ExitState {
    /// Labelled observations, row by row.
    pub obs: Vec<f32>,
    /// The search's actions for them.
    pub actions: Vec<f32>,
    /// The supervised steps' optimiser.
    pub adam: Adam,
    /// Where starts and search seeds come from.
    pub rng: Rng,
    /// Starts the policy did not win (or won slowly), over the run.
    pub searched: u64,
    /// Of those, the ones the search solved.
    pub solved: u64,
    /// Starts drawn over the run.
    pub drawn: u64,
    /// Wins of the policy kept as labels over the run (with `anchor`).
    #[serde(default)]
    pub anchored: u64,
    /// Of the solved, those solved from a rewind point over the run (with `rewind`).
    #[serde(default)]
    pub rewound: u64,
}

/// What one search round did.
#[derive(Clone, Copy, Debug, Default)]
pub struct ExitRound {
    /// Starts drawn.
    pub drawn: usize,
    /// Starts searched (failed or slow).
    pub searched: usize,
    /// Wins of the policy kept as labels (with `anchor`).
    pub anchored: usize,
    /// Of the solved, those solved from a rewind point (with `rewind`).
    pub rewound: usize,
    /// Searches that found a success.
    pub solved: usize,
}

impl ExitState {
    /// An empty buffer for `net`, its stream drawn from the run's `seed`.
    pub fn new(net: &crate::policy::network::ActorCritic, seed: u64) -> ExitState {
        ExitState {
            obs: Vec::new(),
            actions: Vec::new(),
            adam: Adam::new(&net.param_slices()),
            rng: Rng::derive(seed, 5),
            searched: 0,
            solved: 0,
            drawn: 0,
            anchored: 0,
            rewound: 0,
        }
    }

    /// Labelled transitions held.
    pub fn len(&self, obs_dim: usize) -> usize {
        self.obs.len() / obs_dim.max(1)
    }
}

/// Draws starts, searches where the policy fails, and adds the found plans' labels.
///
/// Long because it is one loop over the drawn starts, each going through the same
/// steps (the policy's rollout, the rewound and the full search, the labels).
pub fn search_round(
    st: &mut Learner<'_>,
    exit: &mut Option<ExitState>,
    venv: &crate::sim::VecEnv,
) -> anyhow::Result<ExitRound> {
    let cfg = st.cfg.exit.clone();
    let net = st.export_net();
    let log_std = net.log_std.clone();
    let mut ex = exit
        .take()
        .unwrap_or_else(|| ExitState::new(st.net, st.cfg.seed));
    let mut out = ExitRound::default();
    let envs = venv.envs();
    for k in 0..cfg.starts {
        let sc = envs[k % envs.len()].scenario().clone();
        let situation = sample_situation(&sc, sc.randomisation, &mut ex.rng);
        let search_seed = ex.rng.next_u64();
        let Ok(mission) = Mission::new(sc, situation) else {
            continue;
        };
        out.drawn += 1;
        let plan = plan_mission(&mission, &net)?;
        let slow = cfg.slow_factor > 0.0
            && plan.outcome == Outcome::Success
            && plan.steps as f64
                > cfg.slow_factor * {
                    let (env, _, _) = Env::start(&mission);
                    remaining_steps(mission.scenario(), env.state())
                };
        if plan.outcome == Outcome::Success && !slow {
            if cfg.anchor {
                out.anchored += 1;
                add_labels(&mut ex, &mission, &plan.actions);
            }
            continue;
        }
        out.searched += 1;
        let opts = SearchOptions {
            mode: if cfg.best || slow {
                SearchMode::Best
            } else {
                SearchMode::Auto
            },
            candidates: cfg.candidates,
            iterations: cfg.iterations,
            seed: search_seed,
            temperature: cfg.temperature,
            prior: Prior::Policy,
            step_budget: None,
            robust: None,
        };
        if !slow {
            if let Some(actions) = rewound_fix(&mission, &plan.actions, &cfg.rewind, &net, &opts)? {
                out.solved += 1;
                out.rewound += 1;
                add_labels(&mut ex, &mission, &actions);
                continue;
            }
        }
        let searched = plan_with_search(&mission, &net, Some(&log_std), &opts, &Cancel::new())?;
        let found = searched.plan;
        if found.outcome != Outcome::Success || (slow && found.steps >= plan.steps) {
            continue;
        }
        out.solved += 1;
        add_labels(&mut ex, &mission, &found.actions);
    }
    let d = st.net.obs_dim;
    let a_dim = st.net.act_dim;
    let excess = ex.len(d).saturating_sub(cfg.buffer);
    if excess > 0 {
        ex.obs.drain(..excess * d);
        ex.actions.drain(..excess * a_dim);
    }
    ex.drawn += out.drawn as u64;
    ex.searched += out.searched as u64;
    ex.solved += out.solved as u64;
    ex.anchored += out.anchored as u64;
    ex.rewound += out.rewound as u64;
    *exit = Some(ex);
    Ok(out)
}

/// The first success the search finds from the policy's failed plan `actions` rewound
/// `rewind[i]` steps, as the whole plan from the start (the policy's steps, then the
/// search's); `None` when no rewind point is solved (or none is a valid mission state).
fn rewound_fix(
    mission: &Mission,
    actions: &[Vec<f32>],
    rewind: &[usize],
    net: &crate::policy::ActorCritic,
    opts: &SearchOptions,
) -> anyhow::Result<Option<Vec<Vec<f32>>>> {
    for &k in rewind {
        let Some(keep) = actions.len().checked_sub(k).filter(|&n| n > 0 && k > 0) else {
            continue;
        };
        let (mut env, _, _) = Env::start(mission);
        if actions[..keep].iter().any(|a| env.step(a).is_err()) {
            continue;
        }
        let now = Underway::of_state(env.state());
        let Ok(tail) = Mission::resume(mission.scenario().clone(), &now) else {
            continue;
        };
        let found = plan_with_search(&tail, net, Some(&net.log_std), opts, &Cancel::new())?.plan;
        if found.outcome == Outcome::Success {
            return Ok(Some([&actions[..keep], &found.actions[..]].concat()));
        }
    }
    Ok(None)
}

/// Replays `actions` on `mission` to label each observation with the action flown.
fn add_labels(ex: &mut ExitState, mission: &Mission, actions: &[Vec<f32>]) {
    let frame = mission.scenario().action_frame;
    let (mut env, mut obs, _) = Env::start(mission);
    for a in actions {
        // A plan's actions fit its scenario and a resumed tail flies as it did (the
        // re-planning invariant); a step refused all the same ends the labels there.
        let Ok(r) = env.step(a) else { break };
        ex.obs.extend_from_slice(&obs);
        ex.actions
            .extend(a.iter().enumerate().map(|(j, &v)| label(frame, j, v)));
        obs = r.obs;
    }
}

/// A flown action as a label in the network's output range: headings (even
/// components, where they are angles) wrapped into [−1, 1), speeds and turns clamped
/// (the environment clamps them).
pub fn label(frame: ActionFrame, j: usize, v: f32) -> f32 {
    if frame.heading_is_angle() && j.is_multiple_of(2) {
        (v + 1.0).rem_euclid(2.0) - 1.0
    } else {
        v.clamp(-1.0, 1.0)
    }
}

/// `exit.minibatches` supervised steps of the policy mean on random minibatches of the
/// buffer (the value head is left to the RL update). Returns the mean policy loss, if
/// any step ran.
pub fn fit(st: &mut Learner<'_>, exit: &mut Option<ExitState>) -> Option<f64> {
    let cfg = st.cfg.clone();
    let mut ex = exit.take()?;
    let (d, a_dim) = (st.net.obs_dim, st.net.act_dim);
    let n = ex.len(d);
    if n == 0 || cfg.exit.minibatches == 0 {
        *exit = Some(ex);
        return None;
    }
    let m = cfg.minibatch_size.clamp(1, n);
    let mut total = 0.0;
    for _ in 0..cfg.exit.minibatches {
        let rows: Vec<usize> = (0..m)
            .map(|_| (ex.rng.next_u64() % n as u64) as usize)
            .collect();
        let mb: Vec<f32> = rows
            .iter()
            .flat_map(|&i| ex.obs[i * d..(i + 1) * d].iter().copied())
            .collect();
        let tape = forward(st.net, &mb);
        let mut dmu = vec![0.0f32; m * a_dim];
        let mut loss = 0.0;
        for (b, &i) in rows.iter().enumerate() {
            let r = b * a_dim..(b + 1) * a_dim;
            loss += imitation_loss(
                cfg.action_frame,
                &tape.mu[r.clone()],
                &ex.actions[i * a_dim..(i + 1) * a_dim],
                m,
                &mut dmu[r],
            );
        }
        supervised_step(
            st.net,
            &mut ex.adam,
            &tape,
            &dmu,
            &vec![0.0; m],
            cfg.max_grad_norm,
            cfg.exit.lr,
        );
        total += loss;
    }
    *exit = Some(ex);
    Some(total / cfg.exit.minibatches as f64)
}
