//! The plan renderer and the GeoJSON form: pictures of the shipped models' nominal plans
//! parse (resvg), carry a track per unit and a ring per range, and equal the golden
//! pictures committed in docs/pictures/; GeoJSON follows RFC 7946.

use std::path::PathBuf;

use sead_planner::api::PlanGeoJson;
use sead_planner::geo::GeoOrigin;
use sead_planner::planner::{plan, Plan, Scripted};
use sead_planner::policy::OnnxPolicy;
use sead_planner::render::{plan_svg, svg_to_png};
use sead_planner::sim::{Mission, Scenario, Situation};
use serde_json::Value;

use crate::helpers::ort_env;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The nominal plan of the shipped model of `scenario`.
fn shipped_nominal(scenario: &str) -> (Mission, Plan) {
    let policy = OnnxPolicy::load(
        ort_env(),
        &root().join(format!("models/{scenario}.onnx")),
        1,
    )
    .unwrap();
    let sc = policy.scenario().clone();
    let situation = Situation::nominal(&sc);
    let p = plan(&sc, &situation, &policy).unwrap();
    (Mission::new(sc, situation).unwrap(), p)
}

fn parse(svg: &str) -> resvg::usvg::Tree {
    resvg::usvg::Tree::from_str(svg, &resvg::usvg::Options::default()).expect("the SVG parses")
}

/// The values of `attr` on the elements of class `class`.
fn attrs(svg: &str, class: &str, attr: &str) -> Vec<String> {
    svg.lines()
        .filter(|l| l.contains(&format!("class=\"{class}\"")))
        .filter_map(|l| {
            let key = format!("{attr}=\"");
            let i = l.find(&key)? + key.len();
            Some(l[i..i + l[i..].find('"')?].to_string())
        })
        .collect()
}

fn golden(scenario: &str) -> PathBuf {
    root().join(format!("docs/pictures/{scenario}-nominal.svg"))
}

#[test]
fn nominal_pictures_have_a_track_per_unit_and_a_ring_per_range() {
    for (scenario, rings) in [
        (
            "fighter-jammer",
            vec![
                "sam0_range",
                "sam0_jammed_range",
                "uav0_attack_range",
                "uav1_jam_range",
            ],
        ),
        ("fighter-decoy", vec!["sam0_range", "uav0_attack_range"]),
    ] {
        let (mission, p) = shipped_nominal(scenario);
        let svg = plan_svg(&mission, &p, scenario);
        let tree = parse(&svg);
        assert_eq!(tree.size().width(), 920.0);
        assert_eq!(
            attrs(&svg, "track", "data-uav"),
            vec!["0", "1"],
            "{scenario}"
        );
        assert_eq!(attrs(&svg, "ring", "data-ring"), rings, "{scenario}");
        // The SAM is destroyed: it turns black and the event is marked with its time.
        assert_eq!(attrs(&svg, "sam", "data-destroyed"), vec!["true"]);
        assert!(attrs(&svg, "event", "data-kind").contains(&"sam_destroyed".to_string()));
        assert!(svg.contains(&format!("success after {:.0} s", p.mission_time_s)));
        // Every track vertex is a plan position.
        let points: usize = svg
            .lines()
            .filter(|l| l.contains("class=\"track\""))
            .map(|l| {
                let pts = l.split("points=\"").nth(1).unwrap();
                pts[..pts.find('"').unwrap()].split(' ').count()
            })
            .sum();
        assert_eq!(points, p.tracks.iter().map(Vec::len).sum::<usize>());
    }
}

#[test]
fn golden_pictures_match_the_shipped_models() {
    // Regenerate with: UPDATE_GOLDEN=1 cargo test golden_pictures (or `simulate --svg`).
    for scenario in ["fighter-jammer", "fighter-decoy"] {
        let (mission, p) = shipped_nominal(scenario);
        let svg = plan_svg(&mission, &p, &format!("{scenario} — model {scenario}"));
        let path = golden(scenario);
        if std::env::var_os("UPDATE_GOLDEN").is_some() {
            std::fs::write(&path, &svg).unwrap();
        }
        let committed = std::fs::read_to_string(&path).expect("golden picture committed");
        assert!(
            committed == svg,
            "{} differs from the nominal plan's picture (UPDATE_GOLDEN=1 to refresh)",
            path.display()
        );
    }
}

#[test]
fn png_is_a_picture_of_the_svg_size() {
    let (mission, p) = shipped_nominal("fighter-decoy");
    let png = svg_to_png(&plan_svg(&mission, &p, "t")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let img = resvg::tiny_skia::Pixmap::decode_png(&png).unwrap();
    assert_eq!((img.width(), img.height()), (920, 720));
    // Not blank: the tracks and rings put colour on the white page.
    let coloured = img
        .pixels()
        .iter()
        .filter(|px| px.red() != px.green() || px.green() != px.blue())
        .count();
    assert!(coloured > 1000, "{coloured} coloured pixels");
}

#[test]
fn a_lost_fighter_is_marked_and_the_outcome_says_so() {
    // The jammer idles far away while the fighter flies straight at the SAM: the SAM's
    // 40 km range outreaches the fighter's 30 km, so the fighter is shot down.
    let sc = Scenario::fighter_jammer();
    let situation = Situation {
        uavs: vec![[40.0, 30.0], [2.0, 2.0]],
        sams: vec![[80.0, 80.0]],
    };
    struct Straight;
    impl sead_planner::planner::Controller for Straight {
        fn act(
            &self,
            env: &sead_planner::sim::Env,
            _obs: &[f32],
        ) -> Result<Vec<f32>, sead_planner::planner::PlanError> {
            let sc = env.scenario();
            let f = env.state().uavs[0].pos;
            let h = (80.0 - f.y).atan2(80.0 - f.x);
            Ok(crate::helpers::fly(sc, &[(h, 250.0), (0.0, 12.5)]))
        }
    }
    let p = plan(&sc, &situation, &Straight).unwrap();
    let svg = plan_svg(&Mission::new(sc.clone(), situation).unwrap(), &p, "lost");
    parse(&svg);
    assert!(attrs(&svg, "event", "data-kind").contains(&"uav_destroyed".to_string()));
    assert!(svg.contains("failure: shot down"));
    assert_eq!(attrs(&svg, "sam", "data-destroyed"), vec!["false"]);
    // The scripted tactic from the same start succeeds (a sanity check of the setup).
    let ok = plan(&sc, &Situation::nominal(&sc), &Scripted).unwrap();
    let nominal = Mission::new(sc.clone(), Situation::nominal(&sc)).unwrap();
    assert!(plan_svg(&nominal, &ok, "ok").contains("success"));
}

/// Checks a GeoJSON FeatureCollection against RFC 7946 and returns its features.
pub fn check_rfc7946(doc: &Value, lat0: f64, lon0: f64) -> Vec<Value> {
    assert_eq!(doc["type"], "FeatureCollection");
    let features = doc["features"].as_array().expect("features array").clone();
    let position = |p: &Value| {
        let p = p.as_array().expect("a position is an array");
        assert_eq!(p.len(), 2, "positions are [lon, lat]");
        let (lon, lat) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        // [lon, lat] order, near the origin (the map is 100 km: < 1° north, < 2° east
        // at 54° N); swapped coordinates would land tens of degrees away.
        assert!((lat0 - 0.5..=lat0 + 1.5).contains(&lat), "lat {lat}");
        assert!((lon0 - 1.0..=lon0 + 3.0).contains(&lon), "lon {lon}");
        (lon, lat)
    };
    for f in &features {
        assert_eq!(f["type"], "Feature");
        assert!(f["properties"].is_object(), "properties is an object");
        let g = &f["geometry"];
        let c = &g["coordinates"];
        match g["type"].as_str().unwrap() {
            "Point" => {
                position(c);
            }
            "LineString" => {
                let line = c.as_array().unwrap();
                assert!(line.len() >= 2, "a LineString has two or more positions");
                line.iter().for_each(|p| {
                    position(p);
                });
            }
            "Polygon" => {
                for ring in c.as_array().unwrap() {
                    let ring: Vec<(f64, f64)> =
                        ring.as_array().unwrap().iter().map(position).collect();
                    assert!(ring.len() >= 4, "a linear ring has four or more positions");
                    assert_eq!(ring.first(), ring.last(), "linear rings are closed");
                    // Exterior rings are counter-clockwise (positive shoelace area).
                    let area: f64 = ring
                        .windows(2)
                        .map(|w| w[0].0 * w[1].1 - w[1].0 * w[0].1)
                        .sum();
                    assert!(area > 0.0, "exterior ring is counter-clockwise");
                }
            }
            other => panic!("unexpected geometry {other}"),
        }
    }
    features
}

#[test]
fn geojson_follows_rfc_7946_for_both_scenarios() {
    for (scenario, rings) in [("fighter-jammer", 4), ("fighter-decoy", 2)] {
        let (mission, p) = shipped_nominal(scenario);
        let doc = PlanGeoJson::new(
            &mission,
            &p,
            GeoOrigin::new(54.3, 10.1).unwrap(),
            None,
            "id",
        );
        let doc = serde_json::to_value(doc).unwrap();
        let features = check_rfc7946(&doc, 54.3, 10.1);
        let of = |kind: &str| {
            features
                .iter()
                .filter(|f| f["properties"]["feature"] == kind)
                .collect::<Vec<_>>()
        };
        assert_eq!(of("track").len(), 2);
        assert_eq!(of("ring").len(), rings);
        for t in of("track") {
            let uav = t["properties"]["uav"].as_u64().unwrap() as usize;
            assert_eq!(
                t["geometry"]["coordinates"].as_array().unwrap().len(),
                p.tracks[uav].len()
            );
            assert_eq!(
                t["properties"]["t_s"].as_array().unwrap().len(),
                p.tracks[uav].len()
            );
        }
        let destroyed = of("event")
            .into_iter()
            .find(|e| e["properties"]["kind"] == "sam_destroyed")
            .expect("SAM destroyed event");
        assert_eq!(destroyed["properties"]["t_s"], p.mission_time_s);
        // The SAM point is where the situation put it: 80 km east and north of the origin.
        let sam = of("sam")[0]["geometry"]["coordinates"].clone();
        assert_eq!(
            sam,
            serde_json::json!(GeoOrigin::new(54.3, 10.1).unwrap().position([80.0, 80.0]))
        );
    }
}
