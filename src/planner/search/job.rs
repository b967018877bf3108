//! A planning job as a state machine ([`SearchJob`]): the deterministic (or sampled)
//! rollout, the searches the mode asks for, the winner flown again, the robustness
//! estimate. [`plan_with_search`] drives one with a single controller; the service's
//! engine drives many, batched.

use std::time::Instant;

use super::allocate;
use super::options::{
    Actions, JobExtras, Prior, SearchMode, SearchOptions, SearchReport, Searched,
};
use super::stages::{AfterFly, BaseKind, IterStage, RankEval, SearchJob, Stage};
use crate::planner::robust::{estimate_of, open_loop_samples, sample_starts, Robustness};
use crate::planner::step::{Base, Lockstep, Need, Post, Recorder, Stepper, Unchanged};
use crate::planner::{drive, Cancel, Controller, Horizon, Plan, PlanError, Zero};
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
        // The allocation level first, when the layout has one and the mode searches.
        let stage = if opts.mode != SearchMode::None
            && opts.prior != Prior::None
            && matches!(base, Base::Policy)
            && allocate::applies(&mission)
        {
            let candidates = allocate::candidates(&mission, opts.seed);
            Stage::Allocate(
                allocate::flights(&mission, &candidates, cancel.clone()),
                candidates,
            )
        } else {
            Stage::Det(Recorder::new(&mission, base, post, cancel.clone()))
        };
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
            stage,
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

    pub(super) fn report(&mut self) -> &mut SearchReport {
        self.report
            .as_mut()
            .expect("the deterministic rollout has run")
    }

    /// The stage after the deterministic rollout `det`.
    pub(super) fn after_det(&mut self, det: Plan) -> Stage {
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
    pub(super) fn after_phase1(&mut self) -> Stage {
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

    /// The end: the estimate under uncertainty if asked, else done.
    pub(super) fn finalize(&mut self) -> Stage {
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
    pub(super) fn advance(&mut self, stage: Stage) -> Stage {
        match stage {
            Stage::Allocate(run, mut candidates) => {
                let (summaries, _) = run.into_parts();
                let best = candidates.swap_remove(allocate::best(&summaries));
                if let Some(m) = self.mission.with_allocation(best) {
                    self.mission = m;
                }
                Stage::Det(Recorder::new(
                    &self.mission,
                    Base::Policy,
                    Post::None,
                    self.cancel.clone(),
                ))
            }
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
            Stage::Allocate(run, _) => Some(run),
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
            Stage::Allocate(run, _) => run.pending_envs(),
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
