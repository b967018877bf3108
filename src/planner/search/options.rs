//! The search's vocabulary: when to search ([`SearchMode`]), from what ([`Prior`]),
//! how hard ([`SearchOptions`]), and what a search did ([`SearchReport`]).

use std::time::Duration;

use crate::planner::robust::Uncertainty;
use crate::planner::Plan;
use crate::sim::Outcome;

/// When to search: one type for the request, the answer, the CLI's `--search` and the
/// metrics' `mode` label (`none`, `auto`, `best`).
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    utoipa::ToSchema,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum SearchMode {
    /// Never: the deterministic rollout.
    None,
    /// Only when the deterministic rollout does not succeed; stops at the first
    /// iteration that finds a success.
    Auto,
    /// Always, every iteration, for the shortest successful mission within the budget.
    Best,
}

impl SearchMode {
    /// The mode's name: `none`, `auto`, `best`.
    pub fn as_str(self) -> &'static str {
        match self {
            SearchMode::None => "none",
            SearchMode::Auto => "auto",
            SearchMode::Best => "best",
        }
    }
}

/// Where the candidates come from (also the CLI's `--prior`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Prior {
    /// The policy, offset: closed-loop candidates around it.
    Policy,
    /// The policy's deterministic plan, offset: open-loop action sequences around it.
    Plan,
    /// Nothing: open-loop action sequences (the search-only baseline).
    None,
}

/// How to search.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchOptions {
    /// When to search.
    pub mode: SearchMode,
    /// Candidates per iteration.
    pub candidates: usize,
    /// Iterations at most.
    pub iterations: usize,
    /// Seed of the candidates' offsets.
    pub seed: u64,
    /// Multiplies the policy's action noise for the first distribution.
    pub temperature: f32,
    /// The policy as prior, or none.
    pub prior: Prior,
    /// Most simulator steps the job's search candidates may run, counted as they are
    /// flown. It is checked when an iteration starts, so a search it stops stops at the
    /// same iteration whatever the machine, the threads or the load: the plan stays a
    /// function of the request (the answer says `cut_short`). `None`: no budget but
    /// candidates × iterations.
    pub step_budget: Option<u64>,
    /// Rank successful candidates by their estimated success probability under this
    /// uncertainty first (`best` mode).
    pub robust: Option<Uncertainty>,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            mode: SearchMode::Auto,
            candidates: 64,
            iterations: 8,
            seed: 0,
            temperature: 3.0,
            prior: Prior::Policy,
            step_budget: None,
            robust: None,
        }
    }
}

/// Which candidate a plan is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CandidateId {
    /// Iteration, from 0.
    pub iteration: usize,
    /// Candidate within it, from 0.
    pub candidate: usize,
}

/// What a search did.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchReport {
    /// The mode asked for.
    pub mode: SearchMode,
    /// Whether a search ran (`auto` searches only when the deterministic rollout fails).
    pub searched: bool,
    /// Candidates flown.
    pub candidates: usize,
    /// Iterations run.
    pub iterations: usize,
    /// Candidates that succeeded.
    pub succeeded: usize,
    /// The candidate the plan is; `None`: the deterministic rollout.
    pub winner: Option<CandidateId>,
    /// How the deterministic rollout ended, and after how many steps.
    pub deterministic: (Outcome, u32),
    /// Whether the step budget stopped the search before its iterations were done.
    pub cut_short: bool,
    /// Simulator steps the search's candidates ran (what the step budget counts).
    pub steps: u64,
    /// Time spent searching (0 when no search ran).
    pub compute: Duration,
}

impl SearchReport {
    /// The report of a plan made without searching.
    pub fn skipped(mode: SearchMode, plan: &Plan) -> SearchReport {
        SearchReport {
            mode,
            searched: false,
            candidates: 0,
            iterations: 0,
            succeeded: 0,
            winner: None,
            deterministic: (plan.outcome.clone(), plan.steps),
            cut_short: false,
            steps: 0,
            compute: Duration::ZERO,
        }
    }
}

/// A plan made by search, with what made it.
#[derive(Clone, Debug)]
pub struct Searched {
    /// The plan.
    pub plan: Plan,
    /// What the search did.
    pub report: SearchReport,
}

/// How a planning job takes the policy's actions. Sampling never searches: a search
/// flies the policy's mean, and this type has no place for both.
#[derive(Clone, Debug, PartialEq)]
pub enum Actions {
    /// The policy's mean, searched as the options say.
    Mean(SearchOptions),
    /// The mean plus Gaussian noise of this standard deviation per action value
    /// (cycled if shorter), from this seed: the stochastic plans of
    /// `deterministic: false`.
    Sampled {
        /// Standard deviation per action value.
        std: Vec<f32>,
        /// Seed of the noise.
        seed: u64,
    },
}

impl Actions {
    /// Whether the actions are the policy's mean.
    pub fn is_mean(&self) -> bool {
        matches!(self, Actions::Mean(_))
    }

    /// The most simulator steps a job taking these actions can run on a mission of
    /// `max_steps`, estimating its success under `uncertainty` at the end: every
    /// rollout it may fly, each at its full length. The service admits plans by it, so
    /// the work admitted at once is bounded before any of it starts.
    pub fn worst_case_steps(&self, max_steps: u32, uncertainty: Option<&Uncertainty>) -> u64 {
        let per = u64::from(max_steps);
        let samples = |u: Option<&Uncertainty>| u.map_or(0, |u| u.samples as u64);
        // The deterministic (or sampled) rollout, then the closed- and open-loop samples.
        let mut rollouts = 1 + 2 * samples(uncertainty);
        let Actions::Mean(o) = self else {
            return rollouts.saturating_mul(per);
        };
        if o.mode == SearchMode::None {
            return rollouts.saturating_mul(per);
        }
        let phases: u64 = if o.mode == SearchMode::Best { 2 } else { 1 };
        let iterations = phases * o.iterations.max(1) as u64;
        let k = o.candidates.max(1) as u64;
        // Each winner flown again; under `robust`, up to 8 candidates an iteration
        // flown and sampled to rank them.
        rollouts += phases + iterations * 8 * (1 + samples(o.robust.as_ref()));
        let candidates = iterations.saturating_mul(k).saturating_mul(per);
        // The budget is checked as an iteration starts: one more may run past it.
        let candidates = o.step_budget.map_or(candidates, |b| {
            candidates.min(b.saturating_add(k.saturating_mul(per)))
        });
        rollouts.saturating_mul(per).saturating_add(candidates)
    }
}

/// What a planning job does besides planning and searching.
#[derive(Clone, Debug, Default)]
pub struct JobExtras {
    /// Estimate the plan's success under this uncertainty at the end.
    pub uncertainty: Option<Uncertainty>,
}
