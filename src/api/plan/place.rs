//! Units placed on the map: a situation's or a mission under way's positions, given in
//! km or degrees, turned into map km once, with the origin that places them; a state's
//! times turned into whole steps. Errors name the field as the client wrote it.

use std::f64::consts::TAU;

use super::request::{
    AltitudeDto, MissionStateDto, SituationDto, UavStateDto, UnitPosition, DEFAULT_ALTITUDE_M,
    MAX_ALTITUDE_M, MIN_ALTITUDE_M,
};
use crate::fields::FieldErrors;
use crate::geo::GeoOrigin;
use crate::sim::situation::{SamNow, UavNow, Underway};
use crate::sim::{Scenario, Situation};

/// A whole number of steps of `dt_s` in `t_s`, or why not.
/// `t_s` on its whole step of `dt_s` when it is one (as the check reads it), else as is.
fn snapped(t_s: f64, dt_s: f64) -> f64 {
    whole_steps(t_s, dt_s).map_or(t_s, |k| f64::from(k) * dt_s)
}

fn whole_steps(t_s: f64, dt_s: f64) -> Result<u32, String> {
    let k = (t_s / dt_s).round();
    if !t_s.is_finite()
        || t_s < 0.0
        || (k * dt_s - t_s).abs() > 1e-6 * t_s.max(1.0)
        || k > u32::MAX as f64
    {
        return Err(format!(
            "must be a whole number of {dt_s} s steps, at least 0 (got {t_s})"
        ));
    }
    Ok(k as u32)
}

/// A placement's errors split into the default origin's (the field `origin`, when
/// units in degrees are too near a pole for one) and the units' own: the one rule by
/// which the first belongs to `origin` and the rest under the unit's path.
pub fn origin_apart(e: FieldErrors) -> (FieldErrors, FieldErrors) {
    let (o, units): (Vec<_>, Vec<_>) = e.into_iter().partition(|f| f.field == "origin");
    (FieldErrors::from_iter(o), FieldErrors::from_iter(units))
}

impl UavStateDto {
    /// This UAV's state now (its position filled in later), its fields checked under
    /// `at` (`uavs[0]`): heading given one way only, and under flight limits heading
    /// and speed given at all.
    fn now(&self, at: &str, limited: bool, errors: &mut FieldErrors) -> UavNow {
        let heading_rad = match (self.heading_compass_deg, self.heading_math_rad) {
            (Some(_), Some(_)) => {
                errors.push(
                    format!("{at}.heading_compass_deg"),
                    "give heading_compass_deg or heading_math_rad, not both",
                );
                0.0
            }
            (Some(c), None) if !(-360.0..=360.0).contains(&c) => {
                errors.push(
                    format!("{at}.heading_compass_deg"),
                    format!("must be compass degrees from -360 to 360 (got {c})"),
                );
                0.0
            }
            (Some(c), None) => crate::sim::action::wrap_pi((90.0 - c).to_radians()),
            (None, Some(r)) if !(-TAU..=TAU).contains(&r) => {
                errors.push(
                    format!("{at}.heading_math_rad"),
                    format!("must be radians from -2π to 2π (got {r})"),
                );
                0.0
            }
            (None, Some(r)) => r,
            (None, None) => {
                if limited {
                    errors.push(
                        format!("{at}.heading_compass_deg"),
                        "a UAV under flight limits needs its heading \
                         (heading_compass_deg or heading_math_rad; a lost one \
                         the heading it last flew)",
                    );
                }
                0.0
            }
        };
        let speed_mps = self.speed_mps.unwrap_or_else(|| {
            if limited {
                errors.push(
                    format!("{at}.speed_mps"),
                    "a UAV under flight limits needs its speed (a lost one the \
                     speed it last flew)",
                );
            }
            0.0
        });
        UavNow {
            pos: [0.0; 2],
            heading_rad,
            speed_mps,
            alive: self.alive.unwrap_or(true),
            weapons: self.weapons,
        }
    }
}

impl MissionStateDto {
    /// The positions as a situation on the wire (converted like a start's).
    fn positions(&self) -> SituationDto {
        SituationDto {
            uavs: self.uavs.iter().map(|u| u.position.into()).collect(),
            sams: self.sams.iter().map(|s| s.position.into()).collect(),
            map_size_km: self.map_size_km,
        }
    }

    /// The same state in its canonical form: every position in map km, and every time
    /// on its whole step of `dt_s` (the check accepts `t_s` 80.00001 as step 20, so it
    /// names the plan of 80).
    pub fn in_km(&self, s: &Situation, dt_s: f64) -> MissionStateDto {
        let mut out = self.clone();
        out.t_s = snapped(out.t_s, dt_s);
        for m in &mut out.sams {
            m.cooldown_s = m.cooldown_s.map(|t| snapped(t, dt_s));
        }
        for (u, p) in out.uavs.iter_mut().zip(&s.uavs) {
            u.position = (*p).into();
        }
        for (m, p) in out.sams.iter_mut().zip(&s.sams) {
            m.position = (*p).into();
        }
        out
    }

    /// The mission under way in the domain's terms, with the origin that places it (as
    /// [`SituationDto::to_map`]); errors name the field as the client wrote it
    /// (`uavs[0].position.lat_deg`, `uavs[1].heading_compass_deg`).
    pub fn to_underway(
        &self,
        origin: Option<GeoOrigin>,
        scenario: &Scenario,
    ) -> Result<(Underway, Option<GeoOrigin>), FieldErrors> {
        let mut errors = FieldErrors::new();
        let placed = self
            .positions()
            .to_map(origin, scenario.map_size_km)
            .map_err(|e| {
                let (o, units) = origin_apart(e);
                errors.extend(o);
                errors.extend(FieldErrors::from_iter(units.into_iter().map(|mut f| {
                    // `uavs[0]…` is `uavs[0].position…` here.
                    if let Some(end) = f.field.find(']') {
                        f.field.insert_str(end + 1, ".position");
                    }
                    f
                })));
            })
            .ok();
        let dt = scenario.dt_s;
        let step = whole_steps(self.t_s, dt)
            .map_err(|m| errors.push("t_s", m))
            .unwrap_or(0);
        let limited = scenario.flight.is_some();
        let uavs: Vec<UavNow> = (self.uavs.iter().enumerate())
            .map(|(i, u)| u.now(&format!("uavs[{i}]"), limited, &mut errors))
            .collect();
        let sams: Vec<SamNow> = (self.sams.iter().enumerate())
            .map(|(j, s)| SamNow {
                pos: [0.0; 2],
                alive: s.alive.unwrap_or(true),
                cooldown_steps: whole_steps(s.cooldown_s.unwrap_or(0.0), dt)
                    .map_err(|m| errors.push(format!("sams[{j}].cooldown_s"), m))
                    .unwrap_or(0),
            })
            .collect();
        let Some((situation, origin)) = placed else {
            return Err(errors);
        };
        let mut now = Underway { step, uavs, sams };
        for (u, p) in now.uavs.iter_mut().zip(&situation.uavs) {
            u.pos = *p;
        }
        for (s, p) in now.sams.iter_mut().zip(&situation.sams) {
            s.pos = *p;
        }
        if !errors.is_empty() {
            // Every bad field at once: the state's own checks too (those of the time
            // aside, if the time itself is bad).
            let bad_time = errors.iter().any(|e| e.field == "t_s");
            if bad_time {
                now.step = 1;
            }
            let more = now.problems(scenario).into_iter().filter(|e| {
                let known = errors.iter().any(|f| f.field == e.field);
                let time = bad_time && e.field == "t_s";
                !known && !time
            });
            errors.extend(FieldErrors::from_iter(more.collect::<Vec<_>>()));
        }
        errors.or_ok((now, origin))
    }
}

impl SituationDto {
    fn units(&self) -> impl Iterator<Item = (String, &UnitPosition)> {
        let uavs = self
            .uavs
            .iter()
            .enumerate()
            .map(|(i, u)| (format!("uavs[{i}]"), &u.position));
        let sams = self
            .sams
            .iter()
            .enumerate()
            .map(|(j, s)| (format!("sams[{j}]"), &s.position));
        uavs.chain(sams)
    }

    /// The situation on the map, km, and the origin that places it on the Earth:
    /// `origin` if given; else, when any unit is given in degrees, the default of
    /// [`GeoOrigin::around`] those units; else none. Errors name the unit's field in
    /// the unit the client used (`uavs[0].lat_deg`, or `uavs[0]` for a unit in degrees
    /// that falls off the map).
    pub fn to_map(
        &self,
        origin: Option<GeoOrigin>,
        map_size_km: f64,
    ) -> Result<(Situation, Option<GeoOrigin>), FieldErrors> {
        let mut errors = FieldErrors::new();
        let mut geo = Vec::new();
        for (field, p) in self.units() {
            if let UnitPosition::Geo(g) = p {
                let e = crate::geo::check_lat_lon(g.lat_deg, g.lon_deg);
                if e.is_empty() {
                    geo.push((g.lat_deg, g.lon_deg));
                }
                errors.extend(e.under(&field));
            }
        }
        let origin = match origin {
            Some(o) => Some(o),
            None if geo.is_empty() => None,
            None => {
                let o = GeoOrigin::around(&geo, map_size_km);
                if o.is_none() && errors.is_empty() {
                    errors.push(
                        "origin",
                        "these units are too near a pole for the default origin: give one",
                    );
                }
                o
            }
        };
        if !errors.is_empty() {
            return Err(errors);
        }
        let place = |field: String, p: &UnitPosition, errors: &mut FieldErrors| match (p, origin) {
            (UnitPosition::Km(k), _) => [k.x_km, k.y_km],
            (UnitPosition::Geo(g), Some(o)) => {
                let m = o.to_map(g.lat_deg, g.lon_deg);
                let l = map_size_km;
                if !(0.0..=l).contains(&m[0]) || !(0.0..=l).contains(&m[1]) {
                    errors.push(
                        field,
                        format!(
                            "({}°, {}°) is at ({:.2}, {:.2}) km from the origin ({}°, {}°), \
                             outside the map [0, {l}]²",
                            g.lat_deg,
                            g.lon_deg,
                            m[0],
                            m[1],
                            o.lat_deg(),
                            o.lon_deg()
                        ),
                    );
                }
                m
            }
            (UnitPosition::Geo(_), None) => [f64::NAN, f64::NAN],
        };
        let uavs = (self.uavs.iter().enumerate())
            .map(|(i, u)| place(format!("uavs[{i}]"), &u.position, &mut errors))
            .collect();
        let sams = (self.sams.iter().enumerate())
            .map(|(j, s)| place(format!("sams[{j}]"), &s.position, &mut errors))
            .collect();
        errors.or_ok((Situation { uavs, sams }, origin))
    }
}

impl AltitudeDto {
    /// The altitude of each of `n` UAVs, checked: finite, in (0, 20 000] m, one per UAV.
    pub fn per_uav(a: Option<&AltitudeDto>, n: usize) -> Result<Vec<f64>, FieldErrors> {
        let mut errors = FieldErrors::new();
        let v = match a {
            None => vec![DEFAULT_ALTITUDE_M; n],
            Some(AltitudeDto::All(h)) => vec![*h; n],
            Some(AltitudeDto::PerUav(v)) => {
                if v.len() != n {
                    errors.push(
                        "altitude_m",
                        format!("needs one altitude per UAV ({n}), got {}", v.len()),
                    );
                }
                v.clone()
            }
        };
        let per_uav = matches!(a, Some(AltitudeDto::PerUav(_)));
        for (i, h) in v.iter().enumerate() {
            if !(h.is_finite() && (MIN_ALTITUDE_M..=MAX_ALTITUDE_M).contains(h)) {
                let field = if per_uav {
                    format!("altitude_m[{i}]")
                } else {
                    "altitude_m".to_string()
                };
                errors.push(
                    field,
                    format!("must be between {MIN_ALTITUDE_M} and {MAX_ALTITUDE_M} m above the start (got {h})"),
                );
                if !per_uav {
                    break;
                }
            }
        }
        errors.or_ok(v)
    }
}
