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

    fn problems(&self, uavs: &[UavSpec], dt_s: f64, out: &mut Vec<String>) {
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
        for (i, u) in uavs.iter().enumerate() {
            if u.max_speed_mps < self.min_speed_mps {
                out.push(format!(
                    "uavs[{i}].max_speed_mps ({}) is below flight.min_speed_mps ({})",
                    u.max_speed_mps, self.min_speed_mps
                ));
            }
            if !(self.start_speed_mps >= self.min_speed_mps
                && self.start_speed_mps <= u.max_speed_mps)
            {
                out.push(format!(
                    "flight.start_speed_mps ({}) must lie in [{}, {}] for uavs[{i}]",
                    self.start_speed_mps, self.min_speed_mps, u.max_speed_mps
                ));
            }
        }
    }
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

/// Built-in scenario names.
pub const SCENARIO_NAMES: [&str; 4] = [
    "fighter-jammer",
    "fighter-decoy",
    "fighter-jammer-fixed-wing",
    "fighter-decoy-fixed-wing",
];

/// The name suffix of a built-in scenario's fixed-wing variant.
pub const FIXED_WING_SUFFIX: &str = "-fixed-wing";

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
            flight: None,
            randomisation: Randomisation::Local { radius_km: 10.0 },
            clearance_km: 0.0,
        }
    }

    /// The fixed-wing variant of `self`: the same units and SAMs under
    /// [`FlightLimits::jet_uav`], with the `turn` action frame and the `ego_flight`
    /// observation, and randomised starts kept 8 km outside every SAM's range (so that a
    /// UAV starting toward a SAM at the start speed can always turn away).
    pub fn fixed_wing(mut self) -> Scenario {
        self.name = format!("{}{FIXED_WING_SUFFIX}", self.name);
        self.flight = Some(FlightLimits::jet_uav());
        self.action_frame = ActionFrame::Turn;
        self.observation = ObsLayout::EgoFlight;
        self.start_margin_km = 8.0;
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
            "fighter-jammer-fixed-wing" => Some(Scenario::fighter_jammer().fixed_wing()),
            "fighter-decoy-fixed-wing" => Some(Scenario::fighter_decoy().fixed_wing()),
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
        if !(0.0..=MAX_CLEARANCE_KM).contains(&self.clearance_km) {
            problems.push(format!(
                "clearance_km must lie in [0, {MAX_CLEARANCE_KM}], got {}",
                self.clearance_km
            ));
        }
        if let Some(f) = &self.flight {
            f.problems(&self.uavs, self.dt_s, &mut problems);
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
