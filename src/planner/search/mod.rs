//! Planning by search: the policy proposes, the simulator decides.
//!
//! A candidate is the policy flown closed-loop with an offset added to its actions at
//! every step: `a_t = μ(s_t) + δ_t`. The offsets are drawn from a Gaussian around a mean
//! sequence `m_t` with standard deviations `σ_t`, time-correlated (AR(1), correlation
//! [`RHO`] per step) so that a candidate commits to a manoeuvre instead of jittering.
//! The first distribution is the policy's own action noise times a temperature around a
//! zero mean; each iteration refits `m_t` and `σ_t` to the best candidates (the
//! cross-entropy method, in the style of MPPI with a policy prior). Candidate 0 of the
//! first iteration is the policy itself, so a search is never worse than the
//! deterministic rollout.
//!
//! Candidates are ranked lexicographically: success first; among successes the shorter
//! mission, then the larger safety margin (the closest approach to a live SAM's current
//! engagement range); then the candidates stopped at the horizon (no slower candidate
//! is flown past the best success), by the earliest they could still succeed (their
//! steps plus `sim::bound`'s lower bound from where they stopped); last the failures,
//! by the return of the scenario's reward (its progress score). All candidates of an iteration run in lockstep on the batched
//! engine ([`run_lockstep`](crate::planner::run_lockstep)), and none runs past the best success found so far. The
//! winner is flown again with the same offsets to record its plan, so the plan is the
//! simulator's own and correct by construction.
//!
//! With [`Prior::None`] there is no policy: candidates are open-loop action sequences
//! from a broad Gaussian, refined the same way — the search-only planners of the
//! paper's §1, made measurable.
//!
//! Deterministic: the same mission, controller and options give the same plan, bit for
//! bit, whatever the threads, the batching or the load. The budget that decides the
//! answer is work, never time: candidates × iterations, and optionally a step budget
//! ([`SearchOptions::step_budget`]) checked as each iteration starts, so a search it
//! cuts short is cut at the same iteration every time (the report says so). Wall time
//! can only end a job from outside, by cancelling it, which gives no plan at all.

//! # Layout
//! Files import down this list, never up; this module only declares and re-exports.
//! * [`options`] — the vocabulary: [`SearchMode`], [`Prior`], [`SearchOptions`], and
//!   what a search reports ([`SearchReport`], [`Searched`]).
//! * [`allocate`] — the allocation level of a `strike` plan: candidate allocations
//!   flown by the policy, the simulator judging.
//! * [`cem`] — the cross-entropy maths: the rank key, the offsets' distribution and
//!   the sampler that draws a candidate's offsets as it flies.
//! * [`stages`] — the data of [`SearchJob`] and of its stages.
//! * [`iterate`] — a search's iterations (methods of [`SearchJob`]).
//! * [`job`] — the stage machine of [`SearchJob`], and [`plan_with_search`], which
//!   drives one.

pub mod allocate;
pub mod cem;
pub mod iterate;
pub mod job;
pub mod options;
pub mod stages;

pub use cem::{ALPHA, DEFAULT_POLICY_STD, NO_PRIOR_STD, RHO, SPREAD};
pub use job::plan_with_search;
pub use options::{
    Actions, CandidateId, JobExtras, Prior, SearchMode, SearchOptions, SearchReport, Searched,
};
pub use stages::SearchJob;
