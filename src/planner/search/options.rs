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
    /// A wall-clock limit; when it cuts the search short the answer says so (and is
    /// then no longer determined by the request alone).
    pub time_limit: Option<Duration>,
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
            time_limit: None,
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
    /// Whether the wall-clock limit stopped the search before its budget.
    pub cut_short: bool,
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
}

/// What a planning job does besides planning and searching.
#[derive(Clone, Debug, Default)]
pub struct JobExtras {
    /// Estimate the plan's success under this uncertainty at the end.
    pub uncertainty: Option<Uncertainty>,
}
