//! The one mapping from policy outputs in [-1, 1] to flight commands, used by training
//! and serving alike, and its inverse for scripted tactics.
//!
//! Two action frames, recorded in a model's action layout:
//! * `absolute` (layout `v1`) — the paper's: the heading output is the compass of the
//!   map, φ = π·a.
//! * `sam_relative` (layout `v2`) — the heading output is relative to the bearing from
//!   the UAV to its nearest live SAM, φ = β + π·a: a = 0 flies straight at the SAM
//!   from wherever the UAV is, so experience from one bearing carries over to every
//!   other (the fix for `wide` starts of issue 12).
//! * `turn` (layout `v3`) — for scenarios with fixed-wing flight limits
//!   ([`super::scenario::FlightLimits`]): per UAV a speed change a_v and a turn a_φ,
//!   each in [-1, 1]. The new speed is v₁ = clamp(v₀ + a_v·A·dt, v_min, v_max); the
//!   step is flown at the mean speed v̄ = (v₀ + v₁)/2, and the heading turns by
//!   a_φ·(g·tan(bank)/v̄)·dt. Every output therefore commands a flyable step.

use std::f64::consts::PI;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::scenario::Scenario;
use super::state::State;

/// What the heading output is measured from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionFrame {
    /// The map's own frame (the paper's; action layout `v1`).
    #[default]
    Absolute,
    /// Relative to the bearing to the UAV's nearest live SAM (action layout `v2`).
    SamRelative,
    /// A turn and a speed change from the UAV's current heading and speed, scaled to
    /// the scenario's flight limits (action layout `v3`).
    Turn,
}

impl ActionFrame {
    /// Every frame.
    pub const ALL: [ActionFrame; 3] = [
        ActionFrame::Absolute,
        ActionFrame::SamRelative,
        ActionFrame::Turn,
    ];

    /// The frame's name in configurations.
    pub fn as_str(self) -> &'static str {
        match self {
            ActionFrame::Absolute => "absolute",
            ActionFrame::SamRelative => "sam_relative",
            ActionFrame::Turn => "turn",
        }
    }

    /// The version tag that starts an action layout in this frame.
    pub fn layout_version(self) -> &'static str {
        match self {
            ActionFrame::Absolute => "v1",
            ActionFrame::SamRelative => "v2",
            ActionFrame::Turn => "v3",
        }
    }

    /// The name of a UAV's heading output in the action layout.
    pub fn heading_name(self) -> &'static str {
        match self {
            ActionFrame::Absolute => "heading",
            ActionFrame::SamRelative => "heading_to_sam",
            ActionFrame::Turn => "turn",
        }
    }

    /// Whether a UAV's first output is an angle (a heading, periodic: π·(a + 2) is π·a)
    /// rather than a turn, which saturates at the limit.
    pub fn heading_is_angle(self) -> bool {
        self != ActionFrame::Turn
    }

    /// The name of a UAV's speed output in the action layout.
    pub fn speed_name(self) -> &'static str {
        match self {
            ActionFrame::Absolute | ActionFrame::SamRelative => "speed",
            ActionFrame::Turn => "speed_change",
        }
    }

    /// The frame of an action layout string, from its version tag (`None` if unknown).
    pub fn of_layout(layout: &str) -> Option<ActionFrame> {
        let tag = layout.split(':').next()?;
        ActionFrame::ALL
            .into_iter()
            .find(|f| f.layout_version() == tag)
    }

    /// The heading, rad, that a heading output of 0 means for UAV `uav` in `state`:
    /// 0 (east) in the absolute frame, the bearing to its nearest live SAM in the
    /// relative one (0 once no SAM lives), the current heading in the turn frame.
    pub fn reference_rad(self, state: &State, uav: usize) -> f64 {
        match self {
            ActionFrame::Absolute => 0.0,
            ActionFrame::Turn => state.uavs[uav].last_command.heading_rad,
            ActionFrame::SamRelative => {
                let p = state.uavs[uav].pos;
                state
                    .nearest_live_sam(p)
                    .map(|(j, _)| {
                        let d = state.sams[j].pos - p;
                        d.y.atan2(d.x)
                    })
                    .unwrap_or(0.0)
            }
        }
    }
}

/// The command of UAV `uav` for the action pair `(a_heading, a_speed)` in `state`,
/// in the scenario's action frame: the one place training and serving turn outputs
/// into commands.
pub fn command_for(
    scenario: &Scenario,
    state: &State,
    uav: usize,
    a_heading: f32,
    a_speed: f32,
) -> Command {
    let spec = &scenario.uavs[uav];
    if let (ActionFrame::Turn, Some(f)) = (scenario.action_frame, &scenario.flight) {
        let now = state.uavs[uav].last_command;
        let speed_mps = f.speed_after(
            now.speed_mps,
            sanitise(a_speed),
            spec.max_speed_mps,
            scenario.dt_s,
        );
        let mean = 0.5 * (now.speed_mps + speed_mps);
        let turn = sanitise(a_heading) * f.max_turn_per_step(mean, scenario.dt_s);
        return Command {
            heading_rad: wrap_pi(now.heading_rad + turn),
            speed_mps,
        };
    }
    let mut c = map_action(
        a_heading,
        a_speed,
        spec.max_speed_mps,
        scenario.min_speed_frac,
    );
    if scenario.action_frame != ActionFrame::Absolute {
        let h = c.heading_rad + scenario.action_frame.reference_rad(state, uav);
        c.heading_rad = wrap_pi(h);
    }
    c
}

/// The action pair that makes UAV `uav` fly `heading_rad` at `speed_mps` in `state`,
/// in the scenario's action frame (the inverse of [`command_for`]).
pub fn action_for(
    scenario: &Scenario,
    state: &State,
    uav: usize,
    heading_rad: f64,
    speed_mps: f64,
) -> [f32; 2] {
    let spec = &scenario.uavs[uav];
    if let (ActionFrame::Turn, Some(f)) = (scenario.action_frame, &scenario.flight) {
        // The speed first (the turn limit depends on it), then as much of the turn as
        // the limit allows, the short way round.
        let now = state.uavs[uav].last_command;
        let step = f.max_accel_mps2 * scenario.dt_s;
        let a_speed = ((speed_mps - now.speed_mps) / step).clamp(-1.0, 1.0);
        let v1 = f.speed_after(now.speed_mps, a_speed, spec.max_speed_mps, scenario.dt_s);
        let max_turn = f.max_turn_per_step(0.5 * (now.speed_mps + v1), scenario.dt_s);
        let a_turn = (wrap_pi(heading_rad - now.heading_rad) / max_turn).clamp(-1.0, 1.0);
        return [a_turn as f32, a_speed as f32];
    }
    let h = heading_rad - scenario.action_frame.reference_rad(state, uav);
    command_to_action(h, speed_mps, spec.max_speed_mps, scenario.min_speed_frac)
}

/// An angle folded into (−π, π].
pub fn wrap_pi(h: f64) -> f64 {
    let w = (h + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI {
        PI
    } else {
        w
    }
}

/// A flight command for one UAV for one step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// Math heading φ in radians, counter-clockwise from +x (east), in (−π, π].
    pub heading_rad: f64,
    /// Ground speed in m/s, in `[min_speed_frac, 1] × max speed`.
    pub speed_mps: f64,
}

impl Command {
    /// Compass heading in degrees, clockwise from north, in [0, 360).
    pub fn compass_deg(&self) -> f64 {
        math_to_compass_deg(self.heading_rad)
    }

    /// Unit direction vector of the heading.
    pub fn direction(&self) -> Vector2<f64> {
        Vector2::new(self.heading_rad.cos(), self.heading_rad.sin())
    }
}

/// Math heading (rad, CCW from east) to compass heading (deg, CW from north), [0, 360).
pub fn math_to_compass_deg(heading_rad: f64) -> f64 {
    let deg = 90.0 - heading_rad.to_degrees();
    let c = deg.rem_euclid(360.0);
    if c >= 360.0 {
        0.0
    } else {
        c
    }
}

/// Clamps a raw policy output into [-1, 1]; NaN becomes 0 so a broken network can
/// never steer the engine into a non-finite state.
pub fn sanitise(a: f32) -> f64 {
    if a.is_nan() {
        0.0
    } else {
        (a as f64).clamp(-1.0, 1.0)
    }
}

/// Maps the pair (a_heading, a_speed) ∈ [-1, 1]² to a command:
/// φ = π·a_heading (with −π folded to π), speed = max · (m + (1 − m)(a_speed + 1)/2).
pub fn map_action(
    a_heading: f32,
    a_speed: f32,
    max_speed_mps: f64,
    min_speed_frac: f64,
) -> Command {
    let mut heading = PI * sanitise(a_heading);
    if heading <= -PI {
        heading = PI;
    }
    let frac = min_speed_frac + (1.0 - min_speed_frac) * (sanitise(a_speed) + 1.0) / 2.0;
    Command {
        heading_rad: heading,
        speed_mps: max_speed_mps * frac,
    }
}

/// Adds `offset` to a scenario's action vector (heading, speed per UAV): a heading
/// wraps around (heading is an angle: π·(a + 2) is π·a), a turn and the speeds are left
/// to the environment's clamp (a turn past the limit is the limit). The one way search
/// offsets actions, so a replay adds them alike.
pub fn add_offset(frame: ActionFrame, action: &mut [f32], offset: &[f32]) {
    let wraps = frame.heading_is_angle();
    for (k, (a, d)) in action.iter_mut().zip(offset).enumerate() {
        *a += d;
        if wraps && k % 2 == 0 && a.is_finite() {
            *a = (*a + 1.0).rem_euclid(2.0) - 1.0;
        }
    }
}

/// The inverse of [`map_action`]: the policy outputs that produce this heading and
/// speed (speed clamped into the commandable range).
pub fn command_to_action(
    heading_rad: f64,
    speed_mps: f64,
    max_speed_mps: f64,
    min_speed_frac: f64,
) -> [f32; 2] {
    let h = (heading_rad + PI).rem_euclid(2.0 * PI) - PI; // [-π, π)
    let frac = (speed_mps / max_speed_mps).clamp(min_speed_frac, 1.0);
    let a_speed = 2.0 * (frac - min_speed_frac) / (1.0 - min_speed_frac).max(1e-12) - 1.0;
    [(h / PI) as f32, a_speed.clamp(-1.0, 1.0) as f32]
}

/// The displacement, km, of a step flown from `from` to `to` over `dt_s`: a circular
/// arc at a steady turn rate and the mean speed v̄ (the speed changes steadily, so the
/// distance flown is v̄·dt). The chord of an arc of length s turning by Δ is
/// s·sinc(Δ/2) along the mean heading.
pub fn arc(from: Command, to: Command, dt_s: f64) -> nalgebra::Vector2<f64> {
    arc_part(from, to, dt_s, 1.0)
}

/// The first `part` (in [0, 1]) of the arc of [`arc`]: where the UAV is that far into
/// the step (pictures draw a step's arc through such points).
pub fn arc_part(from: Command, to: Command, dt_s: f64, part: f64) -> nalgebra::Vector2<f64> {
    let turn = part * wrap_pi(to.heading_rad - from.heading_rad);
    let s_km = part * (0.5 * (from.speed_mps + to.speed_mps) * dt_s / 1000.0);
    let half = 0.5 * turn;
    let sinc = if half.abs() < 1e-4 {
        1.0 - half * half / 6.0
    } else {
        half.sin() / half
    };
    let mid = from.heading_rad + half;
    nalgebra::Vector2::new(mid.cos(), mid.sin()) * (s_km * sinc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mapping_ends_and_middle() {
        let c = map_action(0.0, 1.0, 250.0, 0.05);
        assert_eq!(c.heading_rad, 0.0);
        assert_eq!(c.speed_mps, 250.0);
        let c = map_action(-1.0, -1.0, 250.0, 0.05);
        assert_eq!(c.heading_rad, PI, "−π folds to π so the range is (−π, π]");
        assert!((c.speed_mps - 12.5).abs() < 1e-12);
        let c = map_action(0.5, 0.0, 250.0, 0.05);
        assert!((c.heading_rad - PI / 2.0).abs() < 1e-12);
        assert!(
            (c.compass_deg() - 0.0).abs() < 1e-9,
            "math 90° is compass north"
        );
        assert!((map_action(0.0, 0.0, 250.0, 0.05).compass_deg() - 90.0).abs() < 1e-9);
        assert!((map_action(1.0, f32::NAN, 250.0, 0.05).compass_deg() - 270.0).abs() < 1e-9);
    }

    #[test]
    fn inverse_round_trips() {
        for &(h, s) in &[(0.3, 100.0), (-2.0, 250.0), (3.0, 12.5), (-0.1, 80.0)] {
            let a = command_to_action(h, s, 250.0, 0.05);
            let c = map_action(a[0], a[1], 250.0, 0.05);
            assert!((c.heading_rad - h).abs() < 1e-5, "{h} vs {}", c.heading_rad);
            assert!((c.speed_mps - s).abs() < 1e-3);
        }
    }
}
