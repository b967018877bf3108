//! The one entrance of a plan request: [`PlanRequest::check`] turns the wire form into
//! a [`CheckedPlan`] that cannot be invalid — the mission (the start or the state under
//! way checked against the model's scenario exactly once), how the actions are taken
//! (sampling never searches: [`Actions`] has no place for both), where the map is on
//! the Earth and the clock, the uncertainty to estimate under and the canonical plan id
//! — reporting every bad field at once. The service resolves the model and calls it;
//! `simulate` builds the same request from its flags and calls it too, so both plan and
//! name a plan the same way.

use super::id::plan_id;
use super::mission_scenario::{mission_scenario, Units};
use super::place::origin_apart;
use super::project::Placement;
use super::request::{AltitudeDto, AnswerPart, PlanRequest};
use crate::fields::FieldErrors;
use crate::geo::{GeoOrigin, StartTime};
use crate::planner::robust::Uncertainty;
use crate::planner::search::{Actions, Prior, SearchMode, SearchOptions};
use crate::sim::clearance::{too_close, StepStart};
use crate::sim::package::{PackageLimits, STRIKE_LIMITS};
use crate::sim::scenario::MAX_CLEARANCE_KM;
use crate::sim::{Env, Failure, Family, Mission, Scenario};

/// What a request may ask for: the server's limits (or [`Limits::UNLIMITED`] for the
/// CLI, whose user is the operator). Passed in as a value, so the check knows nothing of
/// the service's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest step cap.
    pub max_steps: u32,
    /// Candidates per search iteration at most.
    pub candidates: u32,
    /// Search iterations at most.
    pub iterations: u32,
    /// Monte-Carlo samples at most.
    pub samples: u32,
    /// Simulator steps one plan's search may run (`None`: none but its candidates ×
    /// iterations); a search it stops says `cut_short`, at the same place whatever
    /// the load. Counted in steps of two UAVs: a package of `n` gets `2 / n` of them.
    pub search_steps: Option<u64>,
    /// The largest `strike` package planned.
    pub package: PackageLimits,
}

impl Limits {
    /// No limit but what the types hold (and the engine's package limits).
    pub const UNLIMITED: Limits = Limits {
        max_steps: u32::MAX,
        candidates: u32::MAX,
        iterations: u32::MAX,
        samples: u32::MAX,
        search_steps: None,
        package: STRIKE_LIMITS,
    };
}

/// The model a request is checked against, as far as the check needs it.
#[derive(Debug, Clone, Copy)]
pub struct ModelFacts<'a> {
    /// Its name (for messages).
    pub name: &'a str,
    /// The scenario it plays, with its observation layout and action frame.
    pub scenario: &'a Scenario,
    /// SHA-256 of its file: part of the plan id.
    pub sha256: &'a str,
    /// Its policy's log standard deviations, if it records them (needed to sample).
    pub log_std: Option<&'a [f32]>,
}

/// A plan request checked against its model: what the planner runs and the answer is
/// built from.
#[derive(Debug, Clone)]
pub struct CheckedPlan {
    /// Hash of the canonical request and the model (see [`plan_id`]).
    pub plan_id: String,
    /// The model's scenario (with the request's step cap) and the checked start or
    /// state under way.
    pub mission: Mission,
    /// Mean (searched as asked) or sampled actions.
    pub actions: Actions,
    /// Where the map is on the Earth (the request's origin, or the default for units
    /// given in degrees), when the mission starts, and each UAV's altitude.
    pub place: Placement,
    /// Estimate the plan's success under this uncertainty, if asked.
    pub uncertainty: Option<Uncertainty>,
    /// The parts of the answer to leave out.
    pub omit: Vec<AnswerPart>,
}

impl CheckedPlan {
    /// Whether the actions are the policy's mean.
    pub fn deterministic(&self) -> bool {
        self.actions.is_mean()
    }
}

impl PlanRequest {
    /// Checks every field against `model` and `limits`; `needs_origin` when the answer
    /// asked for is geographic (GeoJSON, ground-station files). Every bad field is
    /// named at once, by its JSON path.
    pub fn check(
        &self,
        model: &ModelFacts,
        limits: &Limits,
        needs_origin: bool,
    ) -> Result<CheckedPlan, FieldErrors> {
        let mut errors = FieldErrors::new();
        let mut scenario = model.scenario.clone();
        if let Some(m) = self.max_steps {
            if m == 0 || m > limits.max_steps {
                errors.push(
                    "max_steps",
                    format!("must be between 1 and {} (got {m})", limits.max_steps),
                );
            } else {
                scenario.max_steps = m;
            }
        }
        scenario.clearance_km = self.clearance(&mut errors);
        let sampled = self.sampled(model, &mut errors);
        let origin = self.origin.and_then(|o| {
            GeoOrigin::new(o.lat_deg, o.lon_deg)
                .map_err(|e| errors.extend(e.under("origin")))
                .ok()
        });
        let start = self.start_time.as_deref().and_then(|t| {
            StartTime::parse(t)
                .map_err(|m| errors.push("start_time", m))
                .ok()
        });
        // One altitude per UAV of the mission: a package's as the request lists it.
        let listed = (self.situation.as_ref().map(|s| s.uavs.len()))
            .or_else(|| self.state.as_ref().map(|s| s.uavs.len()));
        let n_uavs = match listed {
            Some(n) if scenario.family == Family::Strike => n,
            _ => scenario.uavs.len(),
        };
        let altitudes_m = AltitudeDto::per_uav(self.altitude_m.as_ref(), n_uavs)
            .map_err(|e| errors.extend(e))
            .unwrap_or_default();
        let search = self.search_options(limits, sampled.is_some(), &mut errors);
        let uncertainty = self.uncertainty(limits, &mut errors);
        let actions = match sampled {
            Some((std, seed)) => Actions::Sampled { std, seed },
            None => Actions::Mean(SearchOptions {
                // `best` under uncertainty ranks its candidates by their estimated
                // success.
                robust: (search.mode == SearchMode::Best)
                    .then(|| uncertainty.clone())
                    .flatten(),
                ..search
            }),
        };
        let placed = self.mission(scenario, origin, &limits.package, &mut errors);
        let origin = placed.as_ref().map_or(origin, |(_, o)| *o);
        if needs_origin && origin.is_none() && errors.is_empty() {
            errors.push(
                "origin",
                "this output needs the map's geographic origin \
                 ({\"lat_deg\": …, \"lon_deg\": …}), or units given in degrees",
            );
        }
        let (Some((mission, origin)), true) = (placed, errors.is_empty()) else {
            return Err(errors);
        };
        clear_start(&mission)?;
        let actions = per_uav_budget(actions, mission.scenario().uavs.len());
        Ok(CheckedPlan {
            plan_id: plan_id(&self.canonical(&mission, origin, start), model.sha256),
            mission,
            actions,
            place: Placement {
                origin,
                start,
                altitudes_m,
            },
            uncertainty,
            omit: self.omit.clone().unwrap_or_default(),
        })
    }

    /// The request in its canonical form, which the plan id hashes: the id of a plan
    /// asked in degrees is the id of the same plan asked in the km they convert to,
    /// with the origin that converts them (one plan, one id); a state's times on their
    /// whole steps.
    fn canonical(
        &self,
        mission: &Mission,
        origin: Option<GeoOrigin>,
        start: Option<StartTime>,
    ) -> PlanRequest {
        let mut canonical = self.clone();
        let dt_s = mission.scenario().dt_s;
        canonical.state = self
            .state
            .as_ref()
            .map(|s| s.in_km(mission.situation(), dt_s));
        if canonical.state.is_none() {
            canonical.situation = self
                .situation
                .as_ref()
                .map(|s| s.in_km(mission.situation()));
        }
        // No buffer asked is the same plan as a buffer of 0.
        canonical.clearance_km = self.clearance_km.filter(|c| *c != 0.0);
        canonical.origin = origin.map(Into::into);
        canonical.start_time = start.map(|t| t.at(0.0));
        canonical
    }

    /// The mission the request describes — a start (`situation`) or a mission under
    /// way (`state`), exactly one — with units in degrees placed on the map once; an
    /// origin they imply is the plan's origin from then on. The default origin's
    /// failure belongs to `origin`, every other to the unit's field.
    fn mission(
        &self,
        template: Scenario,
        origin: Option<GeoOrigin>,
        package: &PackageLimits,
        errors: &mut FieldErrors,
    ) -> Option<(Mission, Option<GeoOrigin>)> {
        let units = match (&self.situation, &self.state) {
            (Some(s), None) => Units {
                under: "situation",
                uavs: s.uavs.iter().map(|u| u.spec).collect(),
                sams: s.sams.iter().map(|m| m.spec).collect(),
                map_size_km: s.map_size_km,
                live_sams: s.sams.len(),
            },
            (None, Some(s)) => Units {
                under: "state",
                uavs: s.uavs.iter().map(|u| u.spec()).collect(),
                sams: s.sams.iter().map(|m| m.spec()).collect(),
                map_size_km: s.map_size_km,
                live_sams: s.sams.iter().filter(|m| m.alive.unwrap_or(true)).count(),
            },
            _ => Units {
                under: "situation",
                uavs: Vec::new(),
                sams: Vec::new(),
                map_size_km: None,
                live_sams: 0,
            },
        };
        let scenario = if self.situation.is_none() && self.state.is_none() {
            template
        } else {
            mission_scenario(&template, &units, package, errors)?
        };
        let mut misplaced = |e: FieldErrors, under: &str| {
            let (o, units) = origin_apart(e);
            errors.extend(o);
            errors.extend(units.under(under));
        };
        match (&self.situation, &self.state) {
            (Some(situation), None) => {
                let (situation, origin) = situation
                    .to_map(origin, scenario.map_size_km)
                    .map_err(|e| misplaced(e, "situation"))
                    .ok()?;
                Mission::new(scenario, situation)
                    .map_err(|e| misplaced(e, "situation"))
                    .ok()
                    .map(|m| (m, origin))
            }
            (None, Some(state)) => {
                let (now, origin) = state
                    .to_underway(origin, &scenario)
                    .map_err(|e| misplaced(e, "state"))
                    .ok()?;
                Mission::resume(scenario, &now)
                    .map_err(|e| misplaced(e, "state"))
                    .ok()
                    .map(|m| (m, origin))
            }
            (Some(_), Some(_)) => {
                errors.push(
                    "state",
                    "give `situation` (a plan from t = 0) or `state` (the rest of a mission \
                     under way), not both",
                );
                None
            }
            (None, None) => {
                errors.push(
                    "situation",
                    "give `situation` (where the units start) or `state` (a mission under way)",
                );
                None
            }
        }
    }

    /// With `deterministic: false`, the noise of the model's policy and its seed.
    fn sampled(&self, model: &ModelFacts, errors: &mut FieldErrors) -> Option<(Vec<f32>, u64)> {
        let seed = seed("seed", self.seed, errors);
        if self.deterministic.unwrap_or(true) {
            return None;
        }
        let std = match model.log_std {
            Some(log_std) => log_std.iter().map(|l| l.exp()).collect(),
            None => {
                errors.push(
                    "deterministic",
                    format!(
                        "model `{}` records no policy standard deviation; only deterministic plans",
                        model.name
                    ),
                );
                Vec::new()
            }
        };
        Some((std, seed))
    }

    /// The search asked for (every field checked, also for a sampled plan, which then
    /// does not search).
    fn search_options(
        &self,
        limits: &Limits,
        sampled: bool,
        errors: &mut FieldErrors,
    ) -> SearchOptions {
        let d = SearchOptions::default();
        let s = self.search.unwrap_or_default();
        if sampled && s.mode.is_some_and(|m| m != SearchMode::None) {
            errors.push(
                "search.mode",
                "a search flies the policy's mean: give `deterministic: true`, or \
                 `search.mode: none`",
            );
        }
        let temperature = match s.temperature {
            Some(t) if !(t > 0.0 && t <= 20.0) => {
                errors.push(
                    "search.temperature",
                    format!("must be above 0 and at most 20 (got {t})"),
                );
                d.temperature
            }
            Some(t) => t as f32,
            None => d.temperature,
        };
        SearchOptions {
            mode: s.mode.unwrap_or(d.mode),
            candidates: count(
                "search.candidates",
                s.candidates,
                d.candidates as u32,
                limits.candidates,
                errors,
            ),
            iterations: count(
                "search.iterations",
                s.iterations,
                d.iterations as u32,
                limits.iterations,
                errors,
            ),
            seed: seed("search.seed", s.seed, errors),
            temperature,
            prior: Prior::Policy,
            step_budget: limits.search_steps,
            robust: None,
        }
    }

    fn uncertainty(&self, limits: &Limits, errors: &mut FieldErrors) -> Option<Uncertainty> {
        let u = self.uncertainty?;
        for (field, v) in [
            ("uncertainty.sam_pos_std_km", u.sam_pos_std_km),
            ("uncertainty.uav_pos_std_km", u.uav_pos_std_km),
        ] {
            if !(0.0..=20.0).contains(&v) {
                errors.push(field, format!("must be between 0 and 20 km (got {v})"));
            }
        }
        Some(Uncertainty {
            sam_pos_std_km: u.sam_pos_std_km,
            uav_pos_std_km: u.uav_pos_std_km,
            samples: count("uncertainty.samples", u.samples, 64, limits.samples, errors),
            seed: seed("uncertainty.seed", u.seed, errors),
        })
    }
}

/// The search's step budget in a paper scenario's steps (two UAVs): a package of `n`
/// UAVs costs about `n / 2` times as much per step, so it gets `2 / n` of the steps,
/// and a search's work, not its step count, stays bounded (still a function of the
/// request alone).
fn per_uav_budget(actions: Actions, n: usize) -> Actions {
    match actions {
        Actions::Mean(mut o) if n > 2 => {
            o.step_budget = o.step_budget.map(|b| (b * 2 / n as u64).max(1));
            Actions::Mean(o)
        }
        a => a,
    }
}

/// A number in `1..=max`, or the error saying so.
fn count(field: &str, v: Option<u32>, default: u32, max: u32, errors: &mut FieldErrors) -> usize {
    match v {
        Some(n) if n == 0 || n > max => {
            errors.push(field, format!("must be between 1 and {max} (got {n})"));
            default as usize
        }
        Some(n) => n as usize,
        None => default.min(max) as usize,
    }
}

/// A seed in `0..=i64::MAX` (what every JSON client can write exactly), default 0.
fn seed(field: &str, v: Option<u64>, errors: &mut FieldErrors) -> u64 {
    if v.is_some_and(|s| s > i64::MAX as u64) {
        errors.push(field, format!("must be between 0 and {}", i64::MAX));
    }
    v.unwrap_or(0)
}

impl PlanRequest {
    /// The safety buffer asked for, km (0 when none; a bad one is named).
    fn clearance(&self, errors: &mut FieldErrors) -> f64 {
        match self.clearance_km {
            Some(c) if !(0.0..=MAX_CLEARANCE_KM).contains(&c) => {
                errors.push(
                    "clearance_km",
                    format!("must be between 0 and {MAX_CLEARANCE_KM} km (got {c})"),
                );
                0.0
            }
            Some(c) => c,
            None => 0.0,
        }
    }
}

/// A mission that can keep its clearance from the start: none whose fighter or jammer
/// is already inside the buffer of a ready SAM (its first step would fail
/// `too_close`), named under `clearance_km`.
fn clear_start(mission: &Mission) -> Result<(), FieldErrors> {
    let (env, _, _) = Env::start(mission);
    let (sc, st) = (env.scenario(), env.state());
    let Some(Failure::TooClose { uav, by_sam }) = too_close(sc, st, &StepStart::of(st)) else {
        return Ok(());
    };
    let (s, spec) = (&st.sams[by_sam], &sc.sams[by_sam]);
    let mut errors = FieldErrors::new();
    errors.push(
        "clearance_km",
        format!(
            "uavs[{uav}] is {:.2} km from sams[{by_sam}] at the start, inside its {} km range \
         and the {} km clearance: no plan can keep it",
            (st.uavs[uav].pos - s.pos).norm(),
            s.current_range(spec),
            sc.clearance_km
        ),
    );
    Err(errors)
}
