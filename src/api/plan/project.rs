//! A plan projected into its answer: decisions, trajectory, events with where they
//! happened, waypoints, placed on the Earth and the clock by a [`Placement`].

use super::answer::{
    CommandDto, DecisionDto, EventDto, ModelRef, Name, Placed, PlanResponse, RouteDto, TrackDto,
    TrackPoint, Waypoint, PLAN_SCHEMA_VERSION,
};
use super::package_answer::PackageDto;
use super::request::{AnswerPart, DEFAULT_ALTITUDE_M};
use crate::geo::{GeoOrigin, StartTime};
use crate::planner::geometry::{event_position, waypoints, ACCEPTANCE_RADIUS_M, ROUTE_FIDELITY_M};
use crate::planner::search::Searched;
use crate::planner::Plan;
use crate::sim::{Family, Mission};

/// Where and when a plan happens: what turns its km and seconds into degrees and
/// clock times, and each UAV's altitude.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Placement {
    /// The map's (0, 0) corner on the Earth.
    pub origin: Option<GeoOrigin>,
    /// The mission's start on the clock.
    pub start: Option<StartTime>,
    /// Each UAV's altitude, m above its start (default [`DEFAULT_ALTITUDE_M`]).
    pub altitudes_m: Vec<f64>,
}

impl Placement {
    /// Latitude and longitude of a map point, when there is an origin.
    pub fn lat_lon(&self, p: [f64; 2]) -> (Option<f64>, Option<f64>) {
        match self.origin {
            Some(o) => {
                let [lon, lat] = o.position(p);
                (Some(lat), Some(lon))
            }
            None => (None, None),
        }
    }

    /// Where map point `p` is on the Earth and mission time `t_s` on the clock, as far
    /// as the plan is placed.
    pub fn placed(&self, p: [f64; 2], t_s: f64) -> Placed {
        let (lat_deg, lon_deg) = self.lat_lon(p);
        Placed {
            lat_deg,
            lon_deg,
            time: self.time(t_s),
        }
    }

    /// The clock time `t_s` after the start, when there is a start.
    pub fn time(&self, t_s: f64) -> Option<String> {
        self.start.map(|s| s.at(t_s))
    }

    /// UAV `uav`'s altitude, m.
    pub fn altitude_m(&self, uav: usize) -> f64 {
        self.altitudes_m
            .get(uav)
            .copied()
            .unwrap_or(DEFAULT_ALTITUDE_M)
    }
}

impl PlanResponse {
    /// The answer for `plan` of `mission`, every part included, placed on the Earth
    /// and the clock by `place`.
    pub fn new(
        plan_id: String,
        mission: &Mission,
        model: ModelRef,
        deterministic: bool,
        searched: &Searched,
        place: &Placement,
    ) -> PlanResponse {
        Self::without(plan_id, mission, model, deterministic, searched, place, &[])
    }

    /// The answer with the parts in `omit` left empty (they are not even built).
    pub fn without(
        plan_id: String,
        mission: &Mission,
        model: ModelRef,
        deterministic: bool,
        searched: &Searched,
        place: &Placement,
        omit: &[AnswerPart],
    ) -> PlanResponse {
        // An omitted part is empty, and never built.
        fn part<T>(p: AnswerPart, omit: &[AnswerPart], build: impl FnOnce() -> Vec<T>) -> Vec<T> {
            if omit.contains(&p) {
                Vec::new()
            } else {
                build()
            }
        }
        let plan = &searched.plan;
        let roles = Roles(mission);
        PlanResponse {
            schema_version: PLAN_SCHEMA_VERSION,
            plan_id,
            scenario: mission.scenario().name.clone(),
            model,
            deterministic,
            outcome: (&plan.outcome).into(),
            steps: plan.steps,
            dt_s: plan.dt_s,
            mission_time_s: plan.mission_time_s,
            start_t_s: plan.time_at(0),
            origin: place.origin.map(Into::into),
            start_time: place.time(0.0),
            decisions: part(AnswerPart::Decisions, omit, || {
                decisions(plan, &roles, place)
            }),
            trajectory: part(AnswerPart::Trajectory, omit, || {
                trajectory(plan, &roles, place)
            }),
            events: part(AnswerPart::Events, omit, || events(mission, plan, place)),
            waypoints: part(AnswerPart::Waypoints, omit, || routes(plan, &roles, place)),
            search: (&searched.report).into(),
            robustness: None,
            package: (mission.scenario().family == Family::Strike)
                .then(|| PackageDto::new(mission.scenario(), plan)),
        }
    }
}

/// The role name of each UAV.
struct Roles<'a>(&'a Mission);

impl Roles<'_> {
    fn of(&self, uav: usize) -> Name {
        Name::Borrowed(self.0.scenario().uavs[uav].role.as_str())
    }
}

fn decisions(plan: &Plan, roles: &Roles, place: &Placement) -> Vec<DecisionDto> {
    plan.decisions
        .iter()
        .enumerate()
        .map(|(k, d)| DecisionDto {
            step: d.step,
            t_s: d.t_start_s,
            time: place.time(d.t_start_s),
            commands: d
                .commands
                .iter()
                .map(|c| {
                    let (lat_deg, lon_deg) = match place.origin {
                        Some(_) => place.lat_lon(plan.tracks[c.uav][k]),
                        None => (None, None),
                    };
                    CommandDto {
                        uav: c.uav,
                        role: roles.of(c.uav),
                        heading_compass_deg: c.heading_compass_deg,
                        heading_math_rad: c.heading_math_rad,
                        speed_mps: c.speed_mps,
                        lat_deg,
                        lon_deg,
                    }
                })
                .collect(),
        })
        .collect()
}

fn trajectory(plan: &Plan, roles: &Roles, place: &Placement) -> Vec<TrackDto> {
    plan.tracks
        .iter()
        .enumerate()
        .map(|(i, t)| TrackDto {
            uav: i,
            role: roles.of(i),
            points: t
                .iter()
                .enumerate()
                .map(|(k, p)| TrackPoint {
                    t_s: plan.time_at(k),
                    x_km: p[0],
                    y_km: p[1],
                    placed: place.placed(*p, plan.time_at(k)),
                })
                .collect(),
        })
        .collect()
}

fn events(mission: &Mission, plan: &Plan, place: &Placement) -> Vec<EventDto> {
    plan.events
        .iter()
        .map(|e| {
            let p = event_position(mission, plan, e);
            EventDto {
                step: e.step,
                t_s: e.time_s,
                kind: Name::Borrowed(e.kind.name()),
                caption: e.kind.caption(mission.scenario()).to_string(),
                label: e.kind.label(mission.scenario()),
                milestone: e.kind.is_milestone(),
                sam: e.kind.sam(),
                uav: e.kind.uav(),
                x_km: p[0],
                y_km: p[1],
                placed: place.placed(p, e.time_s),
            }
        })
        .collect()
}

fn routes(plan: &Plan, roles: &Roles, place: &Placement) -> Vec<RouteDto> {
    (0..plan.tracks.len())
        .map(|i| RouteDto {
            uav: i,
            role: roles.of(i),
            altitude_m: place.altitude_m(i),
            acceptance_radius_m: ACCEPTANCE_RADIUS_M,
            fidelity_m: ROUTE_FIDELITY_M,
            waypoints: waypoints(plan, i)
                .into_iter()
                .map(|w| Waypoint {
                    t_s: w.t_s,
                    x_km: w.pos_km[0],
                    y_km: w.pos_km[1],
                    speed_mps: w.speed_mps,
                    placed: place.placed(w.pos_km, w.t_s),
                })
                .collect(),
        })
        .collect()
}
