//! Fixed-wing flight limits (issue 14): what a `-fixed-wing` scenario's UAVs can fly
//! between two decisions, and the checks of those numbers.

use serde::{Deserialize, Serialize};

/// Fixed-wing flight limits (issue 14): with them a UAV keeps a heading and a speed
/// between decisions, turns no faster than a coordinated turn at its bank limit allows
/// and changes speed no faster than its acceleration limit, and each step is flown as
/// a circular arc. Without them (the paper's eq. 12) any heading and any speed can be
/// commanded every step.
///
/// The built-in values ([`FlightLimits::jet_uav`]) are representative of a jet-powered
/// combat UAV flying at the scenarios' 250 m/s; see the README's "Flight limits".
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightLimits {
    /// Steepest bank of a coordinated turn, degrees: the turn rate at speed v is at most
    /// ω = g·tan(bank)/v, so a slow UAV turns tighter than a fast one.
    pub max_bank_deg: f64,
    /// Slowest speed, m/s: the stall speed with a margin (a fixed-wing aircraft cannot
    /// hover or stop). The fastest is each UAV's `max_speed_mps`.
    pub min_speed_mps: f64,
    /// Largest change of speed, m/s² (thrust and drag limits, either way).
    pub max_accel_mps2: f64,
    /// Speed of every UAV at the start of a mission planned from t = 0, m/s; it flies
    /// toward its nearest SAM then (a mission under way gives each UAV's own heading
    /// and speed instead).
    pub start_speed_mps: f64,
}

/// Standard gravity, m/s² (the coordinated-turn relation).
pub const G_MPS2: f64 = 9.806_65;

impl FlightLimits {
    /// The built-in limits: 60° of bank (a 2 g turn), a 80 m/s floor, 5 m/s² of
    /// acceleration (about 0.5 g) and a 150 m/s start.
    pub fn jet_uav() -> FlightLimits {
        FlightLimits {
            max_bank_deg: 60.0,
            min_speed_mps: 80.0,
            max_accel_mps2: 5.0,
            start_speed_mps: 150.0,
        }
    }

    /// The fastest turn at `speed_mps`, rad/s: g·tan(bank)/v.
    pub fn max_turn_rate(&self, speed_mps: f64) -> f64 {
        G_MPS2 * self.max_bank_deg.to_radians().tan() / speed_mps.max(1e-9)
    }

    /// The largest heading change over one step of `dt_s` flown at mean speed
    /// `mean_speed_mps`, rad.
    pub fn max_turn_per_step(&self, mean_speed_mps: f64, dt_s: f64) -> f64 {
        self.max_turn_rate(mean_speed_mps) * dt_s
    }

    /// The speed after one step of `dt_s` from `speed_mps` with the speed-change output
    /// `a` in [-1, 1] (a fraction of the acceleration limit), inside
    /// `[min_speed_mps, max_speed_mps]`.
    pub fn speed_after(&self, speed_mps: f64, a: f64, max_speed_mps: f64, dt_s: f64) -> f64 {
        (speed_mps + a * self.max_accel_mps2 * dt_s).clamp(self.min_speed_mps, max_speed_mps)
    }

    /// The problems of these limits for UAVs of `max_speeds` (m/s) and a `dt_s` step.
    pub(super) fn problems(&self, max_speeds: &[f64], dt_s: f64, out: &mut Vec<String>) {
        let f = |x: f64| x.is_finite() && x > 0.0;
        if !(self.max_bank_deg > 0.0 && self.max_bank_deg < 85.0) {
            out.push("flight.max_bank_deg must lie in (0, 85)".to_string());
        }
        if !f(self.min_speed_mps) {
            out.push("flight.min_speed_mps must be positive".to_string());
        }
        if !f(self.max_accel_mps2) {
            out.push("flight.max_accel_mps2 must be positive".to_string());
        }
        if !out.iter().any(|p| p.starts_with("flight.")) {
            // A step's turn is taken the short way round, so it must stay below half a
            // turn even at the slowest speed.
            let t = self.max_turn_per_step(self.min_speed_mps, dt_s);
            if t >= std::f64::consts::PI {
                out.push(format!(
                    "flight limits allow a turn of {:.0}° in one {dt_s} s step at {} m/s; \
                     at most 180° can be flown (raise min_speed_mps or lower max_bank_deg)",
                    t.to_degrees(),
                    self.min_speed_mps
                ));
            }
        }
        for (i, &max) in max_speeds.iter().enumerate() {
            if max < self.min_speed_mps {
                out.push(format!(
                    "uavs[{i}].max_speed_mps ({max}) is below flight.min_speed_mps ({})",
                    self.min_speed_mps
                ));
            }
            if !(self.start_speed_mps >= self.min_speed_mps && self.start_speed_mps <= max) {
                out.push(format!(
                    "flight.start_speed_mps ({}) must lie in [{}, {max}] for uavs[{i}]",
                    self.start_speed_mps, self.min_speed_mps
                ));
            }
        }
    }
}
