//! [`mission_scenario`], the one place a request's units become the scenario its
//! mission is planned in. A model of the paper's family plays its fixed units (a role
//! given must be the one in its slot, overrides are refused); a `strike` model plays
//! whatever package the request lists, within the server's limits, each unit as the
//! family's defaults (`sead-model.md`) unless overridden.

use super::units::{SamSpecDto, UavSpecDto};
use crate::fields::FieldErrors;
use crate::sim::package::{PackageLimits, STRIKE_MAP_KM};
use crate::sim::{Family, Scenario, UavRole};

/// Smallest map side a request may ask for, km.
pub const MIN_MAP_KM: f64 = 50.0;
/// Largest map side a request may ask for, km.
pub const MAX_MAP_KM: f64 = 500.0;
/// Largest range (attack, jam or SAM) a request may give, km.
pub const MAX_RANGE_KM: f64 = 200.0;
/// Speeds a request may give a UAV, m/s.
pub const SPEED_MPS: (f64, f64) = (50.0, 400.0);
/// Most weapons a fighter may carry.
pub const MAX_WEAPONS: u32 = 20;
/// Longest re-engagement a SAM may have, s.
pub const MAX_REENGAGE_S: f64 = 400.0;

/// The units of a request, wherever they came from (a start or a state under way),
/// with the JSON path they sit under (`situation`, `state`).
pub struct Units<'a> {
    /// `situation` or `state`.
    pub under: &'a str,
    /// Each UAV's spec, in the request's order.
    pub uavs: Vec<UavSpecDto>,
    /// Each SAM's spec, in the request's order.
    pub sams: Vec<SamSpecDto>,
    /// The map's side asked for.
    pub map_size_km: Option<f64>,
    /// SAMs not destroyed (all of a start's): what the weapons must cover.
    pub live_sams: usize,
}

/// The scenario `units` are planned in: `template` (the model's scenario, with the
/// request's step cap and clearance) with its units as the request lists them. Every
/// problem is named under its field; `None` when there is one.
pub fn mission_scenario(
    template: &Scenario,
    units: &Units,
    limits: &PackageLimits,
    errors: &mut FieldErrors,
) -> Option<Scenario> {
    let before = errors.len();
    let at = |f: String| format!("{}.{f}", units.under);
    if template.family == Family::Paper {
        paper_units(template, units, errors);
        return (errors.len() == before).then(|| template.clone());
    }
    let map = match units.map_size_km {
        Some(m) if !(MIN_MAP_KM..=MAX_MAP_KM).contains(&m) => {
            errors.push(
                at("map_size_km".into()),
                format!("must be between {MIN_MAP_KM} and {MAX_MAP_KM} km (got {m})"),
            );
            STRIKE_MAP_KM
        }
        Some(m) => m,
        None => STRIKE_MAP_KM,
    };
    let mut roles = Vec::with_capacity(units.uavs.len());
    for (i, u) in units.uavs.iter().enumerate() {
        match u.role {
            Some(r) => roles.push(r),
            None => errors.push(
                at(format!("uavs[{i}].role")),
                "required in the strike family: fighter, jammer or decoy",
            ),
        }
    }
    if errors.len() > before {
        return None;
    }
    let package = package_of(&roles, units.sams.len(), limits, &at, errors)?;
    let nominal = Scenario::strike(package, map);
    let mut sc = template.clone();
    sc.map_size_km = map;
    sc.sams = nominal.sams.clone();
    // The k-th unit of a role takes the nominal package's k-th unit of that role.
    let mut seen = [0usize; 3];
    sc.uavs = roles
        .iter()
        .map(|&r| {
            let k = &mut seen[r as usize];
            let spec = nominal.uavs.iter().filter(|u| u.role == r).nth(*k).cloned();
            *k += 1;
            spec.expect("the nominal package has as many units of each role")
        })
        .collect();
    for (i, u) in units.uavs.iter().enumerate() {
        uav_overrides(&mut sc, i, u, &at, errors);
    }
    for (j, s) in units.sams.iter().enumerate() {
        sam_overrides(&mut sc, j, s, &at, errors);
    }
    weapons_enough(&sc, units.live_sams, &at, errors);
    if errors.len() > before {
        return None;
    }
    if let Err(problems) = sc.validate() {
        for p in problems {
            errors.push(units.under, p);
        }
        return None;
    }
    Some(sc)
}

/// The package `roles` and `sams` SAMs make, if within `limits`; else each count past
/// its limit named.
fn package_of(
    roles: &[UavRole],
    sams: usize,
    limits: &PackageLimits,
    at: &dyn Fn(String) -> String,
    errors: &mut FieldErrors,
) -> Option<crate::sim::Package> {
    let count = |r| roles.iter().filter(|&&x| x == r).count();
    let before = errors.len();
    for (what, n, lo, hi, field) in [
        (
            "fighters",
            count(UavRole::Fighter),
            1,
            limits.fighters,
            "uavs",
        ),
        ("jammers", count(UavRole::Jammer), 0, limits.jammers, "uavs"),
        ("decoys", count(UavRole::Decoy), 0, limits.decoys, "uavs"),
        ("SAMs", sams, 1, limits.sams, "sams"),
    ] {
        if n < lo || n > hi {
            errors.push(
                at(field.into()),
                format!(
                    "{n} {what}: this server plans {lo} to {hi} {what} in a package \
                     (GET /scenarios lists the limits)"
                ),
            );
        }
    }
    (errors.len() == before).then(|| crate::sim::Package {
        fighters: count(UavRole::Fighter),
        jammers: count(UavRole::Jammer),
        decoys: count(UavRole::Decoy),
        sams,
    })
}

/// The paper's scenarios: fixed units, so a role must match its slot and nothing is
/// overridden.
fn paper_units(sc: &Scenario, units: &Units, errors: &mut FieldErrors) {
    let at = |f: String| format!("{}.{f}", units.under);
    let fixed = |f: &str| {
        format!(
            "{f} is for the strike family; scenario {} has fixed units (GET /scenarios)",
            sc.name
        )
    };
    if units.map_size_km.is_some_and(|m| m != sc.map_size_km) {
        errors.push(
            at("map_size_km".into()),
            format!(
                "scenario {} is played on its {} km map; a map_size_km is for the strike family",
                sc.name, sc.map_size_km
            ),
        );
    }
    for (i, u) in units.uavs.iter().enumerate() {
        if let (Some(r), Some(spec)) = (u.role, sc.uavs.get(i)) {
            if r != spec.role {
                errors.push(
                    at(format!("uavs[{i}].role")),
                    format!(
                        "slot {i} of scenario {} is its {}, not a {}",
                        sc.name,
                        spec.role.as_str(),
                        r.as_str()
                    ),
                );
            }
        }
        for (f, given) in [
            ("range_km", u.range_km.is_some()),
            ("max_speed_mps", u.max_speed_mps.is_some()),
            ("weapons", u.weapons.is_some()),
        ] {
            if given {
                errors.push(at(format!("uavs[{i}].{f}")), fixed(f));
            }
        }
    }
    for (j, s) in units.sams.iter().enumerate() {
        for (f, given) in [
            ("range_km", s.range_km.is_some()),
            ("jammed_range_km", s.jammed_range_km.is_some()),
            ("reengage_s", s.reengage_s.is_some()),
        ] {
            if given {
                errors.push(at(format!("sams[{j}].{f}")), fixed(f));
            }
        }
    }
}

fn uav_overrides(
    sc: &mut Scenario,
    i: usize,
    u: &UavSpecDto,
    at: &dyn Fn(String) -> String,
    errors: &mut FieldErrors,
) {
    let spec = &mut sc.uavs[i];
    let role = spec.role.as_str();
    if let Some(r) = u.range_km {
        if spec.role == UavRole::Decoy {
            errors.push(at(format!("uavs[{i}].range_km")), "a decoy has no range");
        } else if !(r > 0.0 && r <= MAX_RANGE_KM) {
            errors.push(
                at(format!("uavs[{i}].range_km")),
                format!("must be above 0 and at most {MAX_RANGE_KM} km (got {r})"),
            );
        } else {
            spec.range_km = r;
        }
    }
    if let Some(v) = u.max_speed_mps {
        let (lo, hi) = SPEED_MPS;
        // Under flight limits a UAV must reach the start speed it is launched at.
        let floor = sc
            .flight
            .as_ref()
            .map_or(0.0, |f| f.start_speed_mps.max(f.min_speed_mps));
        if !(lo..=hi).contains(&v) || v < floor {
            let why = if floor > 0.0 {
                format!(" and at least the flight limits' start speed of {floor} m/s")
            } else {
                String::new()
            };
            errors.push(
                at(format!("uavs[{i}].max_speed_mps")),
                format!("must be between {lo} and {hi} m/s{why} (got {v})"),
            );
        } else {
            spec.max_speed_mps = v;
        }
    }
    if let Some(w) = u.weapons {
        if spec.role != UavRole::Fighter {
            errors.push(
                at(format!("uavs[{i}].weapons")),
                format!("only a fighter carries weapons, this is a {role}"),
            );
        } else if w > MAX_WEAPONS {
            errors.push(
                at(format!("uavs[{i}].weapons")),
                format!("at most {MAX_WEAPONS} (got {w})"),
            );
        } else {
            spec.weapons = Some(w);
        }
    }
}

fn sam_overrides(
    sc: &mut Scenario,
    j: usize,
    s: &SamSpecDto,
    at: &dyn Fn(String) -> String,
    errors: &mut FieldErrors,
) {
    let dt = sc.dt_s;
    let spec = &mut sc.sams[j];
    if let Some(r) = s.range_km {
        if !(r > 0.0 && r <= MAX_RANGE_KM) {
            errors.push(
                at(format!("sams[{j}].range_km")),
                format!("must be above 0 and at most {MAX_RANGE_KM} km (got {r})"),
            );
        } else {
            spec.range_km = r;
        }
    }
    if let Some(r) = s.jammed_range_km {
        if !(r > 0.0 && r <= spec.range_km) {
            errors.push(
                at(format!("sams[{j}].jammed_range_km")),
                format!(
                    "must be above 0 and at most the SAM's range of {} km (got {r})",
                    spec.range_km
                ),
            );
        } else {
            spec.jammed_range_km = r;
        }
    } else if spec.jammed_range_km > spec.range_km {
        errors.push(
            at(format!("sams[{j}].jammed_range_km")),
            format!(
                "the default {} km exceeds the range of {} km: give one at most the range",
                spec.jammed_range_km, spec.range_km
            ),
        );
    }
    if let Some(t) = s.reengage_s {
        let steps = t / dt;
        if !(dt..=MAX_REENGAGE_S).contains(&t) || (steps - steps.round()).abs() > 1e-6 {
            errors.push(
                at(format!("sams[{j}].reengage_s")),
                format!(
                    "must be a whole number of {dt} s steps from {dt} to {MAX_REENGAGE_S} s (got {t})"
                ),
            );
        } else {
            spec.reengage_steps = Some(steps.round() as u32);
        }
    }
}

/// A package whose fighters all carry weapons, fewer than the SAMs, fails at its first
/// step: named here rather than planned.
fn weapons_enough(
    sc: &Scenario,
    live_sams: usize,
    at: &dyn Fn(String) -> String,
    errors: &mut FieldErrors,
) {
    let fighters = sc.uavs.iter().filter(|u| u.role == UavRole::Fighter);
    let carried: Option<u32> = fighters.map(|u| u.weapons).sum();
    if let Some(w) = carried {
        if (w as usize) < live_sams {
            errors.push(
                at("uavs".into()),
                format!(
                    "the fighters carry {w} weapons in all, fewer than the {live_sams} live \
                     SAMs: the mission would fail out_of_weapons at once"
                ),
            );
        }
    }
}
