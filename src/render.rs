//! Pictures of plans in the paper's style (Figs. 7, 9, 11, 13): the map grid in km, each
//! unit's start and track, the SAM's unjammed and jammed ranges, the fighter's attack
//! and the jammer's jam range, event markers with their times, and the outcome; the SAM
//! turns black when destroyed. Pure string building, no I/O: the CLI (`simulate --svg`)
//! and the service (`POST /plan/render`) both call [`plan_svg`], titled by
//! [`picture_title`]. The geometry (rings, event positions) comes from
//! [`crate::planner::geometry`], shared with GeoJSON.

use std::fmt::Write as _;

use crate::planner::geometry::{
    destroyed_sams, event_position, flown_track, rings, strikes, RingKind,
};
use crate::planner::Plan;
use crate::sim::{Family, Mission, UavRole};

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

/// The title of a plan's picture: the scenario and what planned it (a model's name, or
/// a label such as `scripted tactic`).
pub fn picture_title(scenario: &str, planner: &PlannedBy) -> String {
    match planner {
        PlannedBy::Model(name) => format!("{scenario} — model {name}"),
        PlannedBy::Other(label) => format!("{scenario} — {label}"),
    }
}

/// What made a plan, for its picture's title.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PlannedBy {
    /// A loaded ONNX model, by name.
    Model(String),
    /// Anything else (the scripted tactic, a trainer's network), described.
    Other(String),
}

/// Pixel geometry of the map square.
struct Frame {
    map_km: f64,
    px_per_km: f64,
}

impl Frame {
    fn x(&self, v: f64) -> f64 {
        MARGIN + v * self.px_per_km
    }
    fn y(&self, v: f64) -> f64 {
        MARGIN + (self.map_km - v) * self.px_per_km
    }
}

/// The plan as an SVG document. Every element carries a class (`track`, `ring`,
/// `event`, `sam`, `unit-start`) and a `data-` attribute naming what it is, so tests
/// and front ends can find them.
pub fn plan_svg(mission: &Mission, plan: &Plan, title: &str) -> String {
    let l = mission.scenario().map_size_km;
    let f = Frame {
        map_km: l,
        px_per_km: (W - 2.0 * MARGIN) / l,
    };
    let mut s = String::new();
    grid(&mut s, &f);
    let _ = writeln!(
        s,
        r##"<text x="{:.1}" y="28" text-anchor="middle" font-size="15">{} — {} after {:.0} s</text>"##,
        f.x(l / 2.0),
        esc(title),
        esc(&plan.outcome.caption()),
        plan.mission_time_s
    );
    draw_rings(&mut s, &f, mission, plan);
    draw_sams(&mut s, &f, mission, plan);
    draw_tracks(&mut s, &f, mission, plan);
    let events = draw_events(&mut s, &f, mission, plan);
    legend(&mut s, mission, plan, &events);
    s.push_str("</svg>\n");
    s
}

/// The document's head, the background, the map's clip path, the 10 km grid with its
/// labels, the frame and the axis titles.
fn grid(s: &mut String, f: &Frame) {
    let l = f.map_km;
    let side = W - 2.0 * MARGIN;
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
    // 10 km squares on the paper's 100 km map; coarser on a package's larger one, so
    // that the labels do not run together.
    let step = if l <= 100.0 {
        10.0
    } else if l <= 250.0 {
        20.0
    } else {
        50.0
    };
    let mut g = 0.0;
    while g <= l + 1e-9 {
        let _ = writeln!(
            s,
            r##"<line class="grid" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#e4e4e4"/><line class="grid" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#e4e4e4"/>"##,
            f.x(g),
            f.y(0.0),
            f.x(g),
            f.y(l),
            f.x(0.0),
            f.y(g),
            f.x(l),
            f.y(g)
        );
        let _ = writeln!(
            s,
            r##"<text x="{:.1}" y="{:.1}" text-anchor="middle" fill="#555">{g:.0}</text><text x="{:.1}" y="{:.1}" text-anchor="end" fill="#555">{g:.0}</text>"##,
            f.x(g),
            f.y(0.0) + 16.0,
            f.x(0.0) - 6.0,
            f.y(g) + 4.0
        );
        g += step;
    }
    let _ = writeln!(
        s,
        r##"<rect x="{MARGIN}" y="{MARGIN}" width="{side}" height="{side}" fill="none" stroke="#444"/><text x="{:.1}" y="{:.1}" text-anchor="middle" fill="#555">x (km, east)</text><text transform="translate(14 {:.1}) rotate(-90)" text-anchor="middle" fill="#555">y (km, north)</text>"##,
        f.x(l / 2.0),
        W - 8.0,
        f.y(l / 2.0)
    );
}

/// Range rings: SAM ranges, then the units' own (attack, jam).
fn draw_rings(s: &mut String, f: &Frame, mission: &Mission, plan: &Plan) {
    for r in rings(mission, plan) {
        let (stroke, dash) = match r.kind {
            RingKind::SamRange => ("#d62728", "6 4"),
            RingKind::SamJammedRange => ("#ff7f0e", "3 3"),
            RingKind::AttackRange | RingKind::JamRange => {
                (colour(mission.scenario().uavs[r.owner].role), "2 3")
            }
        };
        let _ = writeln!(
            s,
            r##"<circle class="ring" data-ring="{}" cx="{:.1}" cy="{:.1}" r="{:.1}" fill="none" stroke="{stroke}" stroke-width="1.4" stroke-dasharray="{dash}" clip-path="url(#map-clip)"/>"##,
            r.id(),
            f.x(r.centre_km[0]),
            f.y(r.centre_km[1]),
            r.radius_km * f.px_per_km
        );
    }
}

/// SAM sites, black once destroyed.
fn draw_sams(s: &mut String, f: &Frame, mission: &Mission, plan: &Plan) {
    let destroyed = destroyed_sams(plan);
    let many = mission.scenario().family == Family::Strike;
    for (j, p) in mission.situation().sams.iter().enumerate() {
        let dead = destroyed.contains(&j);
        let fill = if dead { "black" } else { "#d62728" };
        let (cx, cy) = (f.x(p[0]), f.y(p[1]));
        let name = if many {
            format!("SAM {j}")
        } else {
            "SAM".to_string()
        };
        let _ = writeln!(
            s,
            r##"<polygon class="sam" data-sam="{j}" data-destroyed="{dead}" points="{:.1},{:.1} {:.1},{:.1} {:.1},{:.1}" fill="{fill}"/><text x="{:.1}" y="{:.1}" fill="{fill}">{name}</text>"##,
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
}

/// Tracks, starts and ends.
fn draw_tracks(s: &mut String, f: &Frame, mission: &Mission, plan: &Plan) {
    let sc = mission.scenario();
    for (i, (track, spec)) in plan.tracks.iter().zip(&sc.uavs).enumerate() {
        let c = colour(spec.role);
        let name = sc.unit_name(i);
        let pts: Vec<String> = flown_track(mission, plan, i)
            .iter()
            .map(|p| format!("{:.1},{:.1}", f.x(p[0]), f.y(p[1])))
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
            f.x(start[0]),
            f.y(start[1]),
            f.x(start[0]) + 7.0,
            f.y(start[1]) + 14.0,
            name
        );
        let end = *track.last().unwrap_or(&start);
        let _ = writeln!(
            s,
            r##"<rect class="unit-end" data-uav="{i}" x="{:.1}" y="{:.1}" width="7" height="7" fill="{c}"/>"##,
            f.x(end[0]) - 3.5,
            f.y(end[1]) - 3.5
        );
    }
}

/// The milestone events, each marked where it happened; returns their legend lines.
fn draw_events(s: &mut String, f: &Frame, mission: &Mission, plan: &Plan) -> Vec<String> {
    let mut legend = Vec::new();
    for e in plan.events.iter().filter(|e| e.kind.is_milestone()) {
        let p = event_position(mission, plan, e);
        let label = e.kind.caption(mission.scenario());
        let kind = e.kind.name();
        let _ = writeln!(
            s,
            r##"<g class="event" data-kind="{kind}"><circle cx="{:.1}" cy="{:.1}" r="7" fill="none" stroke="#111" stroke-width="1.5"/><text x="{:.1}" y="{:.1}" font-size="11">{label}, t = {:.0} s</text></g>"##,
            f.x(p[0]),
            f.y(p[1]),
            f.x(p[0]) + 9.0,
            f.y(p[1]) - 9.0,
            e.time_s
        );
        let line = if mission.scenario().family == Family::Strike {
            e.kind.label(mission.scenario())
        } else {
            label.to_string()
        };
        legend.push(format!("t = {:>5.0} s  {line}", e.time_s));
    }
    legend
}

/// The legend: tracks, rings, then the events' times.
fn legend(s: &mut String, mission: &Mission, plan: &Plan, events: &[String]) {
    let scenario = mission.scenario();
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
    if scenario.family == Family::Strike {
        package_legend(s, mission, plan, events, lx, ly);
        return;
    }
    for spec in &scenario.uavs {
        item(
            s,
            colour(spec.role),
            "",
            &format!("{} track", spec.role.as_str()),
        );
    }
    item(s, "#d62728", "6 4", "SAM range");
    if scenario
        .sams
        .iter()
        .any(|sp| sp.jammed_range_km < sp.range_km)
    {
        item(s, "#ff7f0e", "3 3", "SAM range, jammed");
    }
    for spec in scenario.uavs.iter().filter(|u| u.role != UavRole::Decoy) {
        let what = if spec.role == UavRole::Fighter {
            "attack"
        } else {
            "jam"
        };
        item(
            s,
            colour(spec.role),
            "2 3",
            &format!("{} {what} range", spec.role.as_str()),
        );
    }
    ly += 10.0;
    for t in events {
        let _ = writeln!(
            s,
            r##"<text x="{lx}" y="{ly}" font-size="11">{}</text>"##,
            esc(t)
        );
        ly += 16.0;
    }
}

/// A package's legend: one line per role (its units' indices), the rings, which
/// fighter struck which SAM (the allocation as flown), then as many events as fit.
fn package_legend(
    s: &mut String,
    mission: &Mission,
    plan: &Plan,
    events: &[String],
    lx: f64,
    mut ly: f64,
) {
    let sc = mission.scenario();
    let line = |s: &mut String, colour: &str, dash: &str, text: &str, ly: &mut f64| {
        let _ = writeln!(
            s,
            r##"<line x1="{lx}" x2="{}" y1="{ly}" y2="{ly}" stroke="{colour}" stroke-width="2" stroke-dasharray="{dash}"/><text x="{}" y="{}" font-size="11">{}</text>"##,
            lx + 24.0,
            lx + 30.0,
            *ly + 4.0,
            esc(text)
        );
        *ly += 16.0;
    };
    for role in [UavRole::Fighter, UavRole::Jammer, UavRole::Decoy] {
        let units: Vec<String> = (0..sc.uavs.len())
            .filter(|&i| sc.uavs[i].role == role)
            .map(|i| i.to_string())
            .collect();
        if !units.is_empty() {
            let text = format!("{}s (uav {})", role.as_str(), units.join(", "));
            line(s, colour(role), "", &text, &mut ly);
        }
    }
    line(s, "#d62728", "6 4", "SAM range", &mut ly);
    line(s, "#ff7f0e", "3 3", "SAM range, jammed", &mut ly);
    ly += 6.0;
    let text = |s: &mut String, t: &str, ly: &mut f64| {
        let _ = writeln!(
            s,
            r##"<text class="legend-line" x="{lx}" y="{ly}" font-size="10">{}</text>"##,
            esc(t)
        );
        *ly += 14.0;
    };
    text(s, "strikes (the allocation flown):", &mut ly);
    for k in strikes(plan) {
        text(
            s,
            &format!(
                "  SAM {} ← {} at {:.0} s",
                k.sam,
                sc.unit_name(k.uav),
                k.time_s
            ),
            &mut ly,
        );
    }
    ly += 6.0;
    let room = ((W - 10.0 - ly) / 14.0).max(0.0) as usize;
    for (k, t) in events.iter().enumerate() {
        if k + 1 == room && events.len() > room {
            text(s, &format!("… {} more events", events.len() - k), &mut ly);
            break;
        }
        text(s, t, &mut ly);
    }
}

/// Rasterises an SVG document to PNG (feature `png`), with the system's fonts.
#[cfg(feature = "png")]
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, String> {
    pixmap_of(svg)?.encode_png().map_err(|e| e.to_string())
}

/// Rasterises an SVG document to its width, height and RGBA pixels, row by row
/// (feature `png`): the pictures are opaque, so the premultiplied values are the plain
/// ones. Gymnasium's `rgb_array` frames.
#[cfg(feature = "png")]
pub fn svg_to_rgba(svg: &str) -> Result<(u32, u32, Vec<u8>), String> {
    let pixmap = pixmap_of(svg)?;
    Ok((pixmap.width(), pixmap.height(), pixmap.take()))
}

#[cfg(feature = "png")]
fn pixmap_of(svg: &str) -> Result<resvg::tiny_skia::Pixmap, String> {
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
    Ok(pixmap)
}
