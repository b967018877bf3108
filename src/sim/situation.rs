//! Where every unit starts (a [`Situation`]), its check against a scenario, and a
//! [`Mission`]: a scenario with a situation that has passed that check, so that
//! whatever takes a `Mission` never validates again.

use serde::{Deserialize, Serialize};

use super::action::{wrap_pi, Command};
use super::allocation::Allocation;
use super::scenario::{Scenario, UavRole};
use super::state::{SamState, State, UavState};
use crate::fields::FieldErrors;

/// Positions of every unit at t = 0: the input of a plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Situation {
    /// UAV start positions in km, in the scenario's UAV order.
    pub uavs: Vec<[f64; 2]>,
    /// SAM positions in km, in the scenario's SAM order.
    pub sams: Vec<[f64; 2]>,
}

impl Situation {
    /// The scenario's nominal start.
    pub fn nominal(scenario: &Scenario) -> Situation {
        Situation {
            uavs: scenario.uavs.iter().map(|u| u.nominal_start).collect(),
            sams: scenario.sams.iter().map(|s| s.nominal_pos).collect(),
        }
    }

    /// Every reason this situation cannot start an episode of `scenario`, each naming
    /// the field (`uavs[1]`, `sams[0]`) and why. Empty when it is valid.
    pub fn problems(&self, scenario: &Scenario) -> FieldErrors {
        let mut out = FieldErrors::new();
        self.check_counts(scenario, &mut out);
        let sams_ok: Vec<bool> = self
            .sams
            .iter()
            .enumerate()
            .map(|(j, p)| check_position(format!("sams[{j}]"), p, scenario, &mut out))
            .collect();
        for (i, p) in self.uavs.iter().enumerate() {
            if !check_position(format!("uavs[{i}]"), p, scenario, &mut out) {
                continue;
            }
            for (j, (s, spec)) in self.sams.iter().zip(&scenario.sams).enumerate() {
                let d = dist(p, s);
                if sams_ok[j] && d <= spec.range_km {
                    out.push(
                        format!("uavs[{i}]"),
                        format!(
                            "starts {d:.2} km from sams[{j}], inside its {} km range at t = 0",
                            spec.range_km
                        ),
                    );
                }
            }
        }
        out
    }

    fn check_counts(&self, scenario: &Scenario, out: &mut FieldErrors) {
        if self.uavs.len() != scenario.uavs.len() {
            let roles: Vec<&str> = scenario.uavs.iter().map(|u| u.role.as_str()).collect();
            out.push(
                "uavs",
                format!(
                    "scenario {} needs {} UAVs ({}), got {}",
                    scenario.name,
                    scenario.uavs.len(),
                    roles.join(", "),
                    self.uavs.len()
                ),
            );
        }
        if self.sams.len() != scenario.sams.len() {
            out.push(
                "sams",
                format!(
                    "scenario {} needs {} SAMs, got {}",
                    scenario.name,
                    scenario.sams.len(),
                    self.sams.len()
                ),
            );
        }
    }
}

/// Whether `p` is a finite point on the map; records why not under `field`.
fn check_position(field: String, p: &[f64; 2], scenario: &Scenario, out: &mut FieldErrors) -> bool {
    let l = scenario.map_size_km;
    if !p[0].is_finite() || !p[1].is_finite() {
        out.push(field, "coordinates must be finite numbers");
        return false;
    }
    if p[0] < 0.0 || p[0] > l || p[1] < 0.0 || p[1] > l {
        out.push(
            field,
            format!("({}, {}) km is outside the map [0, {l}]²", p[0], p[1]),
        );
        return false;
    }
    true
}

fn dist(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// A mission under way, as a client reports it: what a re-plan starts from (issue 14).
/// Mission time is counted in whole steps; a UAV that is not alive was destroyed (one
/// that left the map ended the mission).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Underway {
    /// Steps flown so far (the elapsed time is `step × dt_s`).
    pub step: u32,
    /// Every UAV, in the scenario's order.
    pub uavs: Vec<UavNow>,
    /// Every SAM, in the scenario's order.
    pub sams: Vec<SamNow>,
}

/// One UAV of a mission under way.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UavNow {
    /// Position, km.
    pub pos: [f64; 2],
    /// Math heading flown now, rad (counter-clockwise from east).
    pub heading_rad: f64,
    /// Speed flown now, m/s.
    pub speed_mps: f64,
    /// Not destroyed.
    pub alive: bool,
    /// A fighter's weapons left (`None`: unlimited).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weapons: Option<u32>,
}

/// One SAM of a mission under way.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SamNow {
    /// Position, km.
    pub pos: [f64; 2],
    /// Not destroyed.
    pub alive: bool,
    /// Steps it still cannot fire (its re-engagement timer; 0 = ready).
    pub cooldown_steps: u32,
}

impl Underway {
    /// The mission under way that `state` is (what a client reads off a plan).
    pub fn of_state(state: &State) -> Underway {
        Underway {
            step: state.step,
            uavs: state
                .uavs
                .iter()
                .map(|u| UavNow {
                    pos: [u.pos.x, u.pos.y],
                    heading_rad: u.last_command.heading_rad,
                    speed_mps: u.last_command.speed_mps,
                    alive: u.alive,
                    weapons: u.weapons,
                })
                .collect(),
            sams: state
                .sams
                .iter()
                .map(|s| SamNow {
                    pos: [s.pos.x, s.pos.y],
                    alive: s.alive,
                    cooldown_steps: s.cooldown,
                })
                .collect(),
        }
    }

    /// The positions, as a situation (what pictures and maps draw the re-plan from).
    pub fn situation(&self) -> Situation {
        Situation {
            uavs: self.uavs.iter().map(|u| u.pos).collect(),
            sams: self.sams.iter().map(|s| s.pos).collect(),
        }
    }

    /// Every reason this cannot be a state of a mission of `scenario` still under way,
    /// each naming its field (`uavs[0].speed_mps`) and why. Empty when it is one.
    ///
    /// Long because it is a list of independent checks, one per rule a state must keep,
    /// read top to bottom.
    pub fn problems(&self, scenario: &Scenario) -> FieldErrors {
        let mut out = FieldErrors::new();
        let situation = self.situation();
        situation.check_counts(scenario, &mut out);
        if !out.is_empty() {
            return out;
        }
        if self.step >= scenario.max_steps {
            out.push(
                "t_s",
                format!(
                    "step {} is at or past the step cap of {}: the mission is over",
                    self.step, scenario.max_steps
                ),
            );
        }
        for (j, s) in self.sams.iter().enumerate() {
            let f = format!("sams[{j}]");
            check_position(format!("{f}.position"), &s.pos, scenario, &mut out);
            if s.cooldown_steps > scenario.reengage_steps_of(j) {
                out.push(
                    format!("{f}.cooldown_s"),
                    format!(
                        "{} steps exceed the re-engagement time of {} steps",
                        s.cooldown_steps,
                        scenario.reengage_steps_of(j)
                    ),
                );
            }
            if !s.alive && s.cooldown_steps > 0 {
                out.push(
                    format!("{f}.cooldown_s"),
                    "a destroyed SAM has no re-engagement timer",
                );
            }
        }
        if self.sams.iter().all(|s| !s.alive) {
            out.push(
                "sams",
                "every SAM is destroyed: the mission has succeeded, nothing is left to plan",
            );
        }
        for (i, (u, spec)) in self.uavs.iter().zip(&scenario.uavs).enumerate() {
            let f = format!("uavs[{i}]");
            if !u.alive && !spec.role.expendable() {
                out.push(
                    format!("{f}.alive"),
                    format!(
                        "the {} is lost, so the mission has failed: nothing is left to plan",
                        spec.role.as_str()
                    ),
                );
            }
            // A lost unit stays where it was lost, and the observations still read its
            // position (and, under flight limits, its last heading and speed): every
            // unit is checked alike.
            let on_map = check_position(format!("{f}.position"), &u.pos, scenario, &mut out);
            if !u.heading_rad.is_finite() {
                out.push(format!("{f}.heading_math_rad"), "must be a finite number");
            }
            let (lo, hi) = match &scenario.flight {
                Some(fl) => (fl.min_speed_mps, spec.max_speed_mps),
                None => (0.0, spec.max_speed_mps),
            };
            if !(u.speed_mps >= lo && u.speed_mps <= hi) {
                let why = if scenario.flight.is_some() {
                    " (the flight limits' stall floor and the UAV's top speed)"
                } else {
                    ""
                };
                out.push(
                    format!("{f}.speed_mps"),
                    format!("{} m/s is outside [{lo}, {hi}]{why}", u.speed_mps),
                );
            }
            if !u.alive || !on_map {
                continue;
            }
            for (j, (s, sspec)) in self.sams.iter().zip(&scenario.sams).enumerate() {
                if !s.alive {
                    continue;
                }
                let d = dist(&u.pos, &s.pos);
                if spec.role == UavRole::Fighter && d <= spec.range_km {
                    out.push(
                        f.clone(),
                        format!(
                            "is {d:.2} km from sams[{j}], inside its own {} km attack range: \
                             that SAM would already be destroyed",
                            spec.range_km
                        ),
                    );
                } else if self.step == 0 && d <= sspec.range_km {
                    out.push(
                        f.clone(),
                        format!(
                            "starts {d:.2} km from sams[{j}], inside its {} km range at t = 0",
                            sspec.range_km
                        ),
                    );
                }
            }
        }
        out
    }

    /// The engine's state (jamming recomputed from the positions, as the step that
    /// led here computed it: a lost jammer would have ended the mission).
    fn to_state(&self, scenario: &Scenario) -> State {
        let mut st = State {
            step: self.step,
            uavs: self
                .uavs
                .iter()
                .map(|u| UavState {
                    pos: u.pos.into(),
                    alive: u.alive,
                    left_map: false,
                    weapons: u.weapons,
                    last_command: Command {
                        // A heading already in (−π, π] is taken as it is, bit for bit.
                        heading_rad: if u.heading_rad > -std::f64::consts::PI
                            && u.heading_rad <= std::f64::consts::PI
                        {
                            u.heading_rad
                        } else {
                            wrap_pi(u.heading_rad)
                        },
                        speed_mps: u.speed_mps,
                    },
                })
                .collect(),
            sams: self
                .sams
                .iter()
                .map(|s| SamState {
                    pos: s.pos.into(),
                    alive: s.alive,
                    jammed: false,
                    cooldown: s.cooldown_steps,
                })
                .collect(),
        };
        super::engine::update_jamming_quietly(scenario, &mut st);
        st
    }
}

/// A scenario and a situation that fits it: checked once, when it is made, and never
/// again (the planner, the service and the batched engines take it as proof). A
/// mission may also be one under way ([`Mission::resume`]): then it starts from that
/// state, and its situation is where the units are now.
#[derive(Clone, Debug, PartialEq)]
pub struct Mission {
    scenario: Scenario,
    situation: Situation,
    resumed: Option<State>,
    /// The allocation to fly under (the `unit_target` layout's; `None`: the proposal
    /// for the start), fitted to the scenario when set.
    allocation: Option<Allocation>,
}

impl Mission {
    /// Checks `situation` against `scenario` and `scenario` itself, reporting every
    /// problem at once (the scenario's under the field `scenario`).
    pub fn new(scenario: Scenario, situation: Situation) -> Result<Mission, FieldErrors> {
        let mut errors = FieldErrors::new();
        if let Err(problems) = scenario.validate() {
            for p in problems {
                errors.push("scenario", p);
            }
        }
        errors.extend(situation.problems(&scenario));
        errors.or_ok(Mission {
            scenario,
            situation,
            resumed: None,
            allocation: None,
        })
    }

    /// Checks a mission under way against `scenario` (and the scenario itself),
    /// reporting every problem at once: the mission from there on.
    pub fn resume(scenario: Scenario, now: &Underway) -> Result<Mission, FieldErrors> {
        let mut errors = FieldErrors::new();
        if let Err(problems) = scenario.validate() {
            for p in problems {
                errors.push("scenario", p);
            }
        }
        errors.extend(now.problems(&scenario));
        if !errors.is_empty() {
            return Err(errors);
        }
        let state = now.to_state(&scenario);
        Ok(Mission {
            situation: now.situation(),
            scenario,
            resumed: Some(state),
            allocation: None,
        })
    }

    /// The state a resumed mission starts from (`None` for one from t = 0).
    pub fn resumed(&self) -> Option<&State> {
        self.resumed.as_ref()
    }

    /// The step the mission's plan starts at: 0, or the step of the state it resumed.
    pub fn start_step(&self) -> u32 {
        self.resumed.as_ref().map_or(0, |s| s.step)
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The start.
    pub fn situation(&self) -> &Situation {
        &self.situation
    }

    /// The allocation its rollouts fly under, when one was chosen.
    pub fn allocation(&self) -> Option<&Allocation> {
        self.allocation.as_ref()
    }

    /// The same mission flown under `allocation` (the planner's chosen one); `None`
    /// unless the scenario's layout reads one and the allocation fits its units.
    pub fn with_allocation(&self, allocation: Allocation) -> Option<Mission> {
        allocation.fits(&self.scenario).then(|| Mission {
            allocation: Some(allocation),
            ..self.clone()
        })
    }
}
