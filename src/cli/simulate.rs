//! `simulate`: roll a policy forward from a situation; print a summary or the plan's
//! JSON answer, and draw its picture.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::ValueEnum;

use super::{scenario_by_name, LoadedPolicy, PolicyArg, SearchArgs};
use crate::api::ground::FileOptions;
use crate::api::ground::{Firmware, GroundMission};
use crate::api::plan::{
    AltitudeDto, Limits, MissionStateDto, ModelFacts, Placement, PlanRequest, PlanResponse,
    SituationDto,
};
use crate::geo::{GeoOrigin, StartTime};
use crate::planner::search::{Actions, JobExtras, SearchJob};
use crate::planner::{drive, Cancel, Plan};
use crate::render::{picture_title, plan_svg};
use crate::rng::Rng;
use crate::sim::{randomise::sample_situation, Mission, Randomisation, Scenario, Situation};

/// Start randomisation for drawn situations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RandomiseArg {
    /// Nominal ± 10 km.
    Local,
    /// Anywhere on the map.
    Wide,
}

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Scenario name.
    #[arg(long, default_value = "fighter-jammer")]
    pub scenario: String,
    /// JSON file `{"uavs": [[x, y], ...], "sams": [[x, y], ...]}` in km; default the
    /// scenario's nominal start.
    #[arg(long, conflicts_with = "randomise")]
    pub situation: Option<PathBuf>,
    /// Draw the situation at random instead (with `--seed`).
    #[arg(long, value_enum)]
    pub randomise: Option<RandomiseArg>,
    /// Re-plan the rest of a mission under way: a JSON file in the form of
    /// `POST /plan`'s `state` (elapsed time; each UAV's position, heading, speed and
    /// whether it is alive; each SAM's position, whether it is alive and its
    /// re-engagement timer).
    #[arg(long, conflicts_with_all = ["situation", "randomise"])]
    pub state: Option<PathBuf>,
    /// Seed for `--randomise`.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// `scripted`, the path of an ONNX policy, or a trainer's `policy.json` /
    /// `checkpoint.json`; default `models/<scenario>.onnx`.
    #[arg(long)]
    pub policy: Option<PolicyArg>,
    /// Step cap (default the scenario's 1000).
    #[arg(long)]
    pub max_steps: Option<u32>,
    /// Safety buffer, km: every fighter and jammer keeps this far outside a ready SAM's
    /// range (the request's `clearance_km`; default 0).
    #[arg(long)]
    pub clearance_km: Option<f64>,
    /// Print the whole plan as JSON instead of a summary: exactly the answer of
    /// `POST /plan` for the same situation.
    #[arg(long)]
    pub json: bool,
    /// Also draw the plan as an SVG picture to this file.
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Also draw the plan as a PNG picture to this file (feature `png`).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Where the map's (0, 0) corner is on the Earth, `LAT,LON` degrees (WGS 84): the
    /// JSON answer then carries latitude and longitude, and `--qgc`/`--wpl` need it.
    #[arg(long, value_parser = parse_origin)]
    pub origin: Option<GeoOrigin>,
    /// The mission's start, RFC 3339 (e.g. `2026-12-14T09:30:00Z`): absolute times.
    #[arg(long, value_parser = StartTime::parse)]
    pub start_time: Option<StartTime>,
    /// Altitude of the UAVs in the ground-station files, m above their starts: one
    /// value for all, or one per UAV separated by commas (default 1000).
    #[arg(long, value_delimiter = ',')]
    pub altitude: Vec<f64>,
    /// Autopilot firmware of the QGroundControl plans.
    #[arg(long, value_enum, default_value = "px4")]
    pub firmware: Firmware,
    /// Write each UAV's QGroundControl `.plan` file into this folder (needs
    /// `--origin`), named as `POST /plan?format=qgc` names it.
    #[arg(long)]
    pub qgc: Option<PathBuf>,
    /// Write each UAV's MAVLink `QGC WPL 110` waypoint file into this folder (needs
    /// `--origin`).
    #[arg(long)]
    pub wpl: Option<PathBuf>,
    /// ONNX Runtime shared library.
    #[arg(long, env = "SEAD_ORT_LIB")]
    pub ort_lib: Option<PathBuf>,
    /// Planning by search (default `auto`, as the service: the deterministic rollout,
    /// and a search only when it does not succeed).
    #[command(flatten)]
    pub search: SearchArgs,
}

/// Runs `simulate`: the flags become the `POST /plan` request they stand for, which the
/// one entrance checks ([`PlanRequest::check`]), so the plan and its id are the
/// service's.
pub fn run(args: SimulateArgs) -> Result<()> {
    let mut scenario = scenario_by_name(&args.scenario)?;
    let policy_arg = match &args.policy {
        Some(p) => p.clone(),
        None => format!("models/{}.onnx", scenario.name)
            .parse()
            .map_err(anyhow::Error::msg)?,
    };
    let policy = LoadedPolicy::load(&policy_arg, args.ort_lib.clone())?;
    policy.expect_scenario(&scenario.name)?;
    if let Some(sc) = policy.scenario() {
        scenario.observation = sc.observation;
        scenario.action_frame = sc.action_frame;
    }
    let request = request(&args, &scenario)?;
    let model = policy.model_ref()?;
    let log_std = policy.log_std();
    let facts = ModelFacts {
        name: &model.name,
        scenario: &scenario,
        sha256: &model.sha256,
        log_std: log_std.as_deref(),
    };
    let needs_origin = args.qgc.is_some() || args.wpl.is_some();
    let checked = request
        .check(&facts, &Limits::UNLIMITED, needs_origin)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut actions = checked.actions.clone();
    if let Actions::Mean(opts) = &mut actions {
        // Not part of the service's request: the CLI's own experiment switch.
        opts.prior = args.search.prior;
    }
    let mut job = SearchJob::new(
        checked.mission.clone(),
        log_std,
        actions,
        JobExtras::default(),
        Cancel::new(),
    );
    drive(&mut job, policy.controller())?;
    let (searched, _) = job
        .into_result()
        .context("the planning job did not finish")?;
    let (mission, place, id) = (&checked.mission, &checked.place, &checked.plan_id);
    draw(&args, mission, &searched.plan, &policy)?;
    ground_files(&args, mission, &searched.plan, place, id)?;
    if args.json {
        let answer = PlanResponse::new(
            id.clone(),
            mission,
            model,
            checked.deterministic(),
            &searched,
            place,
        );
        println!("{}", serde_json::to_string_pretty(&answer)?);
    } else {
        print_summary(mission, &searched.plan, &policy.label());
        let r = &searched.report;
        if r.searched {
            println!(
                "search     {} : {} candidates in {} iterations, {} succeeded, {:.1} ms",
                r.mode.as_str(),
                r.candidates,
                r.iterations,
                r.succeeded,
                r.compute.as_secs_f64() * 1e3
            );
        }
    }
    Ok(())
}

/// The `POST /plan` request the flags stand for.
fn request(args: &SimulateArgs, scenario: &Scenario) -> Result<PlanRequest> {
    let mut request = PlanRequest::for_situation(scenario, &Situation::nominal(scenario));
    match &args.state {
        None => request.situation = Some(SituationDto::of(scenario, &situation(args, scenario)?)),
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            request.situation = None;
            request.state = Some(
                serde_json::from_str::<MissionStateDto>(&text)
                    .with_context(|| format!("parsing {}", path.display()))?,
            );
        }
    }
    request.max_steps = args.max_steps;
    request.clearance_km = args.clearance_km;
    request.search = args.search.request();
    request.origin = args.origin.map(Into::into);
    request.start_time = args.start_time.map(|t| t.at(0.0));
    request.altitude_m = match args.altitude.as_slice() {
        [] => None,
        [h] => Some(AltitudeDto::All(*h)),
        v => Some(AltitudeDto::PerUav(v.to_vec())),
    };
    Ok(request)
}

fn situation(args: &SimulateArgs, scenario: &Scenario) -> Result<Situation> {
    Ok(match (&args.situation, args.randomise) {
        (Some(path), _) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            serde_json::from_str::<Situation>(&text)
                .with_context(|| format!("parsing {}", path.display()))?
        }
        (None, Some(r)) => {
            let rnd = match r {
                RandomiseArg::Local => Randomisation::Local { radius_km: 10.0 },
                RandomiseArg::Wide => Randomisation::Wide,
            };
            sample_situation(scenario, rnd, &mut Rng::seed_from_u64(args.seed))
        }
        (None, None) => Situation::nominal(scenario),
    })
}

fn parse_origin(s: &str) -> Result<GeoOrigin, String> {
    let (lat, lon) = s
        .split_once(',')
        .ok_or_else(|| format!("give LAT,LON in degrees (got {s:?})"))?;
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .map_err(|e| format!("{v:?} is not a number: {e}"))
    };
    GeoOrigin::new(num(lat)?, num(lon)?).map_err(|e| e.to_string())
}

/// Writes each UAV's ground-station files into the folders asked for.
fn ground_files(
    args: &SimulateArgs,
    mission: &Mission,
    plan: &Plan,
    place: &Placement,
    plan_id: &str,
) -> Result<()> {
    if args.qgc.is_none() && args.wpl.is_none() {
        return Ok(());
    }
    let Some(origin) = place.origin else {
        bail!("--qgc and --wpl need --origin LAT,LON to place the map on the Earth");
    };
    if !plan.outcome.is_success() {
        eprintln!(
            "warning: the plan's outcome is {}: its ground-station files are named so",
            plan.outcome.caption()
        );
    }
    let ext = |e: &str| GroundMission::marked_ext(&plan.outcome, e);
    for uav in 0..mission.scenario().uavs.len() {
        let m = GroundMission::new(mission, plan, origin, place, uav, FileOptions::default());
        if let Some(dir) = &args.qgc {
            let path = dir.join(m.file_name(plan_id, &ext("plan")));
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let text = serde_json::to_string_pretty(&m.to_qgc(args.firmware))?;
            std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
            eprintln!("wrote {}", path.display());
        }
        if let Some(dir) = &args.wpl {
            let path = dir.join(m.file_name(plan_id, &ext("waypoints")));
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            std::fs::write(&path, m.to_wpl())
                .with_context(|| format!("writing {}", path.display()))?;
            eprintln!("wrote {}", path.display());
        }
        if args.qgc.is_some() || args.wpl.is_some() {
            eprintln!("  uav{uav} ends: {}", m.end.header_value());
        }
    }
    Ok(())
}

/// Writes the pictures asked for, titled as the service titles `POST /plan/render`.
fn draw(args: &SimulateArgs, mission: &Mission, plan: &Plan, policy: &LoadedPolicy) -> Result<()> {
    if args.svg.is_none() && args.png.is_none() {
        return Ok(());
    }
    let title = picture_title(&mission.scenario().name, &policy.planned_by());
    let svg = plan_svg(mission, plan, &title);
    if let Some(path) = &args.svg {
        std::fs::write(path, &svg).with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.png {
        #[cfg(feature = "png")]
        std::fs::write(
            path,
            crate::render::svg_to_png(&svg).map_err(anyhow::Error::msg)?,
        )
        .with_context(|| format!("writing {}", path.display()))?;
        #[cfg(not(feature = "png"))]
        bail!(
            "--png needs the `png` feature ({} not written)",
            path.display()
        );
    }
    Ok(())
}

fn print_summary(mission: &Mission, plan: &Plan, label: &str) {
    let (scenario, situation) = (mission.scenario(), mission.situation());
    println!("scenario   {}", scenario.name);
    println!("policy     {label}");
    let units: Vec<String> = situation
        .uavs
        .iter()
        .zip(&scenario.uavs)
        .map(|(p, u)| format!("{} ({:.1}, {:.1})", u.role.as_str(), p[0], p[1]))
        .chain(
            situation
                .sams
                .iter()
                .map(|p| format!("sam ({:.1}, {:.1})", p[0], p[1])),
        )
        .collect();
    if mission.start_step() == 0 {
        println!("start      {}", units.join(", "));
    } else {
        let t = mission.start_step() as f64 * scenario.dt_s;
        println!("now        t = {t:.0} s: {}", units.join(", "));
    }
    println!(
        "outcome    {} after {} steps ({:.0} s)",
        plan.outcome.caption(),
        plan.steps,
        plan.mission_time_s
    );
    println!("events");
    for e in &plan.events {
        println!(
            "  t = {:>6.0} s  step {:>4}  {} ({})",
            e.time_s,
            e.step,
            e.kind.label(scenario),
            e.kind.name()
        );
    }
}
