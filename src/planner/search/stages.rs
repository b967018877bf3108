//! The data of a planning job ([`SearchJob`]) and of the stages it goes through: the
//! deterministic rollout, each cross-entropy search's iterations and rankings, the
//! winner flown again, the robustness estimate. [`super::job`] moves between the
//! stages; [`super::iterate`] runs a search's iterations.

use std::time::Instant;

use super::cem::{Distribution, Rank, Sampler};
use super::options::{CandidateId, JobExtras, SearchOptions, SearchReport};
use crate::planner::robust::{Estimate, Robustness};
use crate::planner::step::{Base, Lockstep, Recorder, Unchanged};
use crate::planner::{Cancel, Plan, Replay, Summary, Zero};
use crate::sim::Mission;

/// How a phase's candidates get the actions their offsets are added to.
#[derive(Clone, Debug)]
pub(super) enum BaseKind {
    /// The policy (rows to answer): closed loop.
    Policy,
    /// A recorded plan: open loop.
    Replay(Vec<Vec<f32>>),
    /// Zeros: no prior.
    Zero,
}

impl BaseKind {
    pub(super) fn base(&self) -> Base {
        match self {
            BaseKind::Policy => Base::Policy,
            BaseKind::Replay(a) => Base::Direct(Box::new(Replay(a.clone()))),
            BaseKind::Zero => Base::Direct(Box::new(Zero)),
        }
    }
}

/// One cross-entropy search (phase 1: to a success; phase 2: shorter).
pub(super) struct Cem {
    pub(super) phase2: bool,
    pub(super) opts: SearchOptions,
    pub(super) kind: BaseKind,
    pub(super) dist: Option<Distribution>,
    pub(super) best: Option<(Rank, Summary, CandidateId, Vec<Vec<f32>>)>,
    pub(super) it: usize,
    /// Iterations run before this search (winner ids count from the first).
    pub(super) before: usize,
}

/// Where an iteration is.
pub(super) enum IterStage {
    /// Its candidates flying in lockstep.
    Candidates(Box<Lockstep<Sampler>>),
    /// Successful candidates flown again and sampled under uncertainty, to rank them
    /// (`best` with `robust`).
    Ranking(Box<Ranking>),
}

pub(super) struct Ranking {
    pub(super) summaries: Vec<Summary>,
    pub(super) sampler: Sampler,
    pub(super) queue: Vec<usize>,
    pub(super) probs: Vec<Option<f64>>,
    pub(super) eval: Option<RankEval>,
}

pub(super) enum RankEval {
    Fly(Box<Recorder>, usize),
    Sample(Box<Lockstep<Unchanged>>, usize),
}

/// What to do with a winner once flown.
pub(super) enum AfterFly {
    Phase1(CandidateId),
    Phase2(CandidateId),
}

pub(super) enum Stage {
    /// The allocation level's candidates (`unit_target`), flying in lockstep.
    Allocate(Lockstep<Unchanged>, Vec<crate::sim::allocation::Allocation>),
    Det(Recorder),
    Iter(Box<Cem>, IterStage),
    Fly(Recorder, AfterFly),
    RobustOpen(Lockstep<Unchanged>),
    RobustClosed(Lockstep<Unchanged>, Estimate),
    Done,
}

/// A planning job as a state machine: the deterministic (or sampled) rollout, the
/// searches the mode asks for, the winner flown again, and the robustness estimate;
/// every rollout's rows go out through [`Stepper::next_rows`](crate::planner::step::Stepper::next_rows), so one driver or the
/// service's engine answers them, batched with other jobs'.
pub struct SearchJob {
    pub(super) mission: Mission,
    pub(super) log_std: Option<Vec<f32>>,
    pub(super) opts: SearchOptions,
    pub(super) extras: JobExtras,
    pub(super) cancel: Cancel,
    pub(super) report: Option<SearchReport>,
    pub(super) t0: Option<Instant>,
    pub(super) incumbent: Option<Plan>,
    pub(super) robustness: Option<Robustness>,
    pub(super) stage: Stage,
}
