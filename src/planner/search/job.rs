//! A planning job as a state machine ([`SearchJob`]): the deterministic (or sampled)
//! rollout, the searches the mode asks for, the winner flown again, the robustness
//! estimate. [`plan_with_search`] drives one with a single controller; the service's
//! engine drives many, batched.

use std::time::Instant;

use super::cem::{Distribution, Rank, Sampler, DEFAULT_POLICY_STD, NO_PRIOR_STD};
use super::options::{
    Actions, CandidateId, JobExtras, Prior, SearchMode, SearchOptions, SearchReport, Searched,
};
use crate::planner::robust::{estimate_of, open_loop_samples, sample_starts, Estimate, Robustness};
use crate::planner::step::{Base, Lockstep, Need, Post, Recorder, Stepper, Unchanged};
use crate::planner::{drive, Cancel, Controller, Horizon, Plan, PlanError, Replay, Summary, Zero};
use crate::rng::Rng;
use crate::sim::{Env, Mission};

/// Plans `mission` with `controller` under `opts` (see the module docs). `log_std` is
/// the policy's action noise (per action value; cycled if shorter). The same job the
/// service's engine runs, driven here by `controller` alone.
pub fn plan_with_search(
    mission: &Mission,
    controller: &dyn Controller,
    log_std: Option<&[f32]>,
    opts: &SearchOptions,
    cancel: &Cancel,
) -> Result<Searched, PlanError> {
    let mut job = SearchJob::new(
        mission.clone(),
        log_std.map(<[f32]>::to_vec),
        Actions::Mean(opts.clone()),
        JobExtras::default(),
        cancel.clone(),
    );
    drive(&mut job, controller)?;
    Ok(job.into_result().expect("a driven job is done").0)
}

/// How a phase's candidates get the actions their offsets are added to.
#[derive(Clone, Debug)]
enum BaseKind {
    /// The policy (rows to answer): closed loop.
    Policy,
    /// A recorded plan: open loop.
    Replay(Vec<Vec<f32>>),
    /// Zeros: no prior.
    Zero,
}

impl BaseKind {
    fn base(&self) -> Base {
        match self {
            BaseKind::Policy => Base::Policy,
            BaseKind::Replay(a) => Base::Direct(Box::new(Replay(a.clone()))),
            BaseKind::Zero => Base::Direct(Box::new(Zero)),
        }
    }
}

/// One cross-entropy search (phase 1: to a success; phase 2: shorter).
struct Cem {
    phase2: bool,
    opts: SearchOptions,
    kind: BaseKind,
    dist: Option<Distribution>,
    best: Option<(Rank, Summary, CandidateId, Vec<Vec<f32>>)>,
    it: usize,
    /// Iterations run before this search (winner ids count from the first).
    before: usize,
}

/// Where an iteration is.
enum IterStage {
    /// Its candidates flying in lockstep.
    Candidates(Box<Lockstep<Sampler>>),
    /// Successful candidates flown again and sampled under uncertainty, to rank them
    /// (`best` with `robust`).
    Ranking(Box<Ranking>),
}

struct Ranking {
    summaries: Vec<Summary>,
    sampler: Sampler,
    queue: Vec<usize>,
    probs: Vec<Option<f64>>,
    eval: Option<RankEval>,
}

enum RankEval {
    Fly(Box<Recorder>, usize),
    Sample(Box<Lockstep<Unchanged>>, usize),
}

/// What to do with a winner once flown.
enum AfterFly {
    Phase1(CandidateId),
    Phase2(CandidateId),
}

enum Stage {
    Det(Recorder),
    Iter(Box<Cem>, IterStage),
    Fly(Recorder, AfterFly),
    RobustOpen(Lockstep<Unchanged>),
    RobustClosed(Lockstep<Unchanged>, Estimate),
    Done,
}

/// A planning job as a state machine: the deterministic (or sampled) rollout, the
/// searches the mode asks for, the winner flown again, and the robustness estimate;
/// every rollout's rows go out through [`Stepper::next_rows`], so one driver or the
/// service's engine answers them, batched with other jobs'.
pub struct SearchJob {
    mission: Mission,
    log_std: Option<Vec<f32>>,
    opts: SearchOptions,
    extras: JobExtras,
    cancel: Cancel,
    report: Option<SearchReport>,
    t0: Option<Instant>,
    incumbent: Option<Plan>,
    robustness: Option<Robustness>,
    stage: Stage,
}

impl SearchJob {
    /// A job planning `mission` (see [`plan_with_search`]).
    pub fn new(
        mission: Mission,
        log_std: Option<Vec<f32>>,
        actions: Actions,
        extras: JobExtras,
        cancel: Cancel,
    ) -> SearchJob {
        let (opts, base, post) = match actions {
            // A sampled plan is one rollout: nothing to search.
            Actions::Sampled { std, seed } => (
                SearchOptions {
                    mode: SearchMode::None,
                    ..SearchOptions::default()
                },
                Base::Policy,
                Post::Noise {
                    std,
                    rng: Rng::seed_from_u64(seed),
                },
            ),
            // Without a prior the policy takes no part at all: the "deterministic
            // rollout" is the zero action's.
            Actions::Mean(o) if o.prior == Prior::None => {
                (o, Base::Direct(Box::new(Zero)), Post::None)
            }
            Actions::Mean(o) => (o, Base::Policy, Post::None),
        };
        let det = Recorder::new(&mission, base, post, cancel.clone());
        SearchJob {
            mission,
            log_std,
            opts,
            extras,
            cancel,
            report: None,
            t0: None,
            incumbent: None,
            robustness: None,
            stage: Stage::Det(det),
        }
    }

    /// The plan, what the search did and the robustness estimate, once done.
    pub fn into_result(self) -> Option<(Searched, Option<Robustness>)> {
        match (self.stage, self.incumbent, self.report) {
            (Stage::Done, Some(plan), Some(report)) => {
                Some((Searched { plan, report }, self.robustness))
            }
            _ => None,
        }
    }

    fn report(&mut self) -> &mut SearchReport {
        self.report
            .as_mut()
            .expect("the deterministic rollout has run")
    }

    /// The stage after the deterministic rollout `det`.
    fn after_det(&mut self, det: Plan) -> Stage {
        let opts = &self.opts;
        self.report = Some(SearchReport::skipped(opts.mode, &det));
        let skip = match opts.mode {
            SearchMode::None => true,
            SearchMode::Auto => det.outcome.is_success(),
            SearchMode::Best => false,
        };
        let success = det.outcome.is_success();
        let det_actions = det.actions.clone();
        self.incumbent = Some(det);
        if skip {
            return self.finalize();
        }
        self.t0 = Some(Instant::now());
        self.report().searched = true;
        let mut phase1 = self.opts.clone();
        if self.opts.prior == Prior::None {
            // The search-only baseline: every iteration from the broad distribution.
        } else if success {
            return self.after_phase1();
        } else if self.opts.mode == SearchMode::Best {
            phase1.mode = SearchMode::Auto;
        }
        let kind = match self.opts.prior {
            Prior::Policy => BaseKind::Policy,
            Prior::Plan => BaseKind::Replay(det_actions),
            Prior::None => BaseKind::Zero,
        };
        self.start_cem(false, phase1, kind)
    }

    /// Phase 2 (`best`, once there is a success): open-loop candidates around the best
    /// plan so far, for a shorter mission; else the end of the search.
    fn after_phase1(&mut self) -> Stage {
        let plan = self.incumbent.as_ref().expect("a plan");
        if self.opts.mode == SearchMode::Best
            && plan.outcome.is_success()
            && self.opts.prior != Prior::None
        {
            let mut phase2 = self.opts.clone();
            phase2.prior = Prior::Plan;
            let kind = BaseKind::Replay(plan.actions.clone());
            return self.start_cem(true, phase2, kind);
        }
        self.finalize()
    }

    fn start_cem(&mut self, phase2: bool, opts: SearchOptions, kind: BaseKind) -> Stage {
        let sc = self.mission.scenario();
        let act_dim = sc.act_dim();
        let std0: Vec<f32> = match opts.prior {
            Prior::Policy | Prior::Plan => (0..act_dim)
                .map(|j| {
                    let s = self
                        .log_std
                        .as_deref()
                        .filter(|l| !l.is_empty())
                        .map_or(DEFAULT_POLICY_STD, |l| l[j % l.len()].exp());
                    s * opts.temperature
                })
                .collect(),
            Prior::None => vec![NO_PRIOR_STD; act_dim],
        };
        let cem = Cem {
            phase2,
            dist: Some(Distribution::new(sc.max_steps as usize, std0)),
            opts,
            kind,
            best: None,
            it: 0,
            before: self.report().iterations,
        };
        self.next_iteration(Box::new(cem))
    }

    /// The next iteration's candidates, or the winner once the search is over.
    fn next_iteration(&mut self, mut cem: Box<Cem>) -> Stage {
        let t0 = self.t0.expect("searching");
        let over = cem.it >= cem.opts.iterations.max(1)
            || (cem.opts.mode == SearchMode::Auto
                && cem.best.as_ref().is_some_and(|b| b.1.succeeded()));
        if !over && cem.opts.time_limit.is_some_and(|l| t0.elapsed() >= l) {
            self.report().cut_short = true;
        } else if !over {
            let sc = self.mission.scenario();
            let k = cem.opts.candidates.max(1);
            let bound = cem
                .best
                .as_ref()
                .filter(|b| b.1.succeeded())
                .map_or(sc.max_steps, |b| b.1.steps);
            let sampler = Sampler {
                dist: cem.dist.take().expect("a distribution"),
                rngs: (0..k)
                    .map(|i| Rng::derive(cem.opts.seed, (cem.it * k + i) as u64))
                    .collect(),
                noise: vec![vec![0.0; sc.act_dim()]; k],
                offsets: vec![Vec::new(); k],
                keep_first: cem.it == 0 && cem.opts.prior != Prior::None,
                frame: sc.action_frame,
            };
            let starts = (0..k)
                .map(|_| {
                    let (env, obs, _) = Env::start(&self.mission);
                    (env, obs)
                })
                .collect();
            let run = Lockstep::new(
                starts,
                cem.kind.base(),
                sampler,
                Horizon::FirstSuccess(bound),
                self.cancel.clone(),
            );
            return Stage::Iter(cem, IterStage::Candidates(Box::new(run)));
        }
        // The search is over: fly the winner, unless the prior itself stayed best.
        let winner = cem.best.take().and_then(|(_, _, id, offsets)| {
            let is_prior = cem.opts.prior != Prior::None && id.iteration == 0 && id.candidate == 0;
            (!is_prior).then_some((id, offsets))
        });
        match winner {
            Some((id, offsets)) => {
                let id = CandidateId {
                    iteration: cem.before + id.iteration,
                    candidate: id.candidate,
                };
                let rollout = Recorder::new(
                    &self.mission,
                    cem.kind.base(),
                    Post::Offsets(offsets),
                    self.cancel.clone(),
                );
                let after = if cem.phase2 {
                    AfterFly::Phase2(id)
                } else {
                    AfterFly::Phase1(id)
                };
                Stage::Fly(rollout, after)
            }
            None if cem.phase2 => self.finalize(),
            None => self.after_phase1(),
        }
    }

    /// The iteration's candidates are in (and ranked under uncertainty if asked): keep
    /// the best, refit the distribution, go on.
    fn finish_iteration(
        &mut self,
        mut cem: Box<Cem>,
        summaries: Vec<Summary>,
        sampler: Sampler,
        probs: Vec<Option<f64>>,
    ) -> Stage {
        let k = summaries.len();
        let report = self.report();
        report.iterations += 1;
        report.candidates += k;
        report.succeeded += summaries.iter().filter(|s| s.succeeded()).count();
        let ranks: Vec<Rank> = (0..k).map(|i| Rank::of(&summaries[i], probs[i])).collect();
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&a, &b| {
            (ranks[a].class, ranks[a].keys)
                .partial_cmp(&(ranks[b].class, ranks[b].keys))
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(a.cmp(&b))
        });
        let top = order[0];
        if cem
            .best
            .as_ref()
            .is_none_or(|b| ranks[top].better_than(&b.0))
        {
            let id = CandidateId {
                iteration: cem.it,
                candidate: top,
            };
            cem.best = Some((
                ranks[top],
                summaries[top].clone(),
                id,
                sampler.offsets[top].clone(),
            ));
        }
        let Sampler {
            mut dist, offsets, ..
        } = sampler;
        let elites: Vec<&Vec<Vec<f32>>> = order
            .iter()
            .take((k / 8).max(2).min(k))
            .map(|&i| &offsets[i])
            .collect();
        dist.refit(&elites);
        cem.dist = Some(dist);
        cem.it += 1;
        self.next_iteration(cem)
    }

    /// The candidates are in: rank them (through the uncertainty first, if asked).
    fn candidates_done(
        &mut self,
        cem: Box<Cem>,
        summaries: Vec<Summary>,
        sampler: Sampler,
    ) -> Stage {
        let k = summaries.len();
        if cem.opts.robust.is_none() {
            return self.finish_iteration(cem, summaries, sampler, vec![None; k]);
        }
        let mut queue: Vec<usize> = (0..k).filter(|&i| summaries[i].succeeded()).collect();
        queue.sort_by_key(|&i| summaries[i].steps);
        queue.truncate(8);
        queue.reverse();
        let ranking = Ranking {
            summaries,
            sampler,
            queue,
            probs: vec![None; k],
            eval: None,
        };
        self.rank_next(cem, Box::new(ranking))
    }

    fn rank_next(&mut self, cem: Box<Cem>, mut r: Box<Ranking>) -> Stage {
        match r.queue.pop() {
            Some(i) => {
                let fly = Recorder::new(
                    &self.mission,
                    cem.kind.base(),
                    Post::Offsets(r.sampler.offsets[i].clone()),
                    self.cancel.clone(),
                );
                r.eval = Some(RankEval::Fly(Box::new(fly), i));
                Stage::Iter(cem, IterStage::Ranking(r))
            }
            None => {
                let Ranking {
                    summaries,
                    sampler,
                    probs,
                    ..
                } = *r;
                self.finish_iteration(cem, summaries, sampler, probs)
            }
        }
    }

    /// The end: the estimate under uncertainty if asked, else done.
    fn finalize(&mut self) -> Stage {
        if let Some(t0) = self.t0 {
            self.report().compute = t0.elapsed();
        }
        match &self.extras.uncertainty {
            Some(u) => {
                let plan = self.incumbent.as_ref().expect("a plan");
                Stage::RobustOpen(open_loop_samples(
                    &self.mission,
                    plan,
                    u,
                    self.cancel.clone(),
                ))
            }
            None => Stage::Done,
        }
    }

    /// Moves on from a stage whose stepper is done.
    fn advance(&mut self, stage: Stage) -> Stage {
        match stage {
            Stage::Det(r) => {
                let det = r.into_plan().expect("done");
                self.after_det(det)
            }
            Stage::Iter(cem, IterStage::Candidates(run)) => {
                let (summaries, sampler) = run.into_parts();
                self.candidates_done(cem, summaries, sampler)
            }
            Stage::Iter(cem, IterStage::Ranking(mut r)) => match r.eval.take() {
                Some(RankEval::Fly(fly, i)) => {
                    let plan = fly.into_plan().expect("done");
                    let u = cem.opts.robust.clone().expect("ranking under uncertainty");
                    r.eval = Some(RankEval::Sample(
                        Box::new(open_loop_samples(
                            &self.mission,
                            &plan,
                            &u,
                            self.cancel.clone(),
                        )),
                        i,
                    ));
                    Stage::Iter(cem, IterStage::Ranking(r))
                }
                Some(RankEval::Sample(run, i)) => {
                    r.probs[i] = Some(estimate_of(run.into_parts().0).p);
                    self.rank_next(cem, r)
                }
                None => self.rank_next(cem, r),
            },
            Stage::Fly(r, after) => {
                self.incumbent = r.into_plan();
                match after {
                    AfterFly::Phase1(id) => {
                        self.report().winner = Some(id);
                        self.after_phase1()
                    }
                    AfterFly::Phase2(id) => {
                        self.report().winner = Some(id);
                        self.finalize()
                    }
                }
            }
            Stage::RobustOpen(run) => {
                let open = estimate_of(run.into_parts().0);
                let u = self.extras.uncertainty.clone().expect("uncertainty");
                let starts = sample_starts(&self.mission, &u);
                let closed = Lockstep::new(
                    starts,
                    Base::Policy,
                    Unchanged,
                    Horizon::Episode,
                    self.cancel.clone(),
                );
                Stage::RobustClosed(closed, open)
            }
            Stage::RobustClosed(run, open) => {
                self.robustness = Some(Robustness {
                    open_loop: open,
                    closed_loop: estimate_of(run.into_parts().0),
                });
                Stage::Done
            }
            Stage::Done => Stage::Done,
        }
    }

    /// The stepper of the current stage.
    fn current(&mut self) -> Option<&mut dyn Stepper> {
        match &mut self.stage {
            Stage::Det(r) | Stage::Fly(r, _) => Some(r),
            Stage::Iter(_, IterStage::Candidates(run)) => Some(run.as_mut()),
            Stage::Iter(_, IterStage::Ranking(r)) => match &mut r.eval {
                Some(RankEval::Fly(f, _)) => Some(f.as_mut()),
                Some(RankEval::Sample(s, _)) => Some(s.as_mut()),
                None => None,
            },
            Stage::RobustOpen(run) | Stage::RobustClosed(run, _) => Some(run),
            Stage::Done => None,
        }
    }
}

impl Stepper for SearchJob {
    fn next_rows(&mut self, obs: &mut Vec<f32>) -> Result<Need, PlanError> {
        loop {
            if matches!(self.stage, Stage::Done) {
                return Ok(Need::Done);
            }
            let need = match self.current() {
                Some(s) => s.next_rows(obs)?,
                None => Need::Done,
            };
            if let Need::Rows(n) = need {
                return Ok(Need::Rows(n));
            }
            let stage = std::mem::replace(&mut self.stage, Stage::Done);
            self.stage = self.advance(stage);
        }
    }

    fn pending_envs(&self) -> Vec<&Env> {
        match &self.stage {
            Stage::Det(r) | Stage::Fly(r, _) => r.pending_envs(),
            Stage::Iter(_, IterStage::Candidates(run)) => run.pending_envs(),
            Stage::Iter(_, IterStage::Ranking(r)) => match &r.eval {
                Some(RankEval::Fly(f, _)) => f.pending_envs(),
                Some(RankEval::Sample(s, _)) => s.pending_envs(),
                None => Vec::new(),
            },
            Stage::RobustOpen(run) | Stage::RobustClosed(run, _) => run.pending_envs(),
            Stage::Done => Vec::new(),
        }
    }

    fn feed(&mut self, actions: &[f32]) -> Result<(), PlanError> {
        match self.current() {
            Some(s) => s.feed(actions),
            None => Ok(()),
        }
    }

    fn answer(
        &self,
        policy: &dyn Controller,
        obs: &[f32],
        out: &mut Vec<f32>,
    ) -> Result<(), PlanError> {
        match &self.stage {
            Stage::Det(r) | Stage::Fly(r, _) => r.answer(policy, obs, out),
            _ => policy.act_batch(&self.pending_envs(), obs, out),
        }
    }
}
