//! The simulator's dynamic state: each UAV's and SAM's, and the step. Every rule,
//! observation, reward and tactic reads it; only the engine changes it.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::action::Command;
use super::scenario::{Scenario, UavRole};

/// Dynamic state of one UAV.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UavState {
    /// Position in km.
    pub pos: Vector2<f64>,
    /// Not destroyed and still on the map.
    pub alive: bool,
    /// Left the map (then also not alive).
    pub left_map: bool,
    /// The last command flown: the heading and speed the UAV flies now (zero speed
    /// before the first step of an unlimited scenario; under flight limits the start's
    /// heading toward the nearest SAM at the start speed, and what the next turn and
    /// speed change start from).
    pub last_command: Command,
    /// Weapons a fighter has left (`None`: unlimited).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weapons: Option<u32>,
}

/// Dynamic state of one SAM.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SamState {
    /// Position in km.
    pub pos: Vector2<f64>,
    /// Not destroyed.
    pub alive: bool,
    /// A live jammer is within its jam range of this SAM (after this step's moves).
    pub jammed: bool,
    /// Steps during which this SAM still cannot fire (0 = ready).
    pub cooldown: u32,
}

impl SamState {
    /// The SAM's current engagement range given its jamming state.
    pub fn current_range(&self, spec: &super::scenario::SamSpec) -> f64 {
        if self.jammed {
            spec.jammed_range_km
        } else {
            spec.range_km
        }
    }
}

/// Everything the next step depends on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Steps taken so far.
    pub step: u32,
    /// UAVs in scenario order.
    pub uavs: Vec<UavState>,
    /// SAMs in scenario order.
    pub sams: Vec<SamState>,
}

impl State {
    /// The live UAVs of `role`, each with its spec: the one filter the bound and the
    /// training rules share.
    pub fn live_units<'a>(
        &'a self,
        scenario: &'a Scenario,
        role: UavRole,
    ) -> impl Iterator<Item = (&'a UavState, &'a super::scenario::UavSpec)> + 'a {
        self.uavs
            .iter()
            .zip(&scenario.uavs)
            .filter(move |(u, s)| u.alive && s.role == role)
    }

    /// The live SAM nearest to `pos` and its distance, km (lowest index on ties);
    /// `None` once every SAM is destroyed. The one definition the tactic, the shaped
    /// reward and the planner's safety margin share.
    pub fn nearest_live_sam(&self, pos: Vector2<f64>) -> Option<(usize, f64)> {
        self.sams
            .iter()
            .enumerate()
            .filter(|(_, s)| s.alive)
            .map(|(j, s)| (j, (pos - s.pos).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }
}
