//! Pictures of plans in the paper's style (Figs. 7, 9, 11, 13): the map grid in km, each
//! unit's start and track, the SAM's unjammed and jammed ranges, the fighter's attack
//! and the jammer's jam range, event markers with their times, and the outcome; the SAM
//! turns black when destroyed. Pure string building, no I/O: the CLI (`simulate --svg`)
//! and the service (`POST /plan/render`) both call [`plan_svg`].

use std::fmt::Write as _;

use crate::planner::Plan;
use crate::sim::{EventKind, Outcome, Scenario, Situation, UavRole};

const W: f64 = 720.0;
const MARGIN: f64 = 50.0;
const LEGEND: f64 = 200.0;

fn colour(role: UavRole) -> &'static str {
    match role {
        UavRole::Fighter => "#1f5fbf",
        UavRole::Jammer => "#2a9d3a",
        UavRole::Decoy => "#8a3fbf",
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The plan as an SVG document. Every element carries a class (`track`, `ring`,
/// `event`, `sam`, `unit-start`) and a `data-` attribute naming what it is, so tests
/// and front ends can find them.
pub fn plan_svg(scenario: &Scenario, situation: &Situation, plan: &Plan, title: &str) -> String {
    let l = scenario.map_size_km;
    let side = W - 2.0 * MARGIN;
    let k = side / l;
    let x = |v: f64| MARGIN + v * k;
    let y = |v: f64| MARGIN + (l - v) * k;
    let mut s = String::new();
    let total_w = W + LEGEND;
    let _ = writeln!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{total_w}" height="{W}" viewBox="0 0 {total_w} {W}" font-family="DejaVu Sans, sans-serif" font-size="12">"##
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="white"/>"##);
    // Rings are clipped to the map, as in the paper's figures.
    let _ = writeln!(
        s,
        r##"<defs><clipPath id="map-clip"><rect x="{MARGIN}" y="{MARGIN}" width="{side}" height="{side}"/></clipPath></defs>"##
    );
    // Grid every 10 km.
    let mut g = 0.0;
    while g <= l + 1e-9 {
        let _ = writeln!(
            s,
            r##"<line class="grid" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#e4e4e4"/><line class="grid" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#e4e4e4"/>"##,
            x(g),
            y(0.0),
            x(g),
            y(l),
            x(0.0),
            y(g),
            x(l),
            y(g)
        );
        let _ = writeln!(
            s,
            r##"<text x="{:.1}" y="{:.1}" text-anchor="middle" fill="#555">{g:.0}</text><text x="{:.1}" y="{:.1}" text-anchor="end" fill="#555">{g:.0}</text>"##,
            x(g),
            y(0.0) + 16.0,
            x(0.0) - 6.0,
            y(g) + 4.0
        );
        g += 10.0;
    }
    let _ = writeln!(
        s,
        r##"<rect x="{MARGIN}" y="{MARGIN}" width="{side}" height="{side}" fill="none" stroke="#444"/><text x="{:.1}" y="{:.1}" text-anchor="middle" fill="#555">x (km, east)</text><text transform="translate(14 {:.1}) rotate(-90)" text-anchor="middle" fill="#555">y (km, north)</text>"##,
        x(l / 2.0),
        W - 8.0,
        y(l / 2.0)
    );
    let outcome = match &plan.outcome {
        Outcome::Success => "success".to_string(),
        Outcome::Truncated => "truncated at the step cap".to_string(),
        o => format!("failure: {}", o.label().replace('_', " ")),
    };
    let _ = writeln!(
        s,
        r##"<text x="{:.1}" y="28" text-anchor="middle" font-size="15">{} — {} after {:.0} s</text>"##,
        x(l / 2.0),
        esc(title),
        esc(&outcome),
        plan.mission_time_s
    );
    // Range rings: SAM ranges, then the units' own (attack, jam).
    for r in rings(scenario, situation, plan) {
        let (stroke, dash) = match r.kind {
            RingKind::SamRange => ("#d62728", "6 4"),
            RingKind::SamJammedRange => ("#ff7f0e", "3 3"),
            RingKind::AttackRange | RingKind::JamRange => {
                (colour(scenario.uavs[r.owner].role), "2 3")
            }
        };
        let _ = writeln!(
            s,
            r##"<circle class="ring" data-ring="{}" cx="{:.1}" cy="{:.1}" r="{:.1}" fill="none" stroke="{stroke}" stroke-width="1.4" stroke-dasharray="{dash}" clip-path="url(#map-clip)"/>"##,
            r.id(),
            x(r.centre_km[0]),
            y(r.centre_km[1]),
            r.radius_km * k
        );
    }
    // SAM sites, black once destroyed.
    let destroyed = destroyed_sams(plan);
    for (j, p) in situation.sams.iter().enumerate() {
        let fill = if destroyed.contains(&j) {
            "black"
        } else {
            "#d62728"
        };
        let (cx, cy) = (x(p[0]), y(p[1]));
        let _ = writeln!(
            s,
            r##"<polygon class="sam" data-sam="{j}" data-destroyed="{}" points="{:.1},{:.1} {:.1},{:.1} {:.1},{:.1}" fill="{fill}"/><text x="{:.1}" y="{:.1}" fill="{fill}">SAM</text>"##,
            destroyed.contains(&j),
            cx,
            cy - 9.0,
            cx - 8.0,
            cy + 6.0,
            cx + 8.0,
            cy + 6.0,
            cx + 10.0,
            cy + 4.0
        );
    }
    // Tracks, starts and ends.
    for (i, (track, spec)) in plan.tracks.iter().zip(&scenario.uavs).enumerate() {
        let c = colour(spec.role);
        let pts: Vec<String> = track
            .iter()
            .map(|p| format!("{:.1},{:.1}", x(p[0]), y(p[1])))
            .collect();
        let _ = writeln!(
            s,
            r##"<polyline class="track" data-uav="{i}" data-role="{}" points="{}" fill="none" stroke="{c}" stroke-width="2"/>"##,
            spec.role.as_str(),
            pts.join(" ")
        );
        let start = track[0];
        let _ = writeln!(
            s,
            r##"<circle class="unit-start" data-uav="{i}" cx="{:.1}" cy="{:.1}" r="5" fill="{c}"/><text x="{:.1}" y="{:.1}" fill="{c}">{}</text>"##,
            x(start[0]),
            y(start[1]),
            x(start[0]) + 7.0,
            y(start[1]) + 14.0,
            spec.role.as_str()
        );
        let end = *track.last().unwrap_or(&start);
        let _ = writeln!(
            s,
            r##"<rect class="unit-end" data-uav="{i}" x="{:.1}" y="{:.1}" width="7" height="7" fill="{c}"/>"##,
            x(end[0]) - 3.5,
            y(end[1]) - 3.5
        );
    }
    // Events, at the position of the unit concerned.
    let mut legend = Vec::new();
    for m in event_markers(scenario, situation, plan) {
        let p = m.pos_km;
        let label = m.label;
        let _ = writeln!(
            s,
            r##"<g class="event" data-kind="{label}"><circle cx="{:.1}" cy="{:.1}" r="7" fill="none" stroke="#111" stroke-width="1.5"/><text x="{:.1}" y="{:.1}" font-size="11">{label}, t = {:.0} s</text></g>"##,
            x(p[0]),
            y(p[1]),
            x(p[0]) + 9.0,
            y(p[1]) - 9.0,
            m.time_s
        );
        legend.push(format!("t = {:>5.0} s  {label}", m.time_s));
    }
    // Legend.
    let lx = W + 5.0;
    let mut ly = MARGIN + 10.0;
    let mut item = |s: &mut String, colour: &str, dash: &str, text: &str| {
        let _ = writeln!(
            s,
            r##"<line x1="{lx}" x2="{}" y1="{ly}" y2="{ly}" stroke="{colour}" stroke-width="2" stroke-dasharray="{dash}"/><text x="{}" y="{}">{}</text>"##,
            lx + 24.0,
            lx + 30.0,
            ly + 4.0,
            esc(text)
        );
        ly += 18.0;
    };
    for spec in &scenario.uavs {
        item(
            &mut s,
            colour(spec.role),
            "",
            &format!("{} track", spec.role.as_str()),
        );
    }
    item(&mut s, "#d62728", "6 4", "SAM range");
    if scenario
        .sams
        .iter()
        .any(|sp| sp.jammed_range_km < sp.range_km)
    {
        item(&mut s, "#ff7f0e", "3 3", "SAM range, jammed");
    }
    for spec in scenario.uavs.iter().filter(|u| u.role != UavRole::Decoy) {
        let what = if spec.role == UavRole::Fighter {
            "attack"
        } else {
            "jam"
        };
        item(
            &mut s,
            colour(spec.role),
            "2 3",
            &format!("{} {what} range", spec.role.as_str()),
        );
    }
    ly += 10.0;
    for t in legend {
        let _ = writeln!(
            s,
            r##"<text x="{lx}" y="{ly}" font-size="11">{}</text>"##,
            esc(&t)
        );
        ly += 16.0;
    }
    s.push_str("</svg>\n");
    s
}

/// What a range ring is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RingKind {
    /// A SAM's engagement range, unjammed.
    SamRange,
    /// A SAM's engagement range while jammed (only where jamming shrinks it).
    SamJammedRange,
    /// The fighter's attack range, drawn at its last position.
    AttackRange,
    /// The jammer's jam range, drawn where jamming started (or at its last position).
    JamRange,
}

impl RingKind {
    /// Whether the ring belongs to a SAM (else to a UAV).
    pub fn is_sam(self) -> bool {
        matches!(self, RingKind::SamRange | RingKind::SamJammedRange)
    }

    /// Snake-case name, as GeoJSON properties and SVG `data-ring` use it.
    pub fn as_str(self) -> &'static str {
        match self {
            RingKind::SamRange => "sam_range",
            RingKind::SamJammedRange => "sam_jammed_range",
            RingKind::AttackRange => "attack_range",
            RingKind::JamRange => "jam_range",
        }
    }
}

/// A range ring of a plan picture: a circle on the map.
#[derive(Clone, Debug, PartialEq)]
pub struct Ring {
    /// What it is.
    pub kind: RingKind,
    /// The SAM (for SAM rings) or UAV (for unit rings) it belongs to.
    pub owner: usize,
    /// Centre, km.
    pub centre_km: [f64; 2],
    /// Radius, km.
    pub radius_km: f64,
}

impl Ring {
    /// A stable identifier, e.g. `sam0-range`, `uav1-jam-range`.
    pub fn id(&self) -> String {
        match self.kind {
            RingKind::SamRange => format!("sam{}-range", self.owner),
            RingKind::SamJammedRange => format!("sam{}-jammed-range", self.owner),
            RingKind::AttackRange => format!("uav{}-attack-range", self.owner),
            RingKind::JamRange => format!("uav{}-jam-range", self.owner),
        }
    }
}

/// Every range ring of a plan: per SAM its range (and jammed range where jamming
/// shrinks it); the fighter's attack range at its last position; the jammer's jam range
/// where jamming started, or at its last position if it never did. Decoys have none.
pub fn rings(scenario: &Scenario, situation: &Situation, plan: &Plan) -> Vec<Ring> {
    let mut out = Vec::new();
    for (j, (p, spec)) in situation.sams.iter().zip(&scenario.sams).enumerate() {
        out.push(Ring {
            kind: RingKind::SamRange,
            owner: j,
            centre_km: *p,
            radius_km: spec.range_km,
        });
        if spec.jammed_range_km < spec.range_km {
            out.push(Ring {
                kind: RingKind::SamJammedRange,
                owner: j,
                centre_km: *p,
                radius_km: spec.jammed_range_km,
            });
        }
    }
    let jam_at = plan
        .events
        .iter()
        .find(|e| matches!(e.kind, EventKind::JammingOn { .. }))
        .map(|e| e.step as usize);
    for (i, (track, spec)) in plan.tracks.iter().zip(&scenario.uavs).enumerate() {
        let Some(last) = track.len().checked_sub(1) else {
            continue;
        };
        let (kind, at) = match spec.role {
            UavRole::Fighter => (RingKind::AttackRange, last),
            UavRole::Jammer => (RingKind::JamRange, jam_at.unwrap_or(last).min(last)),
            UavRole::Decoy => continue,
        };
        out.push(Ring {
            kind,
            owner: i,
            centre_km: track[at],
            radius_km: spec.range_km,
        });
    }
    out
}

/// An event worth marking on a picture, with where it happened.
#[derive(Clone, Debug, PartialEq)]
pub struct EventMarker {
    /// Human label: `jamming on`, `decoy lost`, `SAM destroyed`, …
    pub label: &'static str,
    /// The event's kind as the API names it (`jamming_on`, `uav_destroyed`, …).
    pub kind: &'static str,
    /// Mission time, s.
    pub time_s: f64,
    /// Step of the event.
    pub step: u32,
    /// Where: the jammer when jamming starts, the unit lost, the SAM destroyed.
    pub pos_km: [f64; 2],
}

/// The events a picture marks (jamming on, a unit lost, SAM destroyed, left the map),
/// each at the position of the unit concerned.
pub fn event_markers(scenario: &Scenario, situation: &Situation, plan: &Plan) -> Vec<EventMarker> {
    let at_step = |uav: usize, step: u32| {
        let t = &plan.tracks[uav];
        t.get((step as usize).min(t.len().saturating_sub(1)))
            .copied()
    };
    plan.events
        .iter()
        .filter_map(|e| {
            let (label, kind, pos) = match e.kind {
                EventKind::JammingOn { .. } => {
                    let jammer = scenario
                        .uavs
                        .iter()
                        .position(|u| u.role == UavRole::Jammer)?;
                    ("jamming on", "jamming_on", at_step(jammer, e.step))
                }
                EventKind::UavDestroyed { uav, .. } => (
                    match scenario.uavs[uav].role {
                        UavRole::Decoy => "decoy lost",
                        UavRole::Fighter => "fighter lost",
                        UavRole::Jammer => "jammer lost",
                    },
                    "uav_destroyed",
                    plan.tracks[uav].last().copied(),
                ),
                EventKind::SamDestroyed { sam, .. } => (
                    "SAM destroyed",
                    "sam_destroyed",
                    situation.sams.get(sam).copied(),
                ),
                EventKind::LeftMap { uav } => {
                    ("left the map", "left_map", plan.tracks[uav].last().copied())
                }
                _ => return None,
            };
            Some(EventMarker {
                label,
                kind,
                time_s: e.time_s,
                step: e.step,
                pos_km: pos?,
            })
        })
        .collect()
}

/// Indices of the SAMs the plan destroys.
pub fn destroyed_sams(plan: &Plan) -> Vec<usize> {
    plan.events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::SamDestroyed { sam, .. } => Some(sam),
            _ => None,
        })
        .collect()
}

/// Rasterises an SVG document to PNG (feature `png`), with the system's fonts.
#[cfg(feature = "png")]
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, String> {
    use std::sync::{Arc, OnceLock};
    static FONTS: OnceLock<Arc<resvg::usvg::fontdb::Database>> = OnceLock::new();
    let fonts = FONTS
        .get_or_init(|| {
            let mut db = resvg::usvg::fontdb::Database::new();
            db.load_system_fonts();
            Arc::new(db)
        })
        .clone();
    let opts = resvg::usvg::Options {
        fontdb: fonts,
        ..Default::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &opts).map_err(|e| e.to_string())?;
    let size = tree.size().to_int_size();
    let mut pixmap =
        resvg::tiny_skia::Pixmap::new(size.width(), size.height()).ok_or("empty picture")?;
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| e.to_string())
}
