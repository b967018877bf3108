//! What a rollout that records no plan keeps: its [`Summary`] (outcome, steps, safety
//! margin, return, the bound on what it still needed), and the [`Horizon`] at which
//! lockstep rollouts stop.

use crate::sim::{Outcome, Scenario, State, UavRole};

/// How one rollout ended, or how far it got.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The outcome, `None` if the rollout was stopped at the horizon first.
    pub outcome: Option<Outcome>,
    /// Steps simulated since the rollout's start (a re-plan's start is mid-mission).
    pub steps: u32,
    /// The closest any fighter or jammer came to a live SAM's current engagement range,
    /// km (negative: inside it), over the rollout; `f64::INFINITY` if none was ever
    /// near a live SAM.
    pub margin_km: f64,
    /// Undiscounted return of the scenario's reward.
    pub ret: f64,
    /// For a rollout stopped at the horizon: the lower bound on the steps it still
    /// needed (`sim::bound`), so `steps + remaining` bounds when it could have
    /// succeeded. 0 otherwise.
    pub remaining: f64,
}

impl Summary {
    /// Whether the rollout succeeded.
    pub fn succeeded(&self) -> bool {
        matches!(self.outcome, Some(Outcome::Success))
    }
}

/// When lockstep rollouts stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Horizon {
    /// Each to the end of its episode.
    Episode,
    /// None beyond this many steps (a rollout still running there is stopped,
    /// `outcome: None`).
    Steps(u32),
    /// As `Steps`, and also none beyond the step at which the first one succeeds (a
    /// search for the fastest success needs nothing slower).
    FirstSuccess(u32),
}

/// The closest a non-expendable UAV is to a live SAM's current engagement range, km.
pub fn margin_km(scenario: &Scenario, state: &State) -> f64 {
    let mut m = f64::INFINITY;
    for (u, spec) in state.uavs.iter().zip(&scenario.uavs) {
        if !u.alive || spec.role == UavRole::Decoy {
            continue;
        }
        for (s, sspec) in state.sams.iter().zip(&scenario.sams) {
            if s.alive {
                m = m.min((u.pos - s.pos).norm() - s.current_range(sspec));
            }
        }
    }
    m
}
