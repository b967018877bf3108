//! The route a vehicle flies: the plan's turn points ([`waypoints`]) made flyable.
//!
//! * **No leg shorter than the acceptance radius.** A vehicle accepts a waypoint as
//!   soon as it is within that radius, so a shorter leg, and the speed change before
//!   it, would never take effect. Turn points closer than the radius to the last one
//!   kept are merged into the next leg (only a UAV that ends within the radius of its
//!   start keeps a shorter one).
//! * **The timing kept.** Each leg is flown at its planned average speed: its length
//!   over the time the plan takes from one kept point to the next. Where that is below
//!   what the vehicle can fly (a fixed wing's minimum speed; 1 m/s for a multirotor)
//!   it flies the leg at that floor and holds at the leg's start for the time left
//!   over, once that time adds up to [`MIN_HOLD_S`] (shorter remainders are carried to
//!   the next hold, so the route is never more than that ahead of the plan).
//!
//! Pure: km and seconds in, km and seconds out.

use crate::planner::geometry::{waypoints, Waypoint};
use crate::planner::Plan;
use crate::sim::scenario::FlightLimits;

/// The slowest a multirotor's leg is flown, m/s: a slower average is a hold.
pub const MULTIROTOR_MIN_SPEED_MPS: f64 = 1.0;
/// The shortest hold a route asks for, s: time owed below it is carried forward.
pub const MIN_HOLD_S: f64 = 5.0;

/// One leg: hold `hold_s` at the leg's start, then fly to `to` at `speed_mps`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    /// Seconds to hold at the leg's start before flying it (0: none).
    pub hold_s: f64,
    /// Where the leg ends, km.
    pub to: [f64; 2],
    /// Speed on the leg, m/s.
    pub speed_mps: f64,
    /// The plan's time at `to`, s.
    pub t_s: f64,
}

/// A UAV's flyable route: where it starts, and its legs.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// The start, km.
    pub start: [f64; 2],
    /// The plan's time at the start, s.
    pub t0_s: f64,
    /// The legs, in order.
    pub legs: Vec<Leg>,
}

/// The slowest leg speed of a vehicle under `flight` (none: a multirotor).
pub fn min_speed_mps(flight: Option<&FlightLimits>) -> f64 {
    flight.map_or(MULTIROTOR_MIN_SPEED_MPS, |f| f.min_speed_mps)
}

/// UAV `uav`'s route through `plan`, with waypoints accepted within
/// `acceptance_radius_m`, for a vehicle under `flight` (none: a multirotor).
pub fn route(
    plan: &Plan,
    uav: usize,
    flight: Option<&FlightLimits>,
    acceptance_radius_m: f64,
) -> Route {
    let points = waypoints(plan, uav);
    let kept = merged(&points, acceptance_radius_m / 1e3);
    Route {
        start: points[0].pos_km,
        t0_s: points[0].t_s,
        legs: legs(&kept, min_speed_mps(flight)),
    }
}

/// The legs between `kept` points, each at its planned average speed but no slower
/// than `floor_mps`, with the time that leaves over held (see the module docs).
fn legs(kept: &[Waypoint], floor_mps: f64) -> Vec<Leg> {
    let mut legs = Vec::with_capacity(kept.len().saturating_sub(1));
    let mut owed_s = 0.0;
    for pair in kept.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let d_m = distance_km(a.pos_km, b.pos_km) * 1e3;
        let dt = (b.t_s - a.t_s).max(0.0);
        let planned = if dt > 0.0 { d_m / dt } else { b.speed_mps };
        let speed_mps = planned.max(floor_mps);
        owed_s += dt - d_m / speed_mps;
        let hold_s = if owed_s >= MIN_HOLD_S {
            std::mem::take(&mut owed_s)
        } else {
            0.0
        };
        legs.push(Leg {
            hold_s,
            to: b.pos_km,
            speed_mps,
            t_s: b.t_s,
        });
    }
    legs
}

/// The turn points with none closer than `radius_km` to the one kept before it: the
/// start and the last are always kept (the last replacing a kept point too close to
/// it; only a last point within the radius of the start itself, a UAV that hardly
/// moves, leaves a shorter leg).
fn merged(points: &[Waypoint], radius_km: f64) -> Vec<Waypoint> {
    let mut kept = vec![points[0]];
    for (i, p) in points.iter().enumerate().skip(1) {
        let last = i + 1 == points.len();
        let prev = kept.last().expect("the start");
        if distance_km(prev.pos_km, p.pos_km) >= radius_km {
            kept.push(*p);
        } else if last {
            if kept.len() > 1 {
                kept.pop();
            }
            kept.push(*p);
        }
    }
    kept
}

fn distance_km(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wp(t_s: f64, x: f64, speed_mps: f64) -> Waypoint {
        Waypoint {
            t_s,
            pos_km: [x, 0.0],
            speed_mps,
        }
    }

    #[test]
    fn short_legs_merge_and_slow_legs_become_holds() {
        // 1 km at 250 m/s, then 5 legs of 50 m in 4 s each (12.5 m/s), then 1 km.
        let mut points = vec![wp(0.0, 0.0, 250.0), wp(4.0, 1.0, 250.0)];
        for k in 1..=5 {
            points.push(wp(4.0 + 4.0 * k as f64, 1.0 + 0.05 * k as f64, 12.5));
        }
        points.push(wp(28.0, 2.25, 250.0));
        let kept = merged(&points, 0.1);
        let gaps: Vec<f64> = kept
            .windows(2)
            .map(|w| distance_km(w[0].pos_km, w[1].pos_km))
            .collect();
        assert!(gaps.iter().all(|&g| g >= 0.1 - 1e-12), "{gaps:?}");
        assert_eq!(kept.last().unwrap().pos_km, [2.25, 0.0]);
        // A fixed wing (80 m/s at least) flies the slow stretch fast and holds: its
        // legs and holds take the plan's time, to less than the shortest hold.
        for floor in [80.0, MULTIROTOR_MIN_SPEED_MPS] {
            let legs = legs(&kept, floor);
            let mut at = kept[0].pos_km;
            let mut t = 0.0;
            for l in &legs {
                assert!(l.speed_mps >= floor);
                t += l.hold_s + distance_km(at, l.to) * 1e3 / l.speed_mps;
                at = l.to;
                assert!(
                    l.t_s - t >= -1e-9 && l.t_s - t < MIN_HOLD_S,
                    "{floor}: {t} vs {}",
                    l.t_s
                );
            }
            let held: f64 = legs.iter().map(|l| l.hold_s).sum();
            assert_eq!(held > 0.0, floor == 80.0, "{legs:?}");
        }
    }
}
