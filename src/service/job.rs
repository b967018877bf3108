//! A planning job: a `POST /plan` request turned, in one place, into the domain's
//! terms — which model, which mission (the situation checked against the model's
//! scenario exactly once), which actions, which origin — with every bad field of the
//! request reported at once.

use std::sync::Arc;

use super::error::ApiError;
use super::negotiate::AnswerForm;
use super::state::AppState;
use crate::api::plan::SituationDto;
use crate::api::plan::{plan_id, AltitudeDto, Placement, PlanRequest, SearchModeDto};
use crate::fields::FieldErrors;
use crate::geo::{GeoOrigin, StartTime};
use crate::planner::robust::Uncertainty;
use crate::planner::search::{Prior, SearchMode, SearchOptions};
use crate::policy::OnnxPolicy;
use crate::sim::Mission;

/// How the policy's actions are taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Actions {
    /// The policy's mean.
    Deterministic,
    /// Sampled from the policy's Gaussian with this seed.
    Sampled {
        /// Seed of the noise.
        seed: u64,
    },
}

/// A checked planning request, ready to run.
pub struct PlanJob {
    /// Hash of the request and the model (see [`plan_id`]).
    pub plan_id: String,
    /// The model that plans.
    pub policy: Arc<OnnxPolicy>,
    /// The model's scenario (with the request's step cap) and the checked start.
    pub mission: Mission,
    /// Mean or sampled actions.
    pub actions: Actions,
    /// Where the map is on the Earth (the request's origin, or the default for units
    /// given in degrees), when the mission starts, and each UAV's altitude.
    pub place: Placement,
    /// How to search.
    pub search: SearchOptions,
    /// Estimate the plan's success under this uncertainty, if asked.
    pub uncertainty: Option<Uncertainty>,
}

impl PlanJob {
    /// Resolves the model and checks every field of `req` for an answer of `form`:
    /// 404 for an unknown model or scenario, else 422 naming every bad field at once.
    pub fn new(state: &AppState, req: &PlanRequest, form: AnswerForm) -> Result<PlanJob, ApiError> {
        let Some(policy) = state
            .registry
            .resolve(req.model.as_deref(), req.scenario.as_deref())?
        else {
            let mut e = FieldErrors::new();
            e.push("scenario", "give `scenario` or `model`");
            return Err(e.into());
        };
        if let Some(s) = &req.scenario {
            policy.meta().expect_scenario(s).map_err(|m| {
                let mut e = FieldErrors::new();
                e.push("model", m);
                e
            })?;
        }
        let mut errors = FieldErrors::new();
        let mut scenario = policy.scenario().clone();
        if let Some(m) = req.max_steps {
            if m == 0 || m > state.max_steps {
                errors.push(
                    "max_steps",
                    format!("must be between 1 and {} (got {m})", state.max_steps),
                );
            } else {
                scenario.max_steps = m;
            }
        }
        let actions = actions(req, &policy, &mut errors);
        let origin = origin(req, &mut errors);
        let start = req.start_time.as_deref().and_then(|t| {
            StartTime::parse(t)
                .map_err(|m| errors.push("start_time", m))
                .ok()
        });
        let altitudes_m = AltitudeDto::per_uav(req.altitude_m.as_ref(), scenario.uavs.len())
            .map_err(|e| errors.extend(e))
            .unwrap_or_default();
        let mut search = search(req, state, actions, &mut errors);
        let uncertainty = uncertainty(req, state, &mut errors);
        if search.mode == SearchMode::Best {
            // `best` under uncertainty ranks its candidates by their estimated success.
            search.robust = uncertainty.clone();
        }
        // Units in degrees become map km here, once; an origin they imply is the
        // plan's origin from now on.
        let mut origin = origin;
        // The default origin's failure belongs to `origin`, the rest to the units.
        let mut misplaced = |e: FieldErrors, under: &str| {
            let (o, units): (Vec<_>, Vec<_>) = e.into_iter().partition(|f| f.field == "origin");
            errors.extend(FieldErrors::from_iter(o));
            errors.extend(FieldErrors::from_iter(units).under(under));
        };
        let mission = match (&req.situation, &req.state) {
            (Some(situation), None) => match situation.to_map(origin, scenario.map_size_km) {
                Ok((situation, o)) => {
                    origin = o;
                    Mission::new(scenario, situation)
                        .map_err(|e| misplaced(e, "situation"))
                        .ok()
                }
                Err(e) => {
                    misplaced(e, "situation");
                    None
                }
            },
            (None, Some(state)) => match state.to_underway(origin, &scenario) {
                Ok((now, o)) => {
                    origin = o;
                    Mission::resume(scenario, &now)
                        .map_err(|e| misplaced(e, "state"))
                        .ok()
                }
                Err(e) => {
                    misplaced(e, "state");
                    None
                }
            },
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
        };
        if form.needs_origin() && origin.is_none() && errors.is_empty() {
            errors.push(
                "origin",
                "this output needs the map's geographic origin \
                 ({\"lat_deg\": …, \"lon_deg\": …}), or units given in degrees",
            );
        }
        let (Some(mission), true) = (mission, errors.is_empty()) else {
            return Err(errors.into());
        };
        // The id of a plan asked in degrees is the id of the same plan asked in the km
        // they convert to, with the origin that converts them: one plan, one id.
        let mut canonical = req.clone();
        if let Some(state) = &req.state {
            canonical.state = Some(state.in_km(mission.situation()));
        } else {
            canonical.situation = Some(SituationDto::from(mission.situation()));
        }
        canonical.origin = origin.map(Into::into);
        canonical.start_time = start.map(|t| t.at(0.0));
        let plan_id = plan_id(&canonical, policy.sha256());
        tracing::Span::current().record("plan_id", plan_id.as_str());
        Ok(PlanJob {
            plan_id,
            policy,
            mission,
            actions,
            place: Placement {
                origin,
                start,
                altitudes_m,
            },
            search,
            uncertainty,
        })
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

fn seed(field: &str, v: Option<u64>, errors: &mut FieldErrors) -> u64 {
    if v.is_some_and(|s| s > i64::MAX as u64) {
        errors.push(field, format!("must be between 0 and {}", i64::MAX));
    }
    v.unwrap_or(0)
}

fn search(
    req: &PlanRequest,
    state: &AppState,
    actions: Actions,
    errors: &mut FieldErrors,
) -> SearchOptions {
    let lim = state.search_limits;
    let d = SearchOptions::default();
    let s = req.search.unwrap_or_default();
    let mode = match (s.mode, actions) {
        (Some(m), Actions::Sampled { .. }) if m != SearchModeDto::None => {
            errors.push(
                "search.mode",
                "a search flies the policy's mean: give `deterministic: true`, or `search.mode: none`",
            );
            SearchMode::None
        }
        (_, Actions::Sampled { .. }) => SearchMode::None,
        (m, Actions::Deterministic) => m.map_or(d.mode, Into::into),
    };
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
        mode,
        candidates: count(
            "search.candidates",
            s.candidates,
            d.candidates as u32,
            lim.candidates,
            errors,
        ),
        iterations: count(
            "search.iterations",
            s.iterations,
            d.iterations as u32,
            lim.iterations,
            errors,
        ),
        seed: seed("search.seed", s.seed, errors),
        temperature,
        prior: Prior::Policy,
        time_limit: Some(lim.time_limit),
        robust: None,
    }
}

fn uncertainty(
    req: &PlanRequest,
    state: &AppState,
    errors: &mut FieldErrors,
) -> Option<Uncertainty> {
    let u = req.uncertainty?;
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
        samples: count(
            "uncertainty.samples",
            u.samples,
            64,
            state.search_limits.samples,
            errors,
        ),
        seed: seed("uncertainty.seed", u.seed, errors),
    })
}

fn actions(req: &PlanRequest, policy: &OnnxPolicy, errors: &mut FieldErrors) -> Actions {
    if req.seed.is_some_and(|s| s > i64::MAX as u64) {
        errors.push("seed", format!("must be between 0 and {}", i64::MAX));
    }
    if req.deterministic.unwrap_or(true) {
        return Actions::Deterministic;
    }
    if policy.meta().log_std.is_none() {
        errors.push(
            "deterministic",
            format!(
                "model `{}` records no policy standard deviation; only deterministic plans",
                policy.meta().model_name
            ),
        );
    }
    Actions::Sampled {
        seed: req.seed.unwrap_or(0),
    }
}

fn origin(req: &PlanRequest, errors: &mut FieldErrors) -> Option<GeoOrigin> {
    req.origin.and_then(|o| {
        GeoOrigin::new(o.lat_deg, o.lon_deg)
            .map_err(|e| errors.extend(e.under("origin")))
            .ok()
    })
}
