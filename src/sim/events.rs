//! What can happen in an episode and how one ends, each with its one name.
//!
//! The names defined here (`success`, `failure`, `truncated`; `shot_down`, `left_map`,
//! `too_close`;
//! `jamming_on`, …, `left_map`) are the product's vocabulary: the JSON answer, GeoJSON,
//! the pictures' `data-` attributes, metrics labels, the CLI and the evaluation all
//! spell an outcome or an event through [`OutcomeStatus::as_str`],
//! [`FailureReason::as_str`] and [`EventKind::name`], never by typing the string again.
//! The serde forms of these enums use the same names (a test checks).

use serde::{Deserialize, Serialize};

use super::scenario::{Scenario, UavRole};

/// Why an episode failed.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "reason")]
pub enum Failure {
    /// A non-expendable UAV was destroyed.
    ShotDown {
        /// Index of the UAV.
        uav: usize,
        /// Index of the SAM that fired.
        by_sam: usize,
    },
    /// A UAV left the map.
    LeftMap {
        /// Index of the UAV.
        uav: usize,
    },
    /// A fighter or jammer came within the scenario's clearance of a ready SAM's
    /// current range (never with the default clearance 0).
    TooClose {
        /// Index of the UAV.
        uav: usize,
        /// Index of the SAM it came too close to (named as `shot_down`'s, so the
        /// answer's `by_sam` is one field).
        by_sam: usize,
    },
    /// The live fighters' weapons left are fewer than the live SAMs (only with
    /// `weapons` given; the `strike` family).
    OutOfWeapons,
}

impl Failure {
    /// The reason, without its details.
    pub fn reason(&self) -> FailureReason {
        match self {
            Failure::ShotDown { .. } => FailureReason::ShotDown,
            Failure::LeftMap { .. } => FailureReason::LeftMap,
            Failure::TooClose { .. } => FailureReason::TooClose,
            Failure::OutOfWeapons => FailureReason::OutOfWeapons,
        }
    }

    /// The UAV lost (none when the weapons ran out).
    pub fn uav(&self) -> Option<usize> {
        match *self {
            Failure::ShotDown { uav, .. }
            | Failure::LeftMap { uav }
            | Failure::TooClose { uav, .. } => Some(uav),
            Failure::OutOfWeapons => None,
        }
    }

    /// The SAM that fired, for `shot_down`; the SAM it came too close to, for
    /// `too_close`.
    pub fn by_sam(&self) -> Option<usize> {
        match *self {
            Failure::ShotDown { by_sam, .. } => Some(by_sam),
            Failure::TooClose { by_sam, .. } => Some(by_sam),
            Failure::LeftMap { .. } | Failure::OutOfWeapons => None,
        }
    }
}

/// Why an episode failed, as a name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureReason {
    /// A fighter or jammer was shot down (a decoy is expendable).
    ShotDown,
    /// A UAV left the map.
    LeftMap,
    /// A fighter or jammer came within the clearance of a ready SAM's range.
    TooClose,
    /// The fighters' weapons left are fewer than the live SAMs.
    OutOfWeapons,
}

impl FailureReason {
    /// Every reason.
    pub const ALL: [FailureReason; 4] = [
        FailureReason::ShotDown,
        FailureReason::LeftMap,
        FailureReason::TooClose,
        FailureReason::OutOfWeapons,
    ];

    /// The reason's name: `shot_down`, `left_map`, `too_close` or `out_of_weapons`.
    pub fn as_str(self) -> &'static str {
        match self {
            FailureReason::ShotDown => "shot_down",
            FailureReason::LeftMap => "left_map",
            FailureReason::TooClose => "too_close",
            FailureReason::OutOfWeapons => "out_of_weapons",
        }
    }
}

/// How an episode ended.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "status")]
pub enum Outcome {
    /// Every SAM destroyed and no non-expendable UAV lost.
    Success,
    /// The mission failed.
    Failure {
        /// Why.
        #[serde(flatten)]
        failure: Failure,
    },
    /// The step cap was reached first (a truncation, not a termination).
    Truncated,
}

impl Outcome {
    /// The status, without the failure's details.
    pub fn status(&self) -> OutcomeStatus {
        match self {
            Outcome::Success => OutcomeStatus::Success,
            Outcome::Failure { .. } => OutcomeStatus::Failure,
            Outcome::Truncated => OutcomeStatus::Truncated,
        }
    }

    /// The failure, if the mission failed.
    pub fn failure(&self) -> Option<&Failure> {
        match self {
            Outcome::Failure { failure } => Some(failure),
            _ => None,
        }
    }

    /// Whether the mission succeeded.
    pub fn is_success(&self) -> bool {
        matches!(self, Outcome::Success)
    }

    /// A human phrase for pictures and summaries: `success`, `failure: shot down`,
    /// `truncated at the step cap`.
    pub fn caption(&self) -> String {
        match self {
            Outcome::Success => OutcomeStatus::Success.as_str().to_string(),
            Outcome::Truncated => "truncated at the step cap".to_string(),
            Outcome::Failure { failure } => format!(
                "{}: {}",
                OutcomeStatus::Failure.as_str(),
                failure.reason().as_str().replace('_', " ")
            ),
        }
    }
}

/// How an episode ended, as a name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeStatus {
    /// Every SAM destroyed.
    Success,
    /// A fighter or jammer lost (or within the clearance), or a UAV off the map.
    Failure,
    /// The step cap reached first.
    Truncated,
}

impl OutcomeStatus {
    /// Every status.
    pub const ALL: [OutcomeStatus; 3] = [
        OutcomeStatus::Success,
        OutcomeStatus::Failure,
        OutcomeStatus::Truncated,
    ];

    /// The status's name: `success`, `failure` or `truncated`.
    pub fn as_str(self) -> &'static str {
        match self {
            OutcomeStatus::Success => "success",
            OutcomeStatus::Failure => "failure",
            OutcomeStatus::Truncated => "truncated",
        }
    }
}

/// Something that happened during a step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum EventKind {
    /// A SAM became jammed.
    JammingOn {
        /// The SAM.
        sam: usize,
    },
    /// A SAM stopped being jammed.
    JammingOff {
        /// The SAM.
        sam: usize,
    },
    /// A SAM fired at a UAV (which is destroyed at once).
    SamEngaged {
        /// The SAM.
        sam: usize,
        /// The UAV it fired at.
        uav: usize,
    },
    /// A UAV was destroyed by a SAM.
    UavDestroyed {
        /// The UAV.
        uav: usize,
        /// The SAM that fired.
        by_sam: usize,
    },
    /// A SAM finished reloading and can fire again.
    SamReady {
        /// The SAM.
        sam: usize,
    },
    /// A SAM was destroyed by a fighter.
    SamDestroyed {
        /// The SAM.
        sam: usize,
        /// The fighter.
        by_uav: usize,
    },
    /// A UAV left the map.
    LeftMap {
        /// The UAV.
        uav: usize,
    },
}

impl EventKind {
    /// Every event name, in the order of the variants.
    pub const NAMES: [&'static str; 7] = [
        "jamming_on",
        "jamming_off",
        "sam_engaged",
        "uav_destroyed",
        "sam_ready",
        "sam_destroyed",
        "left_map",
    ];

    /// The event's name: one of [`EventKind::NAMES`].
    pub fn name(&self) -> &'static str {
        let k = match self {
            EventKind::JammingOn { .. } => 0,
            EventKind::JammingOff { .. } => 1,
            EventKind::SamEngaged { .. } => 2,
            EventKind::UavDestroyed { .. } => 3,
            EventKind::SamReady { .. } => 4,
            EventKind::SamDestroyed { .. } => 5,
            EventKind::LeftMap { .. } => 6,
        };
        Self::NAMES[k]
    }

    /// The SAM concerned, if any (for `uav_destroyed`, the SAM that fired).
    pub fn sam(&self) -> Option<usize> {
        match *self {
            EventKind::JammingOn { sam }
            | EventKind::JammingOff { sam }
            | EventKind::SamEngaged { sam, .. }
            | EventKind::SamReady { sam }
            | EventKind::SamDestroyed { sam, .. } => Some(sam),
            EventKind::UavDestroyed { by_sam, .. } => Some(by_sam),
            EventKind::LeftMap { .. } => None,
        }
    }

    /// The UAV concerned, if any (for `sam_destroyed`, the fighter that fired).
    pub fn uav(&self) -> Option<usize> {
        match *self {
            EventKind::SamEngaged { uav, .. }
            | EventKind::UavDestroyed { uav, .. }
            | EventKind::LeftMap { uav } => Some(uav),
            EventKind::SamDestroyed { by_uav, .. } => Some(by_uav),
            EventKind::JammingOn { .. }
            | EventKind::JammingOff { .. }
            | EventKind::SamReady { .. } => None,
        }
    }

    /// A human caption for pictures: `jamming on`, `decoy lost`, `SAM destroyed`, …
    pub fn caption(&self, scenario: &Scenario) -> &'static str {
        match *self {
            EventKind::JammingOn { .. } => "jamming on",
            EventKind::JammingOff { .. } => "jamming off",
            EventKind::SamEngaged { .. } => "SAM engaged",
            EventKind::UavDestroyed { uav, .. } => match scenario.uavs[uav].role {
                UavRole::Decoy => "decoy lost",
                UavRole::Fighter => "fighter lost",
                UavRole::Jammer => "jammer lost",
            },
            EventKind::SamReady { .. } => "SAM ready",
            EventKind::SamDestroyed { .. } => "SAM destroyed",
            EventKind::LeftMap { .. } => "left the map",
        }
    }

    /// A sentence for lists and logs, naming the units: `jamming on (SAM 0)`,
    /// `SAM 0 fires at fighter`, `fighter lost to SAM 0`, `SAM 0 destroyed by the
    /// fighter`, … The answer carries it (`label`), so front ends need not retype it.
    pub fn label(&self, scenario: &Scenario) -> String {
        let role = |uav: usize| scenario.unit_name(uav);
        match *self {
            EventKind::JammingOn { sam } => format!("jamming on (SAM {sam})"),
            EventKind::JammingOff { sam } => format!("jamming off (SAM {sam})"),
            EventKind::SamEngaged { sam, uav } => format!("SAM {sam} fires at {}", role(uav)),
            EventKind::UavDestroyed { uav, by_sam } => {
                format!("{} lost to SAM {by_sam}", role(uav))
            }
            EventKind::SamReady { sam } => format!("SAM {sam} ready to fire again"),
            EventKind::SamDestroyed { sam, by_uav } => {
                format!("SAM {sam} destroyed by the {}", role(by_uav))
            }
            EventKind::LeftMap { uav } => format!("{} left the map", role(uav)),
        }
    }

    /// Whether pictures and GeoJSON mark the event on the map: jamming starting, a unit
    /// lost, a SAM destroyed, a unit leaving the map (the milestones of the paper's
    /// figures); reloads and engagements are listed but not marked.
    pub fn is_milestone(&self) -> bool {
        matches!(
            self,
            EventKind::JammingOn { .. }
                | EventKind::UavDestroyed { .. }
                | EventKind::SamDestroyed { .. }
                | EventKind::LeftMap { .. }
        )
    }
}

/// An event with its time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// The step during which it happened (1 = the first step; 0 = at the start).
    pub step: u32,
    /// Mission time at the end of that step, seconds.
    pub time_s: f64,
    /// What happened.
    #[serde(flatten)]
    pub kind: EventKind,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serde_names_are_the_vocabulary() {
        let kinds = [
            EventKind::JammingOn { sam: 0 },
            EventKind::JammingOff { sam: 0 },
            EventKind::SamEngaged { sam: 0, uav: 1 },
            EventKind::UavDestroyed { uav: 1, by_sam: 0 },
            EventKind::SamReady { sam: 0 },
            EventKind::SamDestroyed { sam: 0, by_uav: 0 },
            EventKind::LeftMap { uav: 1 },
        ];
        for k in &kinds {
            assert_eq!(serde_json::to_value(k).unwrap()["kind"], k.name());
        }
        for s in OutcomeStatus::ALL {
            assert_eq!(serde_json::to_value(s).unwrap(), s.as_str());
        }
        for r in FailureReason::ALL {
            assert_eq!(serde_json::to_value(r).unwrap(), r.as_str());
        }
        let shot = Outcome::Failure {
            failure: Failure::ShotDown { uav: 0, by_sam: 0 },
        };
        let v = serde_json::to_value(&shot).unwrap();
        assert_eq!(v["status"], shot.status().as_str());
        assert_eq!(v["reason"], FailureReason::ShotDown.as_str());
        assert_eq!(shot.caption(), "failure: shot down");
        let close = Outcome::Failure {
            failure: Failure::TooClose { uav: 1, by_sam: 0 },
        };
        let v = serde_json::to_value(&close).unwrap();
        assert_eq!(v["reason"], FailureReason::TooClose.as_str());
        assert_eq!(
            (v["uav"].clone(), v["by_sam"].clone()),
            (1.into(), 0.into())
        );
        assert_eq!(close.caption(), "failure: too close");
    }
}
