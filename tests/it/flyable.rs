//! The exported files flown (issue "Ground-station files a pilot would fly"): every
//! UAV's `.plan` of a fixed-wing plan replayed as a fixed wing flies it — waypoint
//! following at the file's airspeeds (accelerating within the flight limits), turns at
//! the steepest bank, each waypoint accepted within its radius, holds flown as circles
//! for their time, the end item flown (return to launch, or circling) — under the
//! engagement rules of `sead-model.md`, continuously (0.1 s steps): jamming while the
//! jammer is within its range, the SAM firing at the nearest UAV within its current
//! range when ready and then busy for its re-engagement time, the fighter striking
//! within its attack range.
//!
//! Measured over random starts of both `-fixed-wing` scenarios, planned with a safety
//! buffer (`clearance_km`): the smallest margin of a fighter or jammer outside the SAM's
//! current range while the SAM is ready to fire, and the strike's time against the
//! plan's. Every file must keep 1 km and strike within 8 s of the plan.

use reqwest::StatusCode;
use sead_planner::geo::GeoOrigin;
use sead_planner::rng::Rng;
use serde_json::{json, Value};

use crate::api::{post_with, spawn_app};

const G: f64 = 9.806_65;
const DT: f64 = 0.1;
/// The safety buffer every plan here asks for (`clearance_km`): the 1 km the files
/// must keep, plus the 200 m by which a vehicle flying the waypoints may be off the
/// planned track (the waypoints' `fidelity_m`).
const CLEARANCE_KM: f64 = 1.2;

/// A vehicle flying one `.plan`, in map km.
struct Flyer {
    pos: [f64; 2],
    heading: f64,
    speed: f64,
    target_speed: f64,
    items: Vec<Value>,
    next: usize,
    home: [f64; 2],
    /// A hold under way: its centre, radius (km), angle and seconds left.
    circling: Option<([f64; 2], f64, f64, f64)>,
    /// Flying home (RTL) or circling for ever (end loiter) once the items are done.
    done: bool,
    alive: bool,
}

/// The flight limits both fixed-wing scenarios have.
const BANK_DEG: f64 = 60.0;
const ACCEL: f64 = 5.0;

impl Flyer {
    fn new(doc: &Value, origin: &GeoOrigin, start_speed: f64) -> Flyer {
        let home = doc["mission"]["plannedHomePosition"].as_array().unwrap();
        let home = origin.to_map(home[0].as_f64().unwrap(), home[1].as_f64().unwrap());
        let items: Vec<Value> = doc["mission"]["items"]
            .as_array()
            .unwrap()
            .iter()
            .map(|it| {
                let p = it["params"].as_array().unwrap();
                let mut out = json!({"command": it["command"], "p": p[..4]});
                if it["frame"] == 3 {
                    let at = origin.to_map(p[4].as_f64().unwrap(), p[5].as_f64().unwrap());
                    out["at"] = json!(at);
                }
                out
            })
            .collect();
        let first = items.iter().find_map(|i| i.get("at")).expect("a waypoint");
        let heading =
            (first[1].as_f64().unwrap() - home[1]).atan2(first[0].as_f64().unwrap() - home[0]);
        Flyer {
            pos: home,
            heading,
            speed: start_speed,
            target_speed: start_speed,
            items,
            next: 0,
            home,
            circling: None,
            done: false,
            alive: true,
        }
    }

    fn at(v: &Value) -> [f64; 2] {
        [v["at"][0].as_f64().unwrap(), v["at"][1].as_f64().unwrap()]
    }

    /// Turns toward `to` within the turn rate, and moves one step.
    fn steer(&mut self, to: [f64; 2]) {
        let want = (to[1] - self.pos[1]).atan2(to[0] - self.pos[0]);
        let d = (want - self.heading + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let max = G * BANK_DEG.to_radians().tan() / self.speed * DT;
        self.heading += d.clamp(-max, max);
        self.fly();
    }

    fn fly(&mut self) {
        let dv = (self.target_speed - self.speed).clamp(-ACCEL * DT, ACCEL * DT);
        self.speed += dv;
        let step = self.speed * DT / 1e3;
        self.pos[0] += step * self.heading.cos();
        self.pos[1] += step * self.heading.sin();
    }

    fn step(&mut self) {
        if !self.alive {
            return;
        }
        if let Some((c, r, a, left)) = self.circling {
            // Around the centre at the speed flown.
            let a = a + self.speed * DT / 1e3 / r;
            self.pos = [c[0] + r * a.cos(), c[1] + r * a.sin()];
            self.heading = a + std::f64::consts::FRAC_PI_2;
            let left = left - DT;
            self.circling = if left > 0.0 || (self.done && left > -1e9) {
                Some((c, r, a, left))
            } else {
                None
            };
            return;
        }
        if self.done {
            // Return to launch: home, then circle there.
            let home = self.home;
            self.steer(home);
            return;
        }
        // Commands without a position take effect at once.
        while let Some(it) = self.items.get(self.next) {
            match it["command"].as_u64().unwrap() {
                178 => self.target_speed = it["p"][1].as_f64().unwrap(),
                20 => {
                    self.done = true;
                }
                _ => break,
            }
            self.next += 1;
        }
        let Some(it) = self.items.get(self.next).cloned() else {
            self.done = true;
            return;
        };
        let to = Flyer::at(&it);
        let d = (to[0] - self.pos[0]).hypot(to[1] - self.pos[1]) * 1e3;
        match it["command"].as_u64().unwrap() {
            16 => {
                if d <= it["p"][1].as_f64().unwrap() {
                    self.next += 1;
                }
                self.steer(to);
            }
            c @ (17 | 19) => {
                let r = it["p"][2].as_f64().unwrap() / 1e3;
                if d <= r * 1e3 + 1.0 {
                    let a = (self.pos[1] - to[1]).atan2(self.pos[0] - to[0]);
                    let time = if c == 19 {
                        it["p"][0].as_f64().unwrap()
                    } else {
                        f64::INFINITY
                    };
                    self.circling = Some((to, r, a, time));
                    self.next += 1;
                    if c == 17 {
                        self.done = true;
                    }
                } else {
                    self.steer(to);
                }
            }
            c => panic!("command {c}"),
        }
    }
}

/// What one replay measured.
struct Replay {
    /// The smallest margin of a fighter or jammer outside the SAM's current range
    /// while the SAM was ready, km (negative: inside).
    margin_km: f64,
    /// When the fighter struck, s (none: it did not).
    strike_s: Option<f64>,
}

/// Each UAV's position every [`DT`] for `t_end` s, flown from its file.
fn file_paths(sc: &Value, docs: &[Value], origin: &GeoOrigin, t_end: f64) -> Vec<Vec<[f64; 2]>> {
    let start_speed = sc["flight"]["start_speed_mps"].as_f64().unwrap();
    let steps = (t_end / DT) as usize;
    docs.iter()
        .map(|d| {
            let mut f = Flyer::new(d, origin, start_speed);
            (0..steps)
                .map(|_| {
                    f.step();
                    f.pos
                })
                .collect()
        })
        .collect()
}

/// Each UAV's position every [`DT`] for `t_end` s along the plan's own track (straight
/// between its steps, then still).
fn plan_paths(plan: &Value, t_end: f64) -> Vec<Vec<[f64; 2]>> {
    let steps = (t_end / DT) as usize;
    plan["trajectory"]
        .as_array()
        .unwrap()
        .iter()
        .map(|tr| {
            let pts: Vec<(f64, [f64; 2])> = tr["points"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| {
                    (
                        p["t_s"].as_f64().unwrap(),
                        [p["x_km"].as_f64().unwrap(), p["y_km"].as_f64().unwrap()],
                    )
                })
                .collect();
            (1..=steps)
                .map(|k| {
                    let t = k as f64 * DT;
                    let i = pts.partition_point(|p| p.0 <= t);
                    if i == 0 {
                        pts[0].1
                    } else if i == pts.len() {
                        pts[i - 1].1
                    } else {
                        let ((t0, a), (t1, b)) = (pts[i - 1], pts[i]);
                        let u = (t - t0) / (t1 - t0);
                        [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]
                    }
                })
                .collect()
        })
        .collect()
}

/// The engagement rules over `paths` (see the module docs).
fn engage(sc: &Value, paths: &[Vec<[f64; 2]>], sam: [f64; 2]) -> Replay {
    let roles: Vec<&str> = sc["uavs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| u["role"].as_str().unwrap())
        .collect();
    let ranges: Vec<f64> = sc["uavs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| u["range_km"].as_f64().unwrap())
        .collect();
    let (range, jammed_range) = (
        sc["sams"][0]["range_km"].as_f64().unwrap(),
        sc["sams"][0]["jammed_range_km"].as_f64().unwrap(),
    );
    let reengage = sc["reengage_s"].as_f64().unwrap();
    let dist = |p: [f64; 2]| (p[0] - sam[0]).hypot(p[1] - sam[1]);
    let mut alive = vec![true; paths.len()];
    let mut busy_until = -1.0;
    let mut margin = f64::INFINITY;
    for k in 0..paths[0].len() {
        let t = (k + 1) as f64 * DT;
        let pos: Vec<[f64; 2]> = paths.iter().map(|p| p[k]).collect();
        let jammed =
            (0..pos.len()).any(|i| roles[i] == "jammer" && alive[i] && dist(pos[i]) <= ranges[i]);
        let ring = if jammed { jammed_range } else { range };
        if t >= busy_until {
            for i in 0..pos.len() {
                if alive[i] && roles[i] != "decoy" {
                    margin = margin.min(dist(pos[i]) - ring);
                }
            }
            let target = (0..pos.len())
                .filter(|&i| alive[i] && dist(pos[i]) <= ring)
                .min_by(|&a, &b| dist(pos[a]).total_cmp(&dist(pos[b])));
            if let Some(i) = target {
                alive[i] = false;
                busy_until = t + reengage;
                if roles[i] != "decoy" {
                    return Replay {
                        margin_km: margin,
                        strike_s: None,
                    };
                }
            }
        }
        if (0..pos.len()).any(|i| roles[i] == "fighter" && alive[i] && dist(pos[i]) <= ranges[i]) {
            return Replay {
                margin_km: margin,
                strike_s: Some(t),
            };
        }
    }
    Replay {
        margin_km: margin,
        strike_s: None,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fixed_wing_files_fly_the_plan() {
    let app = spawn_app().await;
    let scenarios: Value = app.get("/scenarios").await.json().await.unwrap();
    let origin_deg = (54.3, 10.1);
    let origin = GeoOrigin::new(origin_deg.0, origin_deg.1).unwrap();
    let mut report = Vec::new();
    let dir = tempfile::tempdir().unwrap();
    let mut readers = Vec::new();
    for name in ["fighter-jammer-fixed-wing", "fighter-decoy-fixed-wing"] {
        let sc = crate::api::scenario_info(&scenarios, name);
        let range = sc["sams"][0]["range_km"].as_f64().unwrap();
        let mut rng = Rng::seed_from_u64(20_261_220);
        let (mut flown, mut margins, mut errors) = (0, Vec::new(), Vec::new());
        let (mut plan_margins, mut plan_struck) = (Vec::new(), 0usize);
        let mut broken = Vec::new();
        let mut unplanned = Vec::new();
        let mut searched = 0usize;
        while flown < 200 {
            let sam = [rng.range(60.0, 90.0), rng.range(60.0, 90.0)];
            let uavs: Vec<[f64; 2]> = (0..2)
                .map(|_| [rng.range(5.0, 35.0), rng.range(5.0, 35.0)])
                .collect();
            if uavs
                .iter()
                .any(|u| (u[0] - sam[0]).hypot(u[1] - sam[1]) < range + 10.0)
            {
                continue;
            }
            let body = json!({
                "scenario": name,
                "clearance_km": CLEARANCE_KM,
                "origin": {"lat_deg": origin_deg.0, "lon_deg": origin_deg.1},
                "situation": {"uavs": uavs.iter().map(|u| json!({"x_km": u[0], "y_km": u[1]})).collect::<Vec<_>>(),
                              "sams": [{"x_km": sam[0], "y_km": sam[1]}]},
            });
            let plan: Value = app.post_plan(&body).await.json().await.unwrap();
            if plan["outcome"]["status"] != "success" {
                unplanned.push(plan["outcome"]["caption"].as_str().unwrap().to_string());
                continue;
            }
            searched += usize::from(plan["search"]["searched"] == true);
            let mut docs = Vec::new();
            for uav in 0..2 {
                let r = post_with(
                    &app,
                    &format!("/plan?format=qgc&uav={uav}&firmware=ardupilot"),
                    None,
                    &body,
                )
                .await;
                assert_eq!(r.status(), StatusCode::OK);
                let doc = r.json::<Value>().await.unwrap();
                // Every file passes QGroundControl's documented format and flies the
                // plan's turn points in its time (tests/it/ground.rs says how).
                let route = &plan["waypoints"][uav];
                crate::ground::check_qgc_format(&doc, route, true);
                let items = crate::ground::checked_items(&doc, route, true);
                // ...and is read back, with its WPL twin, by pymavlink and MAVSDK.
                let wpl = post_with(&app, &format!("/plan?format=wpl&uav={uav}"), None, &body)
                    .await
                    .text()
                    .await
                    .unwrap();
                let stem = dir.path().join(format!("{name}-{}-{uav}", readers.len()));
                let (qgc_path, wpl_path) = (
                    stem.with_extension("plan"),
                    stem.with_extension("waypoints"),
                );
                std::fs::write(&qgc_path, doc.to_string()).unwrap();
                std::fs::write(&wpl_path, wpl).unwrap();
                let home = &doc["mission"]["plannedHomePosition"];
                readers.push(json!({
                    "wpl": wpl_path, "qgc": qgc_path,
                    "home": [home[0], home[1]],
                    "items": items,
                    "fence": {"circles": doc["geoFence"]["circles"], "polygon": doc["geoFence"]["polygons"][0]["polygon"]},
                }));
                docs.push(doc);
            }
            let strike_plan = plan["mission_time_s"].as_f64().unwrap();
            let t_end = strike_plan + 120.0;
            let r = engage(&sc, &file_paths(&sc, &docs, &origin, t_end), sam);
            let own = engage(&sc, &plan_paths(&plan, t_end), sam);
            margins.push(r.margin_km);
            plan_margins.push(own.margin_km);
            plan_struck += usize::from(own.strike_s.is_some());
            errors.push(r.strike_s.map_or(f64::NAN, |s| s - strike_plan));
            // The acceptance: every file keeps 1 km from each ready SAM's range and
            // strikes within 8 s of the plan's time.
            let late = r.strike_s.map(|s| s - strike_plan);
            if r.margin_km < 1.0 || !late.is_some_and(|e| e.abs() <= 8.0) {
                broken.push(format!(
                    "{uavs:?} vs SAM {sam:?}: margin {:.2} km (the plan's own {:.2}), strike {late:?} s from the plan",
                    r.margin_km, own.margin_km
                ));
            }
            flown += 1;
        }
        let struck = errors.iter().filter(|e| !e.is_nan()).count();
        let within_8 = errors.iter().filter(|e| e.abs() <= 8.0).count();
        let early = errors.iter().filter(|e| **e < -8.0).count();
        let safe_1km = margins.iter().filter(|m| **m >= 1.0).count();
        let safe = margins.iter().filter(|m| **m >= 0.0).count();
        let (lo, hi) = errors
            .iter()
            .filter(|e| !e.is_nan())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &e| {
                (lo.min(e), hi.max(e))
            });
        let mut sorted = margins.clone();
        sorted.sort_by(f64::total_cmp);
        let line = format!(
            "{name}: {flown} plans flown from their files; struck {struck}, within 8 s of the plan {within_8}, \
             more than 8 s early {early}; outside the ready SAM's range {safe}, by 1 km or more {safe_1km}; \
             margin min {:.2} km, median {:.2} km; strike time minus the plan's {lo:.1} to {hi:.1} s",
            sorted[0],
            sorted[sorted.len() / 2]
        );
        let mut own = plan_margins.clone();
        own.sort_by(f64::total_cmp);
        let line = format!(
            "{line}\n  the plans' own tracks under the same continuous rules: struck {plan_struck}, \
             outside by 1 km or more {}, margin min {:.2} km, median {:.2} km",
            own.iter().filter(|m| **m >= 1.0).count(),
            own[0],
            own[own.len() / 2]
        );
        let line = format!(
            "{line}\n  plans searched for (the policy's own came closer than {CLEARANCE_KM} km): {searched}; \
             starts without a successful plan keeping it (skipped): {} {unplanned:?}; \
             files that miss 1 km or 8 s: {}",
            unplanned.len(),
            broken.len()
        );
        eprintln!("{line}");
        report.push((name, unplanned.len(), broken));
    }
    // Every file read back by the libraries ground stations use, in one process.
    let list = dir.path().join("expected.json");
    let pairs = readers.len();
    std::fs::write(&list, Value::Array(readers).to_string()).unwrap();
    let out = std::process::Command::new(crate::helpers::python())
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/tools/check_ground_files.py"
        ))
        .arg(&list)
        .output()
        .expect("python with pymavlink and mavsdk (scripts/setup-python.sh)");
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout)
            .chars()
            .take(2000)
            .collect::<String>(),
        String::from_utf8_lossy(&out.stderr)
            .chars()
            .take(2000)
            .collect::<String>()
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        format!("ok: {pairs} plan and WPL pairs")
    );
    // What the files promise: a plan asked to keep 1 km from every ready SAM's range is
    // flown from its files outside every such range by 1 km and strikes within 8 s of
    // the plan. Starts the planner found no such plan for are few and printed above.
    for (name, unplanned, broken) in report {
        assert!(unplanned <= 20, "{name}: {unplanned} starts without a plan");
        assert!(
            broken.is_empty(),
            "{name}: files that do not fly their plan: {broken:?}"
        );
    }
}
