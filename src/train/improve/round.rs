//! One improvement round: fly the deterministic policy on fresh and replayed starts;
//! along the rollouts it fails (or flies slowly), try K candidate actions at a few of
//! its own states — the mean with a heading or speed offset on one UAV, held for 1, 4
//! or 16 steps, then the policy again — in lockstep on the batched engine, the
//! simulator judging; label the best only where it beats the policy's own
//! continuation, weighted by how much.

use super::buffer::{BackwardPlan, ImproveState};
use super::params::ImproveConfig;
use crate::planner::{plan_mission, run_lockstep, Cancel, Horizon, Plan, Summary};
use crate::policy::network::ActorCritic;
use crate::sim::action::add_offset;
use crate::sim::bound::remaining_steps;
use crate::sim::randomise::sample_situation;
use crate::sim::{Env, Mission, Outcome, Situation, State, VecEnv};
use crate::train::exit::label;

/// What one round did.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct ImproveRound {
    /// Fresh starts the policy failed.
    pub failed: usize,
    /// Fresh starts it won slowly.
    pub slow: usize,
    /// Replayed starts still failed.
    pub still_failed: usize,
    /// Rollouts improved.
    pub improved: usize,
    /// States at which a candidate beat the policy.
    pub labelled_states: usize,
    /// Of those, where the policy failed and the candidate succeeded.
    pub fixed: usize,
    /// Plans of the backward curriculum whose resumed state moved back this round.
    pub retreated: usize,
    /// Plans it finished this round (the policy won from the episode's start).
    pub mastered: usize,
}

/// A rollout of the policy worth improving.
struct Target {
    mission: Mission,
    plan: Plan,
}

/// One candidate: an offset on the policy's mean held for `hold` steps.
struct Candidate {
    offset: Vec<f32>,
    hold: u32,
}

/// The candidates of a scenario with `act_dim` outputs: per UAV, each heading offset
/// and each speed offset, each held for each of `cfg.holds` steps.
fn candidates(cfg: &ImproveConfig, act_dim: usize) -> Vec<Candidate> {
    let mut out = Vec::new();
    for &hold in &cfg.holds {
        for u in 0..act_dim / 2 {
            let per = [(0, &cfg.heading_offsets), (1, &cfg.speed_offsets)];
            for (k, offsets) in per {
                for &d in offsets.iter() {
                    let mut offset = vec![0.0; act_dim];
                    offset[2 * u + k] = d;
                    out.push(Candidate { offset, hold });
                }
            }
        }
    }
    out
}

/// Runs one improvement round on `venv`'s scenarios with the exported `net`, adding
/// labels to `ex` and refreshing `venv`'s replayed failures.
pub fn improve_round(
    cfg: &ImproveConfig,
    net: &ActorCritic,
    ex: &mut ImproveState,
    venv: &mut VecEnv,
) -> anyhow::Result<ImproveRound> {
    let mut out = ImproveRound::default();
    let sc = venv.envs()[0].scenario().clone();
    // The replayed failures the policy still fails stay; the rest go.
    let mut failures = Vec::new();
    let mut kept: Vec<Situation> = Vec::new();
    for s in venv.replay().starts.clone() {
        let Ok(mission) = Mission::new(sc.clone(), s.clone()) else {
            continue;
        };
        let plan = plan_mission(&mission, net)?;
        if plan.outcome != Outcome::Success {
            out.still_failed += 1;
            kept.push(s);
            failures.push(Target { mission, plan });
        }
    }
    // Rotate, so that a long list is improved a slice at a time.
    if !failures.is_empty() {
        let k = (ex.rounds as usize * cfg.max_improved.max(1)) % failures.len();
        failures.rotate_left(k);
    }
    let mut slow = Vec::new();
    let mut fresh_failures = Vec::new();
    for k in 0..cfg.starts {
        let sc = venv.envs()[k % venv.len()].scenario().clone();
        let situation = sample_situation(&sc, sc.randomisation, &mut ex.rng);
        let Ok(mission) = Mission::new(sc, situation.clone()) else {
            continue;
        };
        let plan = plan_mission(&mission, net)?;
        if plan.outcome != Outcome::Success {
            out.failed += 1;
            kept.push(situation);
            fresh_failures.push(Target { mission, plan });
        } else if cfg.slow_factor > 0.0 {
            let (env, _, _) = Env::start(&mission);
            let bound = remaining_steps(mission.scenario(), env.state());
            if plan.steps as f64 > cfg.slow_factor * bound {
                out.slow += 1;
                slow.push(Target { mission, plan });
            }
        }
    }
    // Newest failures first in the replay list, which keeps the newest `replay`.
    let n_old = kept.len() - fresh_failures.len();
    kept.rotate_left(n_old);
    kept.truncate(cfg.replay);
    venv.set_replay(kept, cfg.replay_share);
    let fails: Vec<Target> = fresh_failures
        .into_iter()
        .chain(failures)
        .take(cfg.max_improved)
        .collect();
    let n_slow = cfg.max_improved - fails.len() + cfg.max_slow;
    let targets = fails.into_iter().chain(slow.into_iter().take(n_slow));
    let cands = candidates(cfg, net.act_dim);
    let mut fixed = Vec::new();
    for t in targets {
        out.improved += 1;
        improve_rollout(cfg, net, &cands, &t, ex, &mut out, &mut fixed)?;
    }
    if cfg.resume_states > 0 {
        update_resumed(cfg, net, ex, venv, fixed, &mut out)?;
    }
    ex.trim(cfg.buffer);
    ex.rounds += 1;
    ex.improved += out.improved as u64;
    ex.labelled_states += out.labelled_states as u64;
    ex.fixed += out.fixed as u64;
    Ok(out)
}

/// Resumed starts after a round: this round's fixed rollouts (`fixed`) go first, the
/// older plans move back where the policy now wins from them (with a backward
/// curriculum), the newest `resume_states` are kept, and `venv` resumes their current
/// points.
fn update_resumed(
    cfg: &ImproveConfig,
    net: &ActorCritic,
    ex: &mut ImproveState,
    venv: &mut VecEnv,
    mut fixed: Vec<BackwardPlan>,
    out: &mut ImproveRound,
) -> anyhow::Result<()> {
    // A checkpoint from before the curriculum holds its resumed states alone.
    if ex.backward.is_empty() && !ex.resume.is_empty() {
        ex.backward = ex
            .resume
            .iter()
            .map(|s| BackwardPlan {
                points: vec![s.clone()],
                at: 0,
            })
            .collect();
    }
    let mut older = std::mem::take(&mut ex.backward);
    if cfg.backward_step > 0 {
        older = retreat(net, &venv.envs()[0], older, out)?;
        ex.mastered += out.mastered as u64;
    }
    let inserted = fixed.len().min(cfg.resume_states);
    fixed.append(&mut older);
    fixed.truncate(cfg.resume_states);
    ex.backward = fixed;
    ex.resume = ex.backward.iter().map(|p| p.current().clone()).collect();
    if cfg.backward_step > 0 {
        // The curriculum's points further back must be practised too: the turn goes on
        // across rounds (restarted, it reaches only the newest few before the next
        // round, which are the states just fixed).
        venv.continue_resume_states(ex.resume.clone(), cfg.resume_share, inserted);
    } else {
        venv.set_resume_states(ex.resume.clone(), cfg.resume_share);
    }
    Ok(())
}

/// The states of a rollout of `len` steps to try: at most `cfg.states`, spread evenly,
/// at least `cfg.stride` apart, always including the last one before its end.
fn tried_states(cfg: &ImproveConfig, len: usize) -> Vec<usize> {
    if len == 0 {
        return Vec::new();
    }
    let gap = cfg.stride.max(len.div_ceil(cfg.states.max(1)));
    let mut ts: Vec<usize> = (0..len).rev().step_by(gap).collect();
    ts.reverse();
    ts
}

/// The backward curriculum's step: the deterministic policy flies from every plan's
/// current point (in lockstep, from `template`'s scenario); where it wins, the plan's
/// point moves one back towards the episode's start, and a plan won from its first
/// state is dropped.
fn retreat(
    net: &ActorCritic,
    template: &Env,
    plans: Vec<BackwardPlan>,
    out: &mut ImproveRound,
) -> anyhow::Result<Vec<BackwardPlan>> {
    if plans.is_empty() {
        return Ok(plans);
    }
    let mut starts = Vec::with_capacity(plans.len());
    for p in &plans {
        let mut env = template.clone();
        let obs = env.resume(p.current().clone())?;
        starts.push((env, obs));
    }
    let runs = run_lockstep(
        starts,
        net,
        &mut |_, _, _| {},
        Horizon::Episode,
        &Cancel::new(),
    )?;
    let mut kept = Vec::with_capacity(plans.len());
    for (mut p, r) in plans.into_iter().zip(runs) {
        if r.succeeded() {
            if p.at + 1 == p.points.len() {
                out.mastered += 1;
                continue;
            }
            p.at += 1;
            out.retreated += 1;
        }
        kept.push(p);
    }
    Ok(kept)
}

/// The plan to record where a candidate fixed a failure at step `s` of a rollout whose
/// states up to `s` are `trail`: the state at `s`, then every `step` steps back.
fn backward_plan(trail: &[State], s: usize, step: usize) -> BackwardPlan {
    let points = if step == 0 {
        vec![trail[s].clone()]
    } else {
        (0..=s)
            .rev()
            .step_by(step)
            .map(|i| trail[i].clone())
            .collect()
    };
    BackwardPlan { points, at: 0 }
}

/// How far a candidate from `env` is flown, steps: for a slow success, until it would no
/// longer gain `min_gain_steps` on the policy's `base_left` (`None`: nothing to gain);
/// for a failure, to the step cap; either capped by `horizon_factor`.
fn candidate_limit(
    cfg: &ImproveConfig,
    env: &Env,
    base_success: bool,
    base_left: u32,
    max_steps: u32,
) -> Option<u32> {
    let limit = if base_success {
        match base_left.checked_sub(cfg.min_gain_steps) {
            Some(l) if l > 0 => l,
            _ => return None,
        }
    } else {
        max_steps.saturating_sub(env.episode_step()).max(1)
    };
    Some(match cfg.horizon_factor {
        f if f > 0.0 => {
            let b = remaining_steps(env.scenario(), env.state());
            if b.is_finite() {
                limit.min((f * b).ceil() as u32 + 10)
            } else {
                limit
            }
        }
        _ => limit,
    })
}

/// Tries the candidates at the tried states of `t`'s rollout; labels the winners, and
/// records in `fixed` the plans where a candidate turned its failure into a success.
fn improve_rollout(
    cfg: &ImproveConfig,
    net: &ActorCritic,
    cands: &[Candidate],
    t: &Target,
    ex: &mut ImproveState,
    out: &mut ImproveRound,
    fixed: &mut Vec<BackwardPlan>,
) -> anyhow::Result<()> {
    let base_success = t.plan.outcome == Outcome::Success;
    let total = t.plan.actions.len();
    let max_steps = t.mission.scenario().max_steps;
    let (mut env, mut obs, _) = Env::start(&t.mission);
    // The rollout's states so far, kept only when resumed starts need them.
    let keep_trail = cfg.resume_states > 0 && !base_success;
    let mut trail = Vec::new();
    if keep_trail {
        trail.push(env.state().clone());
    }
    let mut at = 0;
    for s in tried_states(cfg, total) {
        while at < s {
            obs = env.step(&t.plan.actions[at])?.obs;
            at += 1;
            if keep_trail {
                trail.push(env.state().clone());
            }
        }
        let base_left = (total - s) as u32;
        let Some(limit) = candidate_limit(cfg, &env, base_success, base_left, max_steps) else {
            continue;
        };
        let starts = vec![(env.clone(), obs.clone()); cands.len()];
        let frame = env.scenario().action_frame;
        let mut perturb = |i: usize, step: u32, a: &mut [f32]| {
            if step < cands[i].hold {
                add_offset(frame, a, &cands[i].offset);
            }
        };
        let runs = run_lockstep(
            starts,
            net,
            &mut perturb,
            Horizon::FirstSuccess(limit),
            &Cancel::new(),
        )?;
        let Some(best) = best_of(&runs) else {
            continue;
        };
        let gain = if base_success {
            let d = base_left.saturating_sub(runs[best].steps);
            if d < cfg.min_gain_steps {
                continue;
            }
            (d as f32 / 10.0).min(1.0)
        } else {
            out.fixed += 1;
            if keep_trail {
                fixed.push(backward_plan(&trail, s, cfg.backward_step));
            }
            1.0
        };
        out.labelled_states += 1;
        label_candidate(cfg, net, &cands[best], &env, &obs, gain, ex)?;
    }
    Ok(())
}

/// The fastest success among `runs` (ties: the larger margin), if any.
fn best_of(runs: &[Summary]) -> Option<usize> {
    runs.iter()
        .enumerate()
        .filter(|(_, r)| r.succeeded())
        .min_by(|(_, a), (_, b)| {
            a.steps
                .cmp(&b.steps)
                .then(b.margin_km.total_cmp(&a.margin_km))
        })
        .map(|(i, _)| i)
}

/// Labels the first steps of candidate `c` flown from `env` (observation `obs`): each
/// state with the action flown there, the policy's mean plus the offset.
fn label_candidate(
    cfg: &ImproveConfig,
    net: &ActorCritic,
    c: &Candidate,
    env: &Env,
    obs: &[f32],
    weight: f32,
    ex: &mut ImproveState,
) -> anyhow::Result<()> {
    let frame = env.scenario().action_frame;
    let mut env = env.clone();
    let mut obs = obs.to_vec();
    for _ in 0..(c.hold as usize).min(cfg.label_steps) {
        let rows = obs.len() / net.obs_dim;
        let mut a = if rows == 1 {
            net.forward_one(&obs).0
        } else {
            net.forward(&obs).action
        };
        add_offset(frame, &mut a, &c.offset);
        let labelled: Vec<f32> = a
            .iter()
            .enumerate()
            .map(|(j, &v)| label(frame, j, v))
            .collect();
        ex.push(&obs, &labelled, weight, rows);
        let r = env.step(&a)?;
        if r.terminated || r.truncated {
            break;
        }
        obs = r.obs;
    }
    Ok(())
}
