//! Robustness under uncertainty: a plan's estimated success probability when the true
//! positions differ from the ones it was planned for. Monte-Carlo samples of the true
//! start (each SAM and each UAV displaced by a Gaussian of the given standard
//! deviation per axis, kept on the map) are flown on the batched engine two ways:
//! * **open loop** — the decision sequence flown as returned, action for action; a
//!   sample succeeds only if it succeeds within the plan's steps;
//! * **closed loop** — the controller that made the plan (the policy, with the search's
//!   offsets if it searched) flown from the sample, to the end of its episode.
//!
//! Each estimate comes with its 95 % Wilson score interval. With zero deviations every
//! sample is the planned start, so the open-loop estimate is exactly 0 or 1 and agrees
//! with the plan's outcome.

use crate::rng::Rng;
use crate::sim::{Env, Mission, Situation};

use super::controller::ReplayThenFlyOn;
use super::drive::run_lockstep;
use super::step::{Base, Lockstep, Unchanged};
use super::summary::Horizon;
use super::{Cancel, Controller, Plan, PlanError, Summary};

/// How uncertain the positions are.
#[derive(Clone, Debug, PartialEq)]
pub struct Uncertainty {
    /// Standard deviation of each SAM's position, per axis, km.
    pub sam_pos_std_km: f64,
    /// Standard deviation of each UAV's start, per axis, km.
    pub uav_pos_std_km: f64,
    /// Monte-Carlo samples.
    pub samples: usize,
    /// Seed of the samples.
    pub seed: u64,
}

/// A success probability estimated from samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Samples that succeeded.
    pub successes: usize,
    /// Samples flown.
    pub samples: usize,
    /// `successes / samples`.
    pub p: f64,
    /// The 95 % Wilson score interval of `p`.
    pub ci95: (f64, f64),
}

impl Estimate {
    /// From counts.
    pub fn new(successes: usize, samples: usize) -> Estimate {
        let p = if samples == 0 {
            0.0
        } else {
            successes as f64 / samples as f64
        };
        Estimate {
            successes,
            samples,
            p,
            ci95: wilson(successes, samples),
        }
    }
}

/// Both estimates of a plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robustness {
    /// The decision sequence flown as returned.
    pub open_loop: Estimate,
    /// The plan's controller flown closed-loop.
    pub closed_loop: Estimate,
}

/// The 95 % Wilson score interval of `k` successes in `n` trials.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054_f64;
    let (n, p) = (n as f64, k as f64 / n as f64);
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * ((p * (1.0 - p) + z * z / (4.0 * n)) / n).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The true starts of the samples: the mission's situation with every unit displaced.
pub fn sample_starts(mission: &Mission, u: &Uncertainty) -> Vec<(Env, Vec<f32>)> {
    // A sample succeeds by the simulator's rules: the clearance is the buffer the plan
    // keeps on the believed positions, not part of what the true ones must survive.
    let mut scenario = mission.scenario().clone();
    scenario.clearance_km = 0.0;
    let l = scenario.map_size_km;
    let shift = |p: &[f64; 2], std: f64, rng: &mut Rng| {
        [
            (p[0] + std * rng.normal()).clamp(0.0, l),
            (p[1] + std * rng.normal()).clamp(0.0, l),
        ]
    };
    (0..u.samples)
        .map(|k| {
            let mut rng = Rng::derive(u.seed, k as u64);
            let s = mission.situation();
            let truth = Situation {
                sams: s
                    .sams
                    .iter()
                    .map(|p| shift(p, u.sam_pos_std_km, &mut rng))
                    .collect(),
                uavs: s
                    .uavs
                    .iter()
                    .map(|p| shift(p, u.uav_pos_std_km, &mut rng))
                    .collect(),
            };
            match mission.resumed() {
                None => {
                    let (env, obs, _) = Env::start_at(&scenario, &truth);
                    (env, obs)
                }
                // A mission under way: the same state with the units displaced.
                Some(state) => {
                    let mut st = state.clone();
                    for (u, p) in st.uavs.iter_mut().zip(&truth.uavs) {
                        u.pos = (*p).into();
                    }
                    for (s, p) in st.sams.iter_mut().zip(&truth.sams) {
                        s.pos = (*p).into();
                    }
                    crate::sim::engine::update_jamming_quietly(&scenario, &mut st);
                    let (mut env, _, _) = Env::start_at(&scenario, &truth);
                    let obs = env.resume(st).expect("the counts are the mission's");
                    (env, obs)
                }
            }
        })
        .collect()
}

/// The plan's decision sequence flown from the samples of `u`, then on along each
/// UAV's last leg up to the step cap ([`ReplayThenFlyOn`]).
pub fn estimate_open_loop(
    mission: &Mission,
    plan: &Plan,
    u: &Uncertainty,
    cancel: &Cancel,
) -> Result<Estimate, PlanError> {
    let replay = ReplayThenFlyOn(plan.actions.clone());
    let summaries = run_lockstep(
        sample_starts(mission, u),
        &replay,
        &mut |_, _, _| {},
        Horizon::Episode,
        cancel,
    )?;
    let k = summaries.iter().filter(|s| s.succeeded()).count();
    Ok(Estimate::new(k, summaries.len()))
}

/// `controller` flown closed-loop from the samples of `u`.
pub fn estimate_closed_loop(
    mission: &Mission,
    controller: &dyn Controller,
    u: &Uncertainty,
    cancel: &Cancel,
) -> Result<Estimate, PlanError> {
    let summaries = run_lockstep(
        sample_starts(mission, u),
        controller,
        &mut |_, _, _| {},
        Horizon::Episode,
        cancel,
    )?;
    let k = summaries.iter().filter(|s| s.succeeded()).count();
    Ok(Estimate::new(k, summaries.len()))
}

/// Both estimates.
pub fn estimate(
    mission: &Mission,
    plan: &Plan,
    controller: &dyn Controller,
    u: &Uncertainty,
    cancel: &Cancel,
) -> Result<Robustness, PlanError> {
    Ok(Robustness {
        open_loop: estimate_open_loop(mission, plan, u, cancel)?,
        closed_loop: estimate_closed_loop(mission, controller, u, cancel)?,
    })
}

/// The open-loop Monte-Carlo samples of `plan` under `u`: its actions flown from the
/// displaced starts, then on along each UAV's last leg up to the step cap.
pub fn open_loop_samples(
    mission: &Mission,
    plan: &Plan,
    u: &Uncertainty,
    cancel: Cancel,
) -> Lockstep<Unchanged> {
    Lockstep::new(
        sample_starts(mission, u),
        Base::Direct(Box::new(ReplayThenFlyOn(plan.actions.clone()))),
        Unchanged,
        Horizon::Episode,
        cancel,
    )
}

/// The estimate of a set of Monte-Carlo samples' summaries.
pub fn estimate_of(summaries: Vec<Summary>) -> Estimate {
    let k = summaries.iter().filter(|s| s.succeeded()).count();
    Estimate::new(k, summaries.len())
}

#[cfg(test)]
mod tests {
    use super::wilson;

    #[test]
    fn wilson_intervals_match_published_values() {
        // Wilson (1927) / Newcombe (1998): 0 of 10 → [0, 0.2775]; 10 of 10 →
        // [0.7225, 1]; 5 of 10 → [0.2366, 0.7634].
        let close =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-4 && (a.1 - b.1).abs() < 1e-4;
        assert!(close(wilson(0, 10), (0.0, 0.2775)), "{:?}", wilson(0, 10));
        assert!(close(wilson(10, 10), (0.7225, 1.0)), "{:?}", wilson(10, 10));
        assert!(
            close(wilson(5, 10), (0.2366, 0.7634)),
            "{:?}",
            wilson(5, 10)
        );
    }
}
