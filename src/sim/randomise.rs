//! Domain randomisation of initial situations (paper eq. 14, Fig. 12), driven by the
//! environment's seeded generator.
//!
//! A drawn situation is kept only if it is a fair start: valid for the scenario, every
//! UAV at least `start_margin_km` outside every SAM's unjammed range and at least
//! `edge_margin_km` inside the map, and winnable in principle (every UAV's engagement
//! ring around every SAM has a point on the map). Otherwise it is drawn again.
//!
//! The `strike` family's `wide` starts (sead-model.md) put the SAMs in the map's east
//! half, at least 50 km apart, and the UAVs in its west third, each at least the
//! family's 10 km start margin outside every SAM's unjammed range.

use nalgebra::Vector2;

use super::reward::engagement_ring;
use super::scenario::{Family, Randomisation, Scenario, STRIKE_SAM_SPACING_KM};
use super::situation::Situation;
use crate::rng::Rng;

/// Draws from `randomisation` until a fair start is found (falls back to the nominal
/// start after 10 000 rejected draws, which no built-in scenario comes near).
pub fn sample_situation(
    scenario: &Scenario,
    randomisation: Randomisation,
    rng: &mut Rng,
) -> Situation {
    let nominal = Situation::nominal(scenario);
    let l = scenario.map_size_km;
    let e = scenario.edge_margin_km;
    for _ in 0..10_000 {
        let candidate = match randomisation {
            Randomisation::None => return nominal,
            Randomisation::Local { radius_km: r } => {
                let jitter = |p: &[f64; 2], rng: &mut Rng| {
                    [p[0] + rng.range(-r, r), p[1] + rng.range(-r, r)]
                };
                Situation {
                    uavs: nominal.uavs.iter().map(|p| jitter(p, rng)).collect(),
                    sams: nominal.sams.iter().map(|p| jitter(p, rng)).collect(),
                }
            }
            Randomisation::Wide if scenario.family == Family::Strike => {
                match strike_start(scenario, rng) {
                    Some(s) => s,
                    None => continue,
                }
            }
            Randomisation::Wide => {
                let anywhere = |rng: &mut Rng| [rng.range(e, l - e), rng.range(e, l - e)];
                Situation {
                    sams: (0..scenario.sams.len()).map(|_| anywhere(rng)).collect(),
                    uavs: (0..scenario.uavs.len()).map(|_| anywhere(rng)).collect(),
                }
            }
        };
        if is_fair_start(scenario, &candidate) {
            return candidate;
        }
    }
    nominal
}

/// One `strike` draw: the SAMs one by one in the east half, each redrawn (up to 1000
/// times) until it keeps the spacing from those before it, then the UAVs in the west
/// third, each redrawn until it keeps the start margin; `None` when a unit found no
/// room (the caller draws again, and [`is_fair_start`] checks the whole).
fn strike_start(scenario: &Scenario, rng: &mut Rng) -> Option<Situation> {
    let l = scenario.map_size_km;
    let e = scenario.edge_margin_km;
    let mut sams: Vec<[f64; 2]> = Vec::with_capacity(scenario.sams.len());
    for _ in &scenario.sams {
        let spaced = |p: &[f64; 2], sams: &[[f64; 2]]| {
            sams.iter()
                .all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) >= STRIKE_SAM_SPACING_KM)
        };
        let p = (0..1000)
            .map(|_| [rng.range(l / 2.0, l - e), rng.range(e, l - e)])
            .find(|p| spaced(p, &sams))?;
        sams.push(p);
    }
    let clear = |p: &[f64; 2]| {
        sams.iter().zip(&scenario.sams).all(|(q, spec)| {
            (p[0] - q[0]).hypot(p[1] - q[1]) >= spec.range_km + scenario.start_margin_km
        })
    };
    let mut uavs = Vec::with_capacity(scenario.uavs.len());
    for _ in &scenario.uavs {
        let p = (0..1000)
            .map(|_| [rng.range(e, l / 3.0), rng.range(e, l - e)])
            .find(|p| clear(p))?;
        uavs.push(p);
    }
    Some(Situation { uavs, sams })
}

/// Whether a situation is a fair randomised start (see the module docs).
pub fn is_fair_start(scenario: &Scenario, s: &Situation) -> bool {
    if !s.problems(scenario).is_empty() {
        return false;
    }
    let l = scenario.map_size_km;
    let e = scenario.edge_margin_km;
    let inside = |p: &[f64; 2], m: f64| p[0] >= m && p[0] <= l - m && p[1] >= m && p[1] <= l - m;
    for p in &s.uavs {
        if !inside(p, e) {
            return false;
        }
        for (q, spec) in s.sams.iter().zip(&scenario.sams) {
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
            if d < spec.range_km + scenario.start_margin_km {
                return false;
            }
        }
    }
    // Winnable in principle: each ring has a point on the map (toward the centre).
    let centre = Vector2::new(l / 2.0, l / 2.0);
    for (j, q) in s.sams.iter().enumerate() {
        let q = Vector2::new(q[0], q[1]);
        let toward = centre - q;
        let dir = if toward.norm() > 1e-9 {
            toward.normalize()
        } else {
            Vector2::new(1.0, 0.0)
        };
        for spec in &scenario.uavs {
            let (lo, hi) = engagement_ring(scenario, spec.role, spec.range_km, j);
            if hi < lo {
                return false;
            }
            let p = q + dir * ((lo + hi) / 2.0);
            if !inside(&[p.x, p.y], 0.0) {
                return false;
            }
        }
    }
    true
}
