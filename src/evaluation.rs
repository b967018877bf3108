//! The evaluation protocol of `sead-model.md`: a policy's success rate with
//! deterministic actions on fixed held-out sets of initial situations (≥ 1000 `local`
//! and ≥ 1000 `wide` per scenario, drawn from a seed no trainer uses), plus the nominal
//! start and the paper's Fig. 13 case, with the failure breakdown and the mean steps to
//! success.

use serde::{Deserialize, Serialize};

use crate::planner::search::{SearchMode, SearchReport, Searched};
use crate::planner::{plan_mission, Controller, PlanError};
use crate::rng::Rng;
use crate::sim::bound::{hold_steps, remaining_steps, HOLD_START_STEPS};
use crate::sim::{
    randomise::sample_situation, FailureReason, Mission, Outcome, OutcomeStatus, Randomisation,
    Scenario, Situation,
};
use crate::sim::{Env, Family};

/// Seed of the held-out sets. Trainers draw their starts from streams derived from the
/// run seed through [`Rng::derive`], never from this one.
pub const HELD_OUT_SEED: u64 = 0x5EAD_E7A1_0000_0001;
/// Seed of the small sets used for progress reports during training (not held out).
pub const TRAINING_EVAL_SEED: u64 = 0x5EAD_7A1E_0000_0002;

/// The paper's Fig. 13 start (fighter (20, 20), partner (85, 95), SAM (55, 60)); for
/// the fighter–jammer scenario the jammer takes the decoy's place.
pub fn fig13(scenario: &Scenario) -> Situation {
    Situation {
        uavs: vec![[20.0, 20.0], [85.0, 95.0]],
        sams: vec![[55.0, 60.0]],
    }
    .fitted(scenario)
}

impl Situation {
    fn fitted(mut self, scenario: &Scenario) -> Situation {
        self.uavs.truncate(scenario.uavs.len());
        self.sams.truncate(scenario.sams.len());
        self
    }
}

/// A named set of situations.
#[derive(Clone, Debug)]
pub struct EvalSet {
    /// `local`, `wide`, `nominal` or `fig13`.
    pub name: String,
    /// The situations.
    pub situations: Vec<Situation>,
}

/// The standard sets: `n` local, `n` wide, nominal, and for the paper's family Fig. 13,
/// drawn from `seed`.
pub fn eval_sets(scenario: &Scenario, n: usize, seed: u64) -> Vec<EvalSet> {
    let draw = |rnd: Randomisation, stream: u64| {
        let mut rng = Rng::derive(seed, stream);
        (0..n)
            .map(|_| sample_situation(scenario, rnd, &mut rng))
            .collect()
    };
    let mut sets = vec![
        EvalSet {
            name: "local".into(),
            situations: draw(Randomisation::Local { radius_km: 10.0 }, 1),
        },
        EvalSet {
            name: "wide".into(),
            situations: draw(Randomisation::Wide, 2),
        },
        EvalSet {
            name: "nominal".into(),
            situations: vec![Situation::nominal(scenario)],
        },
    ];
    // Fig. 13 is a start of the paper's one-fighter, one-partner, one-SAM world.
    if scenario.family == Family::Paper {
        sets.push(EvalSet {
            name: "fig13".into(),
            situations: vec![fig13(scenario)],
        });
    }
    sets
}

/// Results on one set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetReport {
    /// Set name.
    pub name: String,
    /// Episodes.
    pub episodes: usize,
    /// Successes.
    pub success: usize,
    /// Success rate in [0, 1].
    pub success_rate: f64,
    /// Failures by a fighter or jammer shot down.
    pub shot_down: usize,
    /// Failures by leaving the map.
    pub left_map: usize,
    /// Failures by coming within the clearance of a ready SAM's range (only with a
    /// clearance; absent when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub too_close: usize,
    /// Failures by running out of weapons (only with fighters' `weapons` given; absent
    /// when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub out_of_weapons: usize,
    /// Episodes truncated at the step cap.
    pub truncated: usize,
    /// Mean steps of the successful episodes.
    pub mean_steps_to_success: Option<f64>,
    /// Median planning time per situation, ms (only when timed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p50_ms: Option<f64>,
    /// 99th-percentile planning time per situation, ms (only when timed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p99_ms: Option<f64>,
    /// Plans that searched (only for a planner that can).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub searched: Option<usize>,
    /// Median planning time of the plans that searched, ms (only when timed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub searched_p50_ms: Option<f64>,
    /// 99th-percentile planning time of the plans that searched, ms (only when timed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub searched_p99_ms: Option<f64>,
    /// Mean physical lower bound on the steps to success (`sim::bound`) of the
    /// situations that succeeded: what `mean_steps_to_success` compares with (only
    /// when asked for).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_bound_steps: Option<f64>,
    /// Failed episodes by the UAV each failure names (shot down, off the map or too
    /// close), in scenario order (absent without failures).
    #[serde(default, skip_serializing_if = "all_zero")]
    pub failed_by_uav: Vec<usize>,
    /// Hold starts: `sim::bound::hold_steps` over `HOLD_START_STEPS` (the fighter must
    /// wait for its partner), the starts the review found rare and hard.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub hold_starts: usize,
    /// Hold starts that succeeded.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub hold_solved: usize,
    /// The situations that did not succeed, by index in the set, with their outcome
    /// (only when asked for).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub failures: Vec<FailedStart>,
}

/// A start that did not succeed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FailedStart {
    /// Index in its set.
    pub index: usize,
    /// The start.
    pub situation: Situation,
    /// How it ended.
    pub outcome: Outcome,
    /// After how many steps.
    pub steps: u32,
}

/// A full evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Scenario.
    pub scenario: String,
    /// What was evaluated.
    pub policy: String,
    /// Seed of the sets.
    pub seed: u64,
    /// One entry per set.
    pub sets: Vec<SetReport>,
}

impl EvalReport {
    /// The report of set `name`.
    pub fn set(&self, name: &str) -> Option<&SetReport> {
        self.sets.iter().find(|s| s.name == name)
    }

    /// A readable table (with planning-time columns when the sets were timed).
    pub fn table(&self) -> String {
        let timed = self.sets.iter().any(|r| r.p50_ms.is_some());
        let bound = self.sets.iter().any(|r| r.mean_bound_steps.is_some());
        let searched = self.sets.iter().any(|r| r.searched.is_some());
        let mut s = format!(
            "{} on {} (seed {:#x})\n{:<8} {:>8} {:>9} {:>9} {:>8} {:>9} {:>10}",
            self.policy,
            self.scenario,
            self.seed,
            "set",
            "episodes",
            OutcomeStatus::Success.as_str(),
            FailureReason::ShotDown.as_str(),
            FailureReason::LeftMap.as_str(),
            OutcomeStatus::Truncated.as_str(),
            "mean_steps"
        );
        if bound {
            s += &format!(" {:>6}", "bound");
        }
        if timed {
            s += &format!(" {:>8} {:>8}", "p50_ms", "p99_ms");
        }
        if searched {
            s += &format!(" {:>8}", "searched");
            if timed {
                s += &format!(" {:>9} {:>9}", "s_p50_ms", "s_p99_ms");
            }
        }
        s.push('\n');
        for r in &self.sets {
            s += &format!(
                "{:<8} {:>8} {:>8.2}% {:>9} {:>8} {:>9} {:>10}",
                r.name,
                r.episodes,
                100.0 * r.success_rate,
                r.shot_down,
                r.left_map,
                r.truncated,
                r.mean_steps_to_success
                    .map(|m| format!("{m:.1}"))
                    .unwrap_or_else(|| "-".into())
            );
            let f = |v: Option<f64>, d: usize| v.map_or("-".to_string(), |v| format!("{v:.d$}"));
            if bound {
                s += &format!(" {:>6}", f(r.mean_bound_steps, 1));
            }
            if timed {
                s += &format!(" {:>8} {:>8}", f(r.p50_ms, 3), f(r.p99_ms, 3));
            }
            if searched {
                s += &format!(" {:>8}", r.searched.unwrap_or(0));
                if timed {
                    s += &format!(
                        " {:>9} {:>9}",
                        f(r.searched_p50_ms, 3),
                        f(r.searched_p99_ms, 3)
                    );
                }
            }
            s.push('\n');
        }
        s
    }
}

/// Evaluates `controller` (deterministic) on `sets`.
pub fn evaluate(
    scenario: &Scenario,
    controller: &dyn Controller,
    sets: &[EvalSet],
    label: &str,
    seed: u64,
) -> Result<EvalReport, PlanError> {
    evaluate_planner(
        scenario,
        sets,
        label,
        seed,
        EvalOptions::default(),
        &mut |m| {
            plan_mission(m, controller).map(|plan| Searched {
                report: SearchReport::skipped(SearchMode::None, &plan),
                plan,
            })
        },
    )
}

/// The median and the 99th percentile of `times` (nearest rank), if any.
fn quantiles(times: &mut [f64]) -> (Option<f64>, Option<f64>) {
    if times.is_empty() {
        return (None, None);
    }
    times.sort_by(f64::total_cmp);
    let q = |f: f64| times[((times.len() - 1) as f64 * f).round() as usize];
    (Some(q(0.5)), Some(q(0.99)))
}

/// What an evaluation reports besides the outcomes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EvalOptions {
    /// The median and 99th-percentile planning time per set.
    pub timed: bool,
    /// Every start that did not succeed.
    pub failures: bool,
    /// The mean lower bound on the steps to success.
    pub bound: bool,
}

/// Evaluates any planner (a rollout, a search) on `sets`.
///
/// Long because a set's report is filled in one pass over its starts (outcome counts,
/// steps, bounds, times, failures), which splitting would make two passes or an
/// accumulator type with one user.
pub fn evaluate_planner(
    scenario: &Scenario,
    sets: &[EvalSet],
    label: &str,
    seed: u64,
    opts: EvalOptions,
    plan: &mut dyn FnMut(&Mission) -> Result<Searched, PlanError>,
) -> Result<EvalReport, PlanError> {
    let mut reports = Vec::new();
    for set in sets {
        let mut r = SetReport {
            name: set.name.clone(),
            episodes: set.situations.len(),
            success: 0,
            success_rate: 0.0,
            shot_down: 0,
            too_close: 0,
            out_of_weapons: 0,
            left_map: 0,
            truncated: 0,
            mean_steps_to_success: None,
            p50_ms: None,
            p99_ms: None,
            searched: None,
            searched_p50_ms: None,
            searched_p99_ms: None,
            mean_bound_steps: None,
            failed_by_uav: vec![0; scenario.uavs.len()],
            hold_starts: 0,
            hold_solved: 0,
            failures: Vec::new(),
        };
        let mut steps = 0u64;
        let mut bound = 0.0;
        let mut times = Vec::with_capacity(set.situations.len());
        let mut searched_times = Vec::new();
        for (index, s) in set.situations.iter().enumerate() {
            let mission =
                Mission::new(scenario.clone(), s.clone()).map_err(PlanError::Situation)?;
            let t0 = std::time::Instant::now();
            let searched = plan(&mission)?;
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            times.push(ms);
            if searched.report.searched {
                searched_times.push(ms);
            }
            if searched.report.mode != SearchMode::None {
                *r.searched.get_or_insert(0) += searched.report.searched as usize;
            }
            let p = searched.plan;
            if opts.failures && !p.outcome.is_success() {
                r.failures.push(FailedStart {
                    index,
                    situation: s.clone(),
                    outcome: p.outcome.clone(),
                    steps: p.steps,
                });
            }
            let (start, _, _) = Env::start(&mission);
            let hold = hold_steps(start.scenario(), start.state()) > HOLD_START_STEPS;
            r.hold_starts += usize::from(hold);
            r.hold_solved += usize::from(hold && p.outcome.is_success());
            if let Some(u) = p.outcome.failure().and_then(|f| f.uav()) {
                r.failed_by_uav[u] += 1;
            }
            match &p.outcome {
                Outcome::Success => {
                    r.success += 1;
                    steps += p.steps as u64;
                    bound += remaining_steps(start.scenario(), start.state());
                }
                Outcome::Truncated => r.truncated += 1,
                Outcome::Failure { failure } => match failure.reason() {
                    FailureReason::LeftMap => r.left_map += 1,
                    FailureReason::ShotDown => r.shot_down += 1,
                    FailureReason::TooClose => r.too_close += 1,
                    FailureReason::OutOfWeapons => r.out_of_weapons += 1,
                },
            }
        }
        r.success_rate = r.success as f64 / r.episodes.max(1) as f64;
        if r.success > 0 {
            r.mean_steps_to_success = Some(steps as f64 / r.success as f64);
            if opts.bound {
                r.mean_bound_steps = Some(bound / r.success as f64);
            }
        }
        if opts.timed {
            (r.p50_ms, r.p99_ms) = quantiles(&mut times);
            if r.searched.is_some() {
                (r.searched_p50_ms, r.searched_p99_ms) = quantiles(&mut searched_times);
            }
        }
        reports.push(r);
    }
    Ok(EvalReport {
        scenario: scenario.name.clone(),
        policy: label.to_string(),
        seed,
        sets: reports,
    })
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn all_zero(v: &[usize]) -> bool {
    v.iter().all(|n| *n == 0)
}
