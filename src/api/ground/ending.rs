//! Where a UAV's file ends and why: what the download's `Sead-Mission-End` header
//! tells the operator who loads it (the end item itself is [`End`]'s).

use super::End;
use crate::planner::Plan;
use crate::sim::EventKind;

/// The end of one UAV's file: its end item, where and when the plan's part of it ends,
/// and, for a UAV the plan expects to lose, to which SAM.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionEnd {
    /// The end item.
    pub end: End,
    /// The last waypoint, `[lat, lon]`, degrees.
    pub at: [f64; 2],
    /// The plan's time there, s.
    pub t_s: f64,
    /// The SAM the plan has destroy this UAV there, if it does (a decoy drawing fire).
    pub lost_to_sam: Option<usize>,
    /// The plan's outcome when it is not a success (a file given with
    /// `allow_unsuccessful=true`): its caption.
    pub unsuccessful: Option<String>,
}

impl MissionEnd {
    /// The end of UAV `uav`'s file: `end` after the last waypoint `at`, reached at `t_s`.
    pub fn new(plan: &Plan, uav: usize, end: End, at: [f64; 2], t_s: f64) -> MissionEnd {
        let lost_to_sam = plan.events.iter().find_map(|e| match e.kind {
            EventKind::UavDestroyed { uav: u, by_sam } if u == uav => Some(by_sam),
            _ => None,
        });
        MissionEnd {
            end,
            at,
            t_s,
            lost_to_sam,
            unsuccessful: (!plan.outcome.is_success()).then(|| plan.outcome.caption()),
        }
    }

    /// The header's value: the end item's name, the plan's time and position of the
    /// last waypoint, and why, e.g. `loiter; t_s=96.0; lat_deg=54.6613410;
    /// lon_deg=10.7212320; why="circles at the last waypoint, where the plan has it
    /// lost to sam0"`; a plan that does not succeed adds its outcome
    /// (`; outcome="truncated at the step cap"`).
    pub fn header_value(&self) -> String {
        let (name, why) = match (self.end, self.lost_to_sam) {
            (End::Rtl, None) => ("rtl", "returns to launch after the last waypoint".into()),
            (End::Rtl, Some(j)) => (
                "rtl",
                format!("returns to launch after the last waypoint, where the plan has it lost to sam{j}"),
            ),
            (End::Loiter, None) => ("loiter", "circles at the last waypoint".into()),
            (End::Loiter, Some(j)) => (
                "loiter",
                format!("circles at the last waypoint, where the plan has it lost to sam{j}"),
            ),
            (End::None, None) => (
                "none",
                "no end item: the firmware's end of mission follows the last waypoint".into(),
            ),
            (End::None, Some(j)) => (
                "none",
                format!("no end item: the firmware's end of mission follows the last waypoint, where the plan has it lost to sam{j}"),
            ),
        };
        let mut v = format!(
            "{name}; t_s={:.1}; lat_deg={:.7}; lon_deg={:.7}; why=\"{why}\"",
            self.t_s, self.at[0], self.at[1]
        );
        if let Some(o) = &self.unsuccessful {
            v += &format!("; outcome=\"{o}\"");
        }
        v
    }
}
