//! Scenarios as data: which units take part, their ranges and speeds, the time step,
//! the step cap, the reward and observation in use and how starts are randomised.
//!
//! The two scenarios of the paper (§5.1 and §5.3) are built in with the parameters of
//! `sead-model.md`; every other scenario is the same engine with other numbers.

use serde::{Deserialize, Serialize};

use super::action::ActionFrame;
pub use super::flight::{FlightLimits, G_MPS2};
use super::observation::ObsLayout;
pub use super::package::{
    Package, PackageLimits, STRIKE_ATTACK_KM, STRIKE_JAM_KM, STRIKE_LIMITS, STRIKE_MAP_KM,
    STRIKE_MAX_STEPS, STRIKE_SAM_JAMMED_KM, STRIKE_SAM_KM, STRIKE_SAM_SPACING_KM,
    STRIKE_START_MARGIN_KM,
};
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
    /// Weapons a fighter carries (`None`: unlimited, the paper's rule): each SAM it
    /// destroys costs one, and with none left it cannot fire.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weapons: Option<u32>,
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
    /// Steps this SAM stays busy after firing (`None`: the scenario's
    /// `reengage_steps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reengage_steps: Option<u32>,
}

/// Which rules a scenario's random starts and lower bound follow. The engagement rules
/// are one engine for every family.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// The paper's scenarios: one fighter and one partner against one SAM (`wide`
    /// starts anywhere on the map; the bound of the two scenarios).
    #[default]
    Paper,
    /// Several UAVs against several SAMs (`sead-model.md`'s `strike` family: `wide`
    /// starts put the SAMs in the map's east half and the UAVs in its west third; the
    /// family's bound).
    Strike,
}

impl Family {
    /// Lower-case name used in APIs and metadata.
    pub fn as_str(self) -> &'static str {
        match self {
            Family::Paper => "paper",
            Family::Strike => "strike",
        }
    }

    fn is_paper(&self) -> bool {
        *self == Family::Paper
    }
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
    /// Fixed-wing flight limits; `None` is the paper's unlimited kinematics. A limited
    /// scenario takes the `turn` action frame, and only it does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flight: Option<FlightLimits>,
    /// Start randomisation used by `reset`.
    pub randomisation: Randomisation,
    /// Which rules the random starts and the lower bound follow (the paper's unless
    /// said).
    #[serde(default, skip_serializing_if = "Family::is_paper")]
    pub family: Family,
    /// Least distance, km, that a fighter or jammer keeps outside a ready SAM's current
    /// range: closer is the failure `too_close` (the planner's safety buffer, asked for
    /// by a plan request; 0, the default, is the paper's rule, which only forbids being
    /// inside the range).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub clearance_km: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// The largest clearance a scenario takes, km.
pub const MAX_CLEARANCE_KM: f64 = 10.0;

/// Built-in scenario names of the paper's family.
pub const SCENARIO_NAMES: [&str; 4] = [
    "fighter-jammer",
    "fighter-decoy",
    "fighter-jammer-fixed-wing",
    "fighter-decoy-fixed-wing",
];

/// Built-in scenario names of the `strike` family (its default package).
pub const STRIKE_NAMES: [&str; 2] = ["strike", "strike-fixed-wing"];

/// The name suffix of a built-in scenario's fixed-wing variant.
pub const FIXED_WING_SUFFIX: &str = "-fixed-wing";

/// Default max speed of every UAV (sead-model.md): 250 m/s, 1 km per 4 s step.
pub const DEFAULT_MAX_SPEED_MPS: f64 = 250.0;

impl Scenario {
    pub(super) fn base(name: &str, uavs: Vec<UavSpec>, sams: Vec<SamSpec>) -> Scenario {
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
            flight: None,
            randomisation: Randomisation::Local { radius_km: 10.0 },
            family: Family::Paper,
            clearance_km: 0.0,
        }
    }

    /// The fixed-wing variant of `self`: the same units and SAMs under
    /// [`FlightLimits::jet_uav`], with the `turn` action frame and the `ego_flight`
    /// observation (the `unit` layout stays: its rows already see heading and speed),
    /// and randomised starts kept 8 km outside every SAM's range (so that a UAV starting
    /// toward a SAM at the start speed can always turn away).
    pub fn fixed_wing(mut self) -> Scenario {
        self.name = format!("{}{FIXED_WING_SUFFIX}", self.name);
        self.flight = Some(FlightLimits::jet_uav());
        self.action_frame = ActionFrame::Turn;
        if !matches!(self.observation, ObsLayout::Unit | ObsLayout::UnitTarget) {
            self.observation = ObsLayout::EgoFlight;
        }
        self.start_margin_km = self.start_margin_km.max(8.0);
        self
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
                    weapons: None,
                },
                UavSpec {
                    role: UavRole::Jammer,
                    max_speed_mps: DEFAULT_MAX_SPEED_MPS,
                    range_km: 50.0,
                    nominal_start: [30.0, 30.0],
                    weapons: None,
                },
            ],
            vec![SamSpec {
                range_km: 40.0,
                jammed_range_km: 25.0,
                nominal_pos: [80.0, 80.0],
                reengage_steps: None,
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
                    weapons: None,
                },
                UavSpec {
                    role: UavRole::Decoy,
                    max_speed_mps: DEFAULT_MAX_SPEED_MPS,
                    range_km: 0.0,
                    nominal_start: [30.0, 30.0],
                    weapons: None,
                },
            ],
            vec![SamSpec {
                range_km: 20.0,
                jammed_range_km: 20.0,
                nominal_pos: [80.0, 80.0],
                reengage_steps: None,
            }],
        )
    }

    /// Steps SAM `j` stays busy after firing: its own re-engagement, else the
    /// scenario's.
    pub fn reengage_steps_of(&self, j: usize) -> u32 {
        self.sams[j].reengage_steps.unwrap_or(self.reengage_steps)
    }

    /// A built-in scenario by name.
    pub fn by_name(name: &str) -> Option<Scenario> {
        match name {
            "fighter-jammer" => Some(Scenario::fighter_jammer()),
            "fighter-decoy" => Some(Scenario::fighter_decoy()),
            "fighter-jammer-fixed-wing" => Some(Scenario::fighter_jammer().fixed_wing()),
            "fighter-decoy-fixed-wing" => Some(Scenario::fighter_decoy().fixed_wing()),
            "strike" => Some(Scenario::strike(Package::DEFAULT, STRIKE_MAP_KM)),
            "strike-fixed-wing" => {
                Some(Scenario::strike(Package::DEFAULT, STRIKE_MAP_KM).fixed_wing())
            }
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

    /// Rows the policy takes one at a time per observation (one per UAV under the
    /// `unit` layout, else 1).
    pub fn policy_rows(&self) -> usize {
        self.observation.rows(self)
    }

    /// Length of one row the policy takes: what a model's `obs_dim` must be.
    pub fn policy_obs_dim(&self) -> usize {
        self.obs_dim() / self.policy_rows()
    }

    /// Length of one row the policy answers: what a model's `act_dim` must be.
    pub fn policy_act_dim(&self) -> usize {
        self.act_dim() / self.policy_rows()
    }

    /// UAV `i`'s name in captions, legends and labels: its role in the paper's
    /// scenarios (one of each), its role and index in a `strike` package (`fighter 0`,
    /// `jammer 3`: the index is the `uav` of the answer's fields).
    pub fn unit_name(&self, i: usize) -> String {
        let role = self.uavs[i].role.as_str();
        match self.family {
            Family::Paper => role.to_string(),
            Family::Strike => format!("{role} {i}"),
        }
    }

    /// Whether any UAV of this scenario jams.
    pub fn has_jammer(&self) -> bool {
        self.uavs.iter().any(|u| u.role == UavRole::Jammer)
    }

    /// Distance flown in one step at full speed, km.
    pub fn max_step_km(&self, uav: usize) -> f64 {
        self.uavs[uav].max_speed_mps * self.dt_s / 1000.0
    }

    /// The checks of the units' make-up: a strike package within the family's limits,
    /// weapons only on fighters.
    fn package_problems(&self, problems: &mut Vec<String>) {
        if self.family == Family::Strike {
            let (p, lim) = (self.package(), STRIKE_LIMITS);
            for (what, n, lo, hi) in [
                ("fighters", p.fighters, 1, lim.fighters),
                ("jammers", p.jammers, 0, lim.jammers),
                ("decoys", p.decoys, 0, lim.decoys),
                ("SAMs", p.sams, 1, lim.sams),
            ] {
                if n < lo || n > hi {
                    problems.push(format!(
                        "a strike package takes {lo} to {hi} {what}, got {n}"
                    ));
                }
            }
        }
        for (i, u) in self.uavs.iter().enumerate() {
            if u.weapons.is_some() && u.role != UavRole::Fighter {
                problems.push(format!(
                    "uavs[{i}]: only a fighter carries weapons, this is a {}",
                    u.role.as_str()
                ));
            }
        }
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
        self.package_problems(&mut problems);
        if !(0.0..=MAX_CLEARANCE_KM).contains(&self.clearance_km) {
            problems.push(format!(
                "clearance_km must lie in [0, {MAX_CLEARANCE_KM}], got {}",
                self.clearance_km
            ));
        }
        if let Some(f) = &self.flight {
            let max_speeds: Vec<f64> = self.uavs.iter().map(|u| u.max_speed_mps).collect();
            f.problems(&max_speeds, self.dt_s, &mut problems);
        }
        if self.flight.is_some() != (self.action_frame == ActionFrame::Turn) {
            problems.push(format!(
                "action frame `{}` does not fit {}: a scenario with flight limits takes \
                 the `turn` frame, and only it does",
                self.action_frame.as_str(),
                if self.flight.is_some() {
                    "flight limits"
                } else {
                    "the unlimited kinematics"
                }
            ));
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(problems)
        }
    }
}
