//! The units as a request and an answer write them: each UAV's start with its `role`
//! and overrides, flat beside its position; each SAM's with its ranges and
//! re-engagement; a situation of a scenario written back in those terms
//! ([`SituationDto::of`]).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::sim::package::STRIKE_MAP_KM;
use crate::sim::{Family, Scenario, Situation, UavRole};

/// A position on the map, km (x east, y north; the map is [0, 100]² in the paper's
/// scenarios, [0, map_size_km]² in the `strike` family, at most 500 km a side).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PositionKm {
    /// East, km.
    #[schema(example = 40.0, minimum = 0.0, maximum = 500.0)]
    pub x_km: f64,
    /// North, km.
    #[schema(example = 40.0, minimum = 0.0, maximum = 500.0)]
    pub y_km: f64,
}

impl From<[f64; 2]> for PositionKm {
    fn from(p: [f64; 2]) -> Self {
        PositionKm {
            x_km: p[0],
            y_km: p[1],
        }
    }
}

/// A unit's start, on the map in km or on the Earth in degrees (WGS 84; then the
/// request's `origin`, or the documented default, places it on the map).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum UnitPosition {
    /// On the map, km.
    Km(PositionKm),
    /// On the Earth, degrees.
    Geo(PositionGeo),
}

/// A position on the Earth, degrees (WGS 84).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PositionGeo {
    /// Latitude, degrees north, [-90, 90].
    #[schema(example = 54.75, minimum = -90.0, maximum = 90.0)]
    pub lat_deg: f64,
    /// Longitude, degrees east, [-180, 180].
    #[schema(example = 10.6, minimum = -180.0, maximum = 180.0)]
    pub lon_deg: f64,
}

impl<'de> Deserialize<'de> for UnitPosition {
    /// Either pair, never a mix, with an error that says so (an untagged enum would
    /// only say that nothing matched).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Any {
            x_km: Option<f64>,
            y_km: Option<f64>,
            lat_deg: Option<f64>,
            lon_deg: Option<f64>,
        }
        let a = Any::deserialize(d)?;
        match (a.x_km, a.y_km, a.lat_deg, a.lon_deg) {
            (Some(x_km), Some(y_km), None, None) => Ok(UnitPosition::Km(PositionKm { x_km, y_km })),
            (None, None, Some(lat_deg), Some(lon_deg)) => {
                Ok(UnitPosition::Geo(PositionGeo { lat_deg, lon_deg }))
            }
            _ => Err(serde::de::Error::custom(
                "give either x_km and y_km (map km) or lat_deg and lon_deg (degrees)",
            )),
        }
    }
}

impl From<[f64; 2]> for UnitPosition {
    fn from(p: [f64; 2]) -> Self {
        UnitPosition::Km(p.into())
    }
}

/// What a request says about one UAV besides where it is. Every field is optional;
/// in the `strike` family `role` is required.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct UavSpecDto {
    /// `fighter`, `jammer` or `decoy`. Required in the `strike` family (the package is
    /// what the request lists); in the paper's scenarios, if given, it must be the
    /// role of that slot.
    #[schema(value_type = Option<String>, example = "fighter")]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub role: Option<UavRole>,
    /// A fighter's attack range or a jammer's jam range, km (`strike` only; defaults
    /// 30 and 50; a decoy has none).
    #[schema(example = 30.0, exclusive_minimum = 0.0, maximum = 200.0)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_km: Option<f64>,
    /// Top speed, m/s (`strike` only; default 250; 50 to 400, and under flight limits
    /// at least their start speed).
    #[schema(example = 250.0, minimum = 50.0, maximum = 400.0)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_mps: Option<f64>,
    /// A fighter's weapons (`strike` only; default unlimited; 0 to 20). In a state
    /// under way, the weapons it has left. Once the fighters' weapons are fewer than
    /// the live SAMs the mission fails `out_of_weapons`.
    #[schema(example = 2, minimum = 0, maximum = 20)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weapons: Option<u32>,
}

/// What a request says about one SAM besides where it is (`strike` only).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SamSpecDto {
    /// Its range, km (default 40).
    #[schema(example = 40.0, exclusive_minimum = 0.0, maximum = 200.0)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_km: Option<f64>,
    /// Its range while jammed, km (default 25; above 0, at most `range_km`).
    #[schema(example = 25.0, exclusive_minimum = 0.0, maximum = 200.0)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jammed_range_km: Option<f64>,
    /// How long it cannot fire after firing, s: whole steps (4 s), 4 to 400 (default
    /// 40).
    #[schema(example = 40.0, minimum = 4.0, maximum = 400.0, multiple_of = 4.0)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reengage_s: Option<f64>,
}

/// A UAV's start: its position (km, or degrees) and, flat beside it, its role and
/// overrides (`{"role": "fighter", "x_km": 20, "y_km": 40, "weapons": 2}`). Its
/// OpenAPI schema is [`UavStartSchema`]'s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UavStartDto {
    /// Where it starts.
    #[serde(flatten)]
    pub position: UnitPosition,
    /// What it is.
    #[serde(flatten)]
    pub spec: UavSpecDto,
}

/// A SAM's position (km, or degrees) and, flat beside it, its ranges and
/// re-engagement. Its OpenAPI schema is [`SamStartSchema`]'s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SamStartDto {
    /// Where it stands.
    #[serde(flatten)]
    pub position: UnitPosition,
    /// What it is.
    #[serde(flatten)]
    pub spec: SamSpecDto,
}

/// The OpenAPI schema of a UAV's start as clients write it: one flat object (a
/// position given either as `x_km` and `y_km` or as `lat_deg` and `lon_deg`, never a
/// mix), so that code generators read it as a plain model. Schema only: the server
/// reads [`UavStartDto`].
#[allow(dead_code)]
#[derive(ToSchema)]
#[schema(as = UavStartDto)]
pub struct UavStartSchema {
    /// East, km (with `y_km`).
    x_km: Option<f64>,
    /// North, km (with `x_km`).
    y_km: Option<f64>,
    /// Latitude, degrees (with `lon_deg`).
    lat_deg: Option<f64>,
    /// Longitude, degrees (with `lat_deg`).
    lon_deg: Option<f64>,
    /// Its role and overrides.
    #[serde(flatten)]
    spec: UavSpecDto,
}

/// The OpenAPI schema of a SAM's start as clients write it (as [`UavStartSchema`]).
/// Schema only: the server reads [`SamStartDto`].
#[allow(dead_code)]
#[derive(ToSchema)]
#[schema(as = SamStartDto)]
pub struct SamStartSchema {
    /// East, km (with `y_km`).
    x_km: Option<f64>,
    /// North, km (with `x_km`).
    y_km: Option<f64>,
    /// Latitude, degrees (with `lon_deg`).
    lat_deg: Option<f64>,
    /// Longitude, degrees (with `lat_deg`).
    lon_deg: Option<f64>,
    /// Its ranges and re-engagement.
    #[serde(flatten)]
    spec: SamSpecDto,
}

impl From<UnitPosition> for UavStartDto {
    fn from(position: UnitPosition) -> Self {
        UavStartDto {
            position,
            spec: UavSpecDto::default(),
        }
    }
}

impl From<UnitPosition> for SamStartDto {
    fn from(position: UnitPosition) -> Self {
        SamStartDto {
            position,
            spec: SamSpecDto::default(),
        }
    }
}

/// The position fields of a flat unit, either pair and never a mix.
fn position<E: serde::de::Error>(
    x_km: Option<f64>,
    y_km: Option<f64>,
    lat_deg: Option<f64>,
    lon_deg: Option<f64>,
) -> Result<UnitPosition, E> {
    match (x_km, y_km, lat_deg, lon_deg) {
        (Some(x_km), Some(y_km), None, None) => Ok(UnitPosition::Km(PositionKm { x_km, y_km })),
        (None, None, Some(lat_deg), Some(lon_deg)) => {
            Ok(UnitPosition::Geo(PositionGeo { lat_deg, lon_deg }))
        }
        _ => Err(E::custom(
            "give either x_km and y_km (map km) or lat_deg and lon_deg (degrees)",
        )),
    }
}

impl<'de> Deserialize<'de> for UavStartDto {
    /// Flat: the position's pair and the spec's fields side by side, nothing else.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Any {
            x_km: Option<f64>,
            y_km: Option<f64>,
            lat_deg: Option<f64>,
            lon_deg: Option<f64>,
            role: Option<UavRole>,
            range_km: Option<f64>,
            max_speed_mps: Option<f64>,
            #[serde(default, deserialize_with = "whole")]
            weapons: Option<u32>,
        }
        let a = Any::deserialize(d)?;
        Ok(UavStartDto {
            position: position(a.x_km, a.y_km, a.lat_deg, a.lon_deg)?,
            spec: UavSpecDto {
                role: a.role,
                range_km: a.range_km,
                max_speed_mps: a.max_speed_mps,
                weapons: a.weapons,
            },
        })
    }
}

impl<'de> Deserialize<'de> for SamStartDto {
    /// Flat: the position's pair and the spec's fields side by side, nothing else.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Any {
            x_km: Option<f64>,
            y_km: Option<f64>,
            lat_deg: Option<f64>,
            lon_deg: Option<f64>,
            range_km: Option<f64>,
            jammed_range_km: Option<f64>,
            reengage_s: Option<f64>,
        }
        let a = Any::deserialize(d)?;
        Ok(SamStartDto {
            position: position(a.x_km, a.y_km, a.lat_deg, a.lon_deg)?,
            spec: SamSpecDto {
                range_km: a.range_km,
                jammed_range_km: a.jammed_range_km,
                reengage_s: a.reengage_s,
            },
        })
    }
}

/// The initial situation: where every unit starts and, in the `strike` family, what
/// the package is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SituationDto {
    /// UAV starts, each in km or in latitude and longitude. The paper's scenarios have
    /// two, in their order (`fighter-jammer`: fighter, jammer; `fighter-decoy`:
    /// fighter, decoy). The `strike` family takes a package: each UAV with its `role`
    /// and optional overrides, within the limits `GET /scenarios` states.
    #[schema(min_items = 1, max_items = 22, value_type = Vec<UavStartSchema>)]
    pub uavs: Vec<UavStartDto>,
    /// SAM positions, each in km or in latitude and longitude: one in the paper's
    /// scenarios; in the `strike` family as many as the limits allow, each with
    /// optional ranges and re-engagement.
    #[schema(min_items = 1, max_items = 10, value_type = Vec<SamStartSchema>)]
    pub sams: Vec<SamStartDto>,
    /// The map's side, km (`strike` only: default 200, 50 to 500; the paper's
    /// scenarios are played on their 100 km map).
    #[schema(example = 200.0, minimum = 50.0, maximum = 500.0)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map_size_km: Option<f64>,
}

impl SituationDto {
    /// `situation` of `scenario` on the wire, in km: in the `strike` family with every
    /// UAV's role, and the overrides where the scenario's units differ from the
    /// family's defaults (what a client would write for it).
    pub fn of(scenario: &Scenario, situation: &Situation) -> SituationDto {
        let strike = scenario.family == Family::Strike;
        let (uavs, sams) = if strike {
            let (u, s) = unit_specs(scenario);
            (u, s)
        } else {
            (Vec::new(), Vec::new())
        };
        SituationDto {
            uavs: (situation.uavs.iter().enumerate())
                .map(|(i, &p)| UavStartDto {
                    position: p.into(),
                    spec: uavs.get(i).copied().unwrap_or_default(),
                })
                .collect(),
            sams: (situation.sams.iter().enumerate())
                .map(|(j, &p)| SamStartDto {
                    position: p.into(),
                    spec: sams.get(j).copied().unwrap_or_default(),
                })
                .collect(),
            map_size_km: (strike && scenario.map_size_km != STRIKE_MAP_KM)
                .then_some(scenario.map_size_km),
        }
    }

    /// The same situation with every position in map km (`s`, the checked situation),
    /// the units' roles and overrides as they were asked.
    pub fn in_km(&self, s: &Situation) -> SituationDto {
        let mut out = self.clone();
        for (u, p) in out.uavs.iter_mut().zip(&s.uavs) {
            u.position = (*p).into();
        }
        for (m, p) in out.sams.iter_mut().zip(&s.sams) {
            m.position = (*p).into();
        }
        out
    }
}

/// A `strike` scenario's units as a request states them: every role, and each value
/// that is not the family's default.
fn unit_specs(sc: &Scenario) -> (Vec<UavSpecDto>, Vec<SamSpecDto>) {
    use crate::sim::package::{
        STRIKE_ATTACK_KM, STRIKE_JAM_KM, STRIKE_SAM_JAMMED_KM, STRIKE_SAM_KM,
    };
    use crate::sim::scenario::DEFAULT_MAX_SPEED_MPS;
    let differs = |v: f64, d: f64| (v != d).then_some(v);
    let uavs = sc
        .uavs
        .iter()
        .map(|u| UavSpecDto {
            role: Some(u.role),
            range_km: match u.role {
                UavRole::Fighter => differs(u.range_km, STRIKE_ATTACK_KM),
                UavRole::Jammer => differs(u.range_km, STRIKE_JAM_KM),
                UavRole::Decoy => None,
            },
            max_speed_mps: differs(u.max_speed_mps, DEFAULT_MAX_SPEED_MPS),
            weapons: u.weapons,
        })
        .collect();
    let sams = sc
        .sams
        .iter()
        .map(|s| SamSpecDto {
            range_km: differs(s.range_km, STRIKE_SAM_KM),
            jammed_range_km: differs(s.jammed_range_km, STRIKE_SAM_JAMMED_KM),
            reengage_s: s
                .reengage_steps
                .filter(|&r| r != sc.reengage_steps)
                .map(|r| r as f64 * sc.dt_s),
        })
        .collect();
    (uavs, sams)
}

/// A whole number of an optional integer field. JSON has one number type and JSON
/// Schema counts `383.0` as the integer 383, so the check accepts what the OpenAPI
/// document's `"type": "integer"` promises; `383.5`, a negative number or one past the
/// field's range is refused with a message that says so.
pub(super) fn whole<'de, D, T>(d: D) -> Result<Option<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Whole,
{
    let Some(n) = Option::<serde_json::Number>::deserialize(d)? else {
        return Ok(None);
    };
    let integral = n.as_u64().or_else(|| {
        // Below 2^64 and integral, the cast is exact.
        n.as_f64()
            .filter(|f| *f >= 0.0 && f.fract() == 0.0 && *f < 18_446_744_073_709_551_616.0)
            .map(|f| f as u64)
    });
    integral
        .and_then(|u| T::try_from(u).ok())
        .map(Some)
        .ok_or_else(|| {
            serde::de::Error::custom(format!(
                "expected a whole number from 0 to {}, got {n}",
                T::MAX
            ))
        })
}

/// The integer types of the request's fields, with their largest value for messages.
pub(super) trait Whole: TryFrom<u64> {
    const MAX: u64;
}

impl Whole for u32 {
    const MAX: u64 = u32::MAX as u64;
}

impl Whole for u64 {
    const MAX: u64 = u64::MAX;
}
