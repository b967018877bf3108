//! Scenarios as data: which units take part, their ranges and speeds, the time step,
//! the step cap, the reward and observation in use and how starts are randomised.
//!
//! The two scenarios of the paper (§5.1 and §5.3) are built in with the parameters of
//! `sead-model.md`; every other scenario is the same engine with other numbers.

use serde::{Deserialize, Serialize};

use super::action::ActionFrame;
use super::observation::ObsLayout;
use super::reward::RewardKind;

/// What a UAV does. The engine's rules key off the role, never off a scenario name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UavRole {
    /// Destroys a SAM that is within its attack range; losing it fails the mission.
    Fighter,
    /// Reduces the range of every SAM within its jam range; losing it fails the mission.
    Jammer,
    /// Expendable: draws the SAM's fire so that a fighter can strike while it reloads.
    Decoy,
}

impl UavRole {
    /// Whether losing this unit fails the mission.
    pub fn expendable(self) -> bool {
        matches!(self, UavRole::Decoy)
    }

    /// Lower-case name used in APIs and metadata.
    pub fn as_str(self) -> &'static str {
        match self {
            UavRole::Fighter => "fighter",
            UavRole::Jammer => "jammer",
            UavRole::Decoy => "decoy",
        }
    }
}

/// One UAV of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UavSpec {
    /// What the unit does.
    pub role: UavRole,
    /// Maximum speed in m/s; the policy commands a fraction of it.
    pub max_speed_mps: f64,
    /// Attack range (fighter) or jam range (jammer) in km; unused for a decoy.
    pub range_km: f64,
    /// Nominal start position (x east, y north) in km.
    pub nominal_start: [f64; 2],
}

/// One SAM site of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SamSpec {
    /// Engagement range in km when not jammed.
    pub range_km: f64,
    /// Engagement range in km while jammed (equal to `range_km` if jamming has no effect).
    pub jammed_range_km: f64,
    /// Nominal position in km.
    pub nominal_pos: [f64; 2],
}

/// How initial situations are drawn on `reset` (paper eq. 14, Fig. 12).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Randomisation {
    /// Always the nominal start.
    None,
    /// Each start coordinate is nominal + U(−radius, radius).
    Local {
        /// Half-width of the perturbation in km.
        radius_km: f64,
    },
    /// Every unit anywhere on the map, subject to the start rules.
    Wide,
}

/// A complete scenario: everything the engine needs besides the actions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Name used by APIs and model metadata (`fighter-jammer`, `fighter-decoy`).
    pub name: String,
    /// Side of the square map [0, L]² in km.
    pub map_size_km: f64,
    /// Seconds per decision step.
    pub dt_s: f64,
    /// Step cap: reaching it truncates the episode (not a termination).
    pub max_steps: u32,
    /// Steps a SAM stays busy after firing before it can fire again.
    pub reengage_steps: u32,
    /// Lowest commanded speed as a fraction of max speed (the speed range is
    /// `[min_speed_frac, 1] × max`, inside the paper's (0, 1]).
    pub min_speed_frac: f64,
    /// A UAV must start this far outside every SAM's unjammed range when starts are
    /// randomised (a start inside the range is always refused).
    pub start_margin_km: f64,
    /// Randomised starts keep this far from the map edge.
    pub edge_margin_km: f64,
    /// The UAVs, in action and observation order.
    pub uavs: Vec<UavSpec>,
    /// The SAM sites.
    pub sams: Vec<SamSpec>,
    /// Reward function.
    pub reward: RewardKind,
    /// Observation layout.
    pub observation: ObsLayout,
    /// What the heading output is measured from (a model records it in its action
    /// layout; the paper's absolute frame unless a model says otherwise).
    #[serde(default)]
    pub action_frame: ActionFrame,
    /// Start randomisation used by `reset`.
    pub randomisation: Randomisation,
}

/// Built-in scenario names.
pub const SCENARIO_NAMES: [&str; 2] = ["fighter-jammer", "fighter-decoy"];

/// Default max speed of every UAV (sead-model.md): 250 m/s, 1 km per 4 s step.
pub const DEFAULT_MAX_SPEED_MPS: f64 = 250.0;

impl Scenario {
    fn base(name: &str, uavs: Vec<UavSpec>, sams: Vec<SamSpec>) -> Scenario {
        Scenario {
            name: name.to_string(),
            map_size_km: 100.0,
            dt_s: 4.0,
            max_steps: 1000,
            reengage_steps: 10,
            min_speed_frac: 0.05,
            start_margin_km: 2.0,
            edge_margin_km: 1.0,
            uavs,
            sams,
            reward: RewardKind::Shaped,
            observation: ObsLayout::Markov,
            action_frame: ActionFrame::Absolute,
            randomisation: Randomisation::Local { radius_km: 10.0 },
        }
    }

    /// Paper §5.2: a fighter (attack 30 km) and a jammer (jam 50 km) against a SAM whose
    /// 40 km range shrinks to 25 km while jammed.
    pub fn fighter_jammer() -> Scenario {
        Scenario::base(
            "fighter-jammer",
            vec![
                UavSpec {
                    role: UavRole::Fighter,
                    max_speed_mps: DEFAULT_MAX_SPEED_MPS,
                    range_km: 30.0,
                    nominal_start: [40.0, 40.0],
                },
                UavSpec {
                    role: UavRole::Jammer,
                    max_speed_mps: DEFAULT_MAX_SPEED_MPS,
                    range_km: 50.0,
                    nominal_start: [30.0, 30.0],
                },
            ],
            vec![SamSpec {
                range_km: 40.0,
                jammed_range_km: 25.0,
                nominal_pos: [80.0, 80.0],
            }],
        )
    }

    /// Paper §5.3: a fighter (attack 20 km) and an expendable decoy against a SAM of
    /// range 20 km that reloads for `reengage_steps` after each shot.
    pub fn fighter_decoy() -> Scenario {
        Scenario::base(
            "fighter-decoy",
            vec![
                UavSpec {
                    role: UavRole::Fighter,
                    max_speed_mps: DEFAULT_MAX_SPEED_MPS,
                    range_km: 20.0,
                    nominal_start: [40.0, 40.0],
                },
                UavSpec {
                    role: UavRole::Decoy,
                    max_speed_mps: DEFAULT_MAX_SPEED_MPS,
                    range_km: 0.0,
                    nominal_start: [30.0, 30.0],
                },
            ],
            vec![SamSpec {
                range_km: 20.0,
                jammed_range_km: 20.0,
                nominal_pos: [80.0, 80.0],
            }],
        )
    }

    /// A built-in scenario by name.
    pub fn by_name(name: &str) -> Option<Scenario> {
        match name {
            "fighter-jammer" => Some(Scenario::fighter_jammer()),
            "fighter-decoy" => Some(Scenario::fighter_decoy()),
            _ => None,
        }
    }

    /// Length of the action vector: heading and speed per UAV.
    pub fn act_dim(&self) -> usize {
        2 * self.uavs.len()
    }

    /// Length of the observation vector under this scenario's layout.
    pub fn obs_dim(&self) -> usize {
        self.observation.dim(self)
    }

    /// Whether any UAV of this scenario jams.
    pub fn has_jammer(&self) -> bool {
        self.uavs.iter().any(|u| u.role == UavRole::Jammer)
    }

    /// Distance flown in one step at full speed, km.
    pub fn max_step_km(&self, uav: usize) -> f64 {
        self.uavs[uav].max_speed_mps * self.dt_s / 1000.0
    }

    /// Checks the scenario's own consistency; each problem is named.
    pub fn validate(&self) -> Result<(), Vec<String>> {
        let mut problems = Vec::new();
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !pos(self.map_size_km) {
            problems.push("map_size_km must be a positive number".to_string());
        }
        if !pos(self.dt_s) {
            problems.push("dt_s must be a positive number".to_string());
        }
        if self.max_steps == 0 {
            problems.push("max_steps must be at least 1".to_string());
        }
        if !(self.min_speed_frac > 0.0 && self.min_speed_frac <= 1.0) {
            problems.push("min_speed_frac must lie in (0, 1]".to_string());
        }
        if self.uavs.is_empty() || !self.uavs.iter().any(|u| u.role == UavRole::Fighter) {
            problems.push("a scenario needs at least one fighter".to_string());
        }
        if self.sams.is_empty() {
            problems.push("a scenario needs at least one SAM".to_string());
        }
        for (i, u) in self.uavs.iter().enumerate() {
            if !pos(u.max_speed_mps) {
                problems.push(format!("uavs[{i}].max_speed_mps must be positive"));
            }
            if u.role != UavRole::Decoy && !pos(u.range_km) {
                problems.push(format!("uavs[{i}].range_km must be positive"));
            }
        }
        for (i, s) in self.sams.iter().enumerate() {
            if !pos(s.range_km) || !pos(s.jammed_range_km) || s.jammed_range_km > s.range_km {
                problems.push(format!(
                    "sams[{i}]: need 0 < jammed_range_km <= range_km, got {} and {}",
                    s.jammed_range_km, s.range_km
                ));
            }
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(problems)
        }
    }
}
