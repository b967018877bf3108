//! The allocation level of a `strike` plan (the `unit_target` layout): candidate
//! allocations — the proposal and seeded variations of it — each flown by the policy
//! to the end, in lockstep on the batched engine; the simulator judges, and the mission
//! goes on under the best (success first, then the shorter mission, the wider margin).

use super::cem::Rank;
use crate::planner::step::{Base, Lockstep, Unchanged};
use crate::planner::{Cancel, Horizon, Summary};
use crate::rng::Rng;
use crate::sim::allocation::Allocation;
use crate::sim::observation::ObsLayout;
use crate::sim::{Env, Mission};

/// Allocations flown per plan, the proposal included.
pub const ALLOCATION_CANDIDATES: usize = 8;
/// Spread of the log-normal factor on the proposal's costs for the other candidates.
pub const ALLOCATION_SPREAD: f64 = 0.3;

/// Whether `mission` has an allocation level to search: the layout reads one and none
/// was chosen yet.
pub fn applies(mission: &Mission) -> bool {
    mission.scenario().observation == ObsLayout::UnitTarget && mission.allocation().is_none()
}

/// The distinct candidates for `mission`, the proposal first; seeded by `seed`.
pub fn candidates(mission: &Mission, seed: u64) -> Vec<Allocation> {
    let (env, _, _) = Env::start(mission);
    let (sc, st) = (env.scenario(), env.state());
    let mut rng = Rng::derive(seed, 26);
    let mut out = vec![Allocation::propose(sc, st, None)];
    for _ in 1..ALLOCATION_CANDIDATES {
        let a = Allocation::propose(sc, st, Some((&mut rng, ALLOCATION_SPREAD)));
        if !out.contains(&a) {
            out.push(a);
        }
    }
    out
}

/// The candidates flown by the policy, side by side.
pub fn flights(
    mission: &Mission,
    allocations: &[Allocation],
    cancel: Cancel,
) -> Lockstep<Unchanged> {
    let starts = allocations
        .iter()
        .map(|a| {
            let m = mission
                .with_allocation(a.clone())
                .expect("a candidate fits");
            let (env, obs, _) = Env::start(&m);
            (env, obs)
        })
        .collect();
    Lockstep::new(starts, Base::Policy, Unchanged, Horizon::Episode, cancel)
}

/// The index of the best flight (ties: the earlier candidate, the proposal first).
pub fn best(summaries: &[Summary]) -> usize {
    let mut top = 0;
    for i in 1..summaries.len() {
        if Rank::of(&summaries[i], None).better_than(&Rank::of(&summaries[top], None)) {
            top = i;
        }
    }
    top
}
