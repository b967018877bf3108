//! One cross-entropy search's iterations, as methods of [`SearchJob`]: drawing an
//! iteration's candidates, ranking them (under uncertainty with `best` and `robust`),
//! refitting the distribution to the elites, and deciding what comes next. Half of the
//! job's stage machine: its transitions call [`super::job`]'s (`after_phase1`,
//! `finalize`) and are called from there.

use super::cem::{Distribution, Rank, Sampler, DEFAULT_POLICY_STD, NO_PRIOR_STD};
use super::options::{CandidateId, Prior, SearchMode, SearchOptions};
use super::stages::{AfterFly, BaseKind, Cem, IterStage, RankEval, Ranking, SearchJob, Stage};
use crate::planner::step::{Lockstep, Post, Recorder};
use crate::planner::{Horizon, Summary};
use crate::rng::Rng;
use crate::sim::Env;

impl SearchJob {
    pub(super) fn start_cem(&mut self, phase2: bool, opts: SearchOptions, kind: BaseKind) -> Stage {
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
    pub(super) fn next_iteration(&mut self, mut cem: Box<Cem>) -> Stage {
        let over = cem.it >= cem.opts.iterations.max(1)
            || (cem.opts.mode == SearchMode::Auto
                && cem.best.as_ref().is_some_and(|b| b.1.succeeded()));
        let spent = self.report().steps;
        if !over && cem.opts.step_budget.is_some_and(|b| spent >= b) {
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
    pub(super) fn finish_iteration(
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
        report.steps += summaries.iter().map(|s| u64::from(s.steps)).sum::<u64>();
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
    pub(super) fn candidates_done(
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

    pub(super) fn rank_next(&mut self, cem: Box<Cem>, mut r: Box<Ranking>) -> Stage {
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
}
