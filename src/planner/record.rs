//! A planned mission as the planner records it: the decision sequence, the raw actions
//! that fly it again, the tracks and the events. Everything drawn or exported from a
//! plan reads this value.

use serde::{Deserialize, Serialize};

use crate::sim::{Event, Outcome};

/// One UAV's command for one step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnitCommand {
    /// UAV index in the scenario.
    pub uav: usize,
    /// Compass heading, degrees clockwise from north, [0, 360).
    pub heading_compass_deg: f64,
    /// Math heading, radians counter-clockwise from east, (−π, π].
    pub heading_math_rad: f64,
    /// Commanded ground speed, m/s.
    pub speed_mps: f64,
}

/// The commands of one decision step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// Step number, from 1.
    pub step: u32,
    /// Mission time at the start of the step, s.
    pub t_start_s: f64,
    /// Commands of the UAVs alive at the start of the step.
    pub commands: Vec<UnitCommand>,
}

/// A planned mission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// How the rollout ended.
    pub outcome: Outcome,
    /// The step it started from: 0, or the step of the mission under way it re-plans.
    pub start_step: u32,
    /// The step it ended at (steps simulated since t = 0, counting the mission's own
    /// steps before a re-plan).
    pub steps: u32,
    /// Seconds per step (the scenario's).
    pub dt_s: f64,
    /// Mission time at the end, s.
    pub mission_time_s: f64,
    /// The decision sequence.
    pub decisions: Vec<Decision>,
    /// The raw action of every step, as the environment took it (the decisions are
    /// its meaning): what flies the plan again, exactly.
    pub actions: Vec<Vec<f32>>,
    /// Per UAV, its position at the start and after every step while alive, km: point
    /// `k` is the position at [`Plan::time_at`]`(k)`.
    pub tracks: Vec<Vec<[f64; 2]>>,
    /// Every event with its time.
    pub events: Vec<Event>,
}

impl Plan {
    /// Mission time after `k` steps of this plan, s: the time of track point `k`.
    pub fn time_at(&self, k: usize) -> f64 {
        (self.start_step as usize + k) as f64 * self.dt_s
    }

    /// Where UAV `uav` was after mission step `step` (its last position if it was lost
    /// or left the map earlier, its first if `step` is before the plan), km.
    pub fn position(&self, uav: usize, step: u32) -> [f64; 2] {
        let t = &self.tracks[uav];
        t[(step.saturating_sub(self.start_step) as usize).min(t.len() - 1)]
    }
}
