//! `sead_gym._sead`: the crate's own simulator for Python — not a re-implementation,
//! the same `sim::Env` — as two classes the Python package wraps in Gymnasium's and
//! PettingZoo's conventions (`sead_gym/`):
//!
//! * [`Env`] — one environment: `reset(seed, situation)`, `step(action)` with the
//!   events and outcome as a JSON `info`, the observation contract (layout name and
//!   version, action layout), the alive flags PettingZoo's agents follow, and the
//!   project's SVG/PNG picture of the episode so far (its actions flown again);
//! * [`VecEnv`] — N environments stepped in one call with the GIL released, numpy
//!   arrays in and out, autoreset as Gymnasium 1.x's default (`NEXT_STEP`: the call
//!   after an episode's end resets it and ignores its action).

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use sead_planner::planner::{plan_mission, Replay};
use sead_planner::policy::contract::action_layout;
use sead_planner::rng::Rng;
use sead_planner::sim::observation::ObsLayout;
use sead_planner::sim::{
    ActionFrame, Env as SimEnv, Mission, Outcome, Package, Randomisation, Scenario, Situation,
    StepResult,
};

/// Half-width of a `local` start, km (the trainer's default).
const LOCAL_RADIUS_KM: f64 = 10.0;

pub(crate) fn bad(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A snake_case name parsed as the serde form of `T` (a layout, an action frame).
fn named<T: serde::de::DeserializeOwned>(what: &str, name: &str) -> PyResult<T> {
    serde_json::from_value(serde_json::Value::String(name.into()))
        .map_err(|_| bad(format!("unknown {what} `{name}`")))
}

/// The built-in scenario `name`, with what the caller changes: the observation layout,
/// the action frame, the randomisation (`none`, `local`, `wide`), and for `strike` the
/// package (fighters, jammers, decoys, SAMs) and the map's side.
pub(crate) fn scenario_of(
    name: &str,
    observation: Option<&str>,
    action_frame: Option<&str>,
    randomise: Option<&str>,
    package: Option<(usize, usize, usize, usize)>,
    map_size_km: Option<f64>,
) -> PyResult<Scenario> {
    let mut sc =
        Scenario::by_name(name).ok_or_else(|| bad(format!("unknown scenario `{name}`")))?;
    if package.is_some() || map_size_km.is_some() {
        if !name.starts_with("strike") {
            return Err(bad("a package and a map side are for the strike scenarios"));
        }
        let (fighters, jammers, decoys, sams) = package.unwrap_or((2, 1, 1, 2));
        let p = Package {
            fighters,
            jammers,
            decoys,
            sams,
        };
        let mut s = Scenario::strike(p, map_size_km.unwrap_or(sc.map_size_km));
        if name.ends_with("fixed-wing") {
            s = s.fixed_wing();
        }
        sc = s;
    }
    if let Some(o) = observation {
        sc.observation = named::<ObsLayout>("observation layout", o)?;
    }
    if let Some(f) = action_frame {
        sc.action_frame = named::<ActionFrame>("action frame", f)?;
    }
    if let Some(r) = randomise {
        sc.randomisation = randomisation(r)?;
    }
    sc.validate()
        .map_err(|p| bad(format!("invalid scenario: {}", p.join("; "))))?;
    Ok(sc)
}

/// The scenario a model with ONNX `metadata` plays, with its layout and action frame,
/// checked by the server's own loader (an unknown contract or layout is refused, and
/// says why); `randomise` as [`scenario_of`]'s.
pub(crate) fn scenario_for_model(
    metadata: &std::collections::BTreeMap<String, String>,
    randomise: Option<&str>,
) -> PyResult<Scenario> {
    let meta = sead_planner::policy::PolicyMeta::from_props(metadata).map_err(bad)?;
    let mut sc = meta.scenario().map_err(bad)?;
    if let Some(r) = randomise {
        sc.randomisation = randomisation(r)?;
    }
    Ok(sc)
}

/// `none`, `local` (± 10 km about the nominal start) or `wide` (anywhere, by the
/// family's rules).
pub(crate) fn randomisation(r: &str) -> PyResult<Randomisation> {
    Ok(match r {
        "none" => Randomisation::None,
        "local" => Randomisation::Local {
            radius_km: LOCAL_RADIUS_KM,
        },
        "wide" => Randomisation::Wide,
        _ => return Err(bad(format!("randomise is none, local or wide, not `{r}`"))),
    })
}

/// The name [`randomisation`] parses.
pub(crate) fn randomisation_name(r: Randomisation) -> &'static str {
    match r {
        Randomisation::None => "none",
        Randomisation::Local { .. } => "local",
        Randomisation::Wide => "wide",
    }
}

/// The situation `state` starts from (for a picture flown again from it).
fn situation_of(env: &SimEnv) -> Situation {
    let st = env.state();
    Situation {
        uavs: st.uavs.iter().map(|u| [u.pos.x, u.pos.y]).collect(),
        sams: st.sams.iter().map(|s| [s.pos.x, s.pos.y]).collect(),
    }
}

/// How an episode ended, as the vector env's code: 0 not, 1 success, 2 failure,
/// 3 truncated.
pub(crate) fn outcome_code(o: Option<&Outcome>) -> i8 {
    match o {
        None => 0,
        Some(Outcome::Success) => 1,
        Some(Outcome::Failure { .. }) => 2,
        Some(Outcome::Truncated) => 3,
    }
}

/// One environment of a built-in scenario.
#[pyclass(module = "sead_gym._sead")]
pub struct Env {
    env: SimEnv,
    /// The episode's start, once reset (what `render` flies again).
    start: Option<Situation>,
    /// The episode's actions so far.
    actions: Vec<Vec<f32>>,
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (scenario, observation=None, action_frame=None, randomise=None, package=None, map_size_km=None))]
    fn new(
        scenario: &str,
        observation: Option<&str>,
        action_frame: Option<&str>,
        randomise: Option<&str>,
        package: Option<(usize, usize, usize, usize)>,
        map_size_km: Option<f64>,
    ) -> PyResult<Env> {
        let sc = scenario_of(
            scenario,
            observation,
            action_frame,
            randomise,
            package,
            map_size_km,
        )?;
        Ok(Env {
            env: SimEnv::new(sc).map_err(bad)?,
            start: None,
            actions: Vec::new(),
        })
    }

    /// The environment a model with ONNX `metadata` (its `metadata_props`) plays: its
    /// scenario, observation layout and action frame.
    #[staticmethod]
    #[pyo3(signature = (metadata, randomise=None))]
    fn for_model(
        metadata: std::collections::BTreeMap<String, String>,
        randomise: Option<&str>,
    ) -> PyResult<Env> {
        let sc = scenario_for_model(&metadata, randomise)?;
        Ok(Env {
            env: SimEnv::new(sc).map_err(bad)?,
            start: None,
            actions: Vec::new(),
        })
    }

    /// Length of the observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.scenario().obs_dim()
    }

    /// Length of the action (heading and speed per UAV, each in [-1, 1]).
    #[getter]
    fn act_dim(&self) -> usize {
        self.env.scenario().act_dim()
    }

    /// Rows of the observation a policy takes one at a time (one per UAV under the
    /// `unit` layouts, else 1).
    #[getter]
    fn rows(&self) -> usize {
        self.env.scenario().policy_rows()
    }

    /// The observation layout's name and version, as ONNX metadata records them.
    #[getter]
    fn layout(&self) -> (String, u32) {
        let l = self.env.scenario().observation;
        (l.name().to_string(), l.version())
    }

    /// The action layout string, as ONNX metadata records it.
    #[getter]
    fn action_layout(&self) -> String {
        action_layout(self.env.scenario())
    }

    /// The observation's feature names, in order.
    #[getter]
    fn feature_names(&self) -> Vec<String> {
        let sc = self.env.scenario();
        sc.observation.feature_names(sc)
    }

    /// The scenario's name.
    #[getter]
    fn scenario(&self) -> String {
        self.env.scenario().name.clone()
    }

    /// Each UAV's role (`fighter`, `jammer`, `decoy`), in order.
    #[getter]
    fn roles(&self) -> Vec<String> {
        let sc = self.env.scenario();
        sc.uavs
            .iter()
            .map(|u| u.role.as_str().to_string())
            .collect()
    }

    /// The step cap (an episode reaching it is truncated).
    #[getter]
    fn max_steps(&self) -> u32 {
        self.env.scenario().max_steps
    }

    /// How random starts are drawn now: `none`, `local` or `wide`.
    #[getter]
    fn randomise(&self) -> &'static str {
        randomisation_name(self.env.scenario().randomisation)
    }

    /// Sets how the next random starts are drawn: `none`, `local` or `wide`.
    fn set_randomise(&mut self, randomise: &str) -> PyResult<()> {
        let r = randomisation(randomise)?;
        self.env.set_randomisation(r);
        Ok(())
    }

    /// Whether each UAV is alive.
    fn alive(&self) -> Vec<bool> {
        self.env.state().uavs.iter().map(|u| u.alive).collect()
    }

    /// Gymnasium `reset`: a start drawn by the scenario's randomisation (re-seeded with
    /// `seed`, else its stream goes on), or `situation` (JSON: `{"uavs": [[x, y], …],
    /// "sams": [[x, y], …]}` in km) checked first. Returns the observation and the info
    /// as JSON.
    #[pyo3(signature = (seed=None, situation=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        situation: Option<&str>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, String)> {
        let (obs, info) = match situation {
            Some(s) => {
                let s: Situation =
                    serde_json::from_str(s).map_err(|e| bad(format!("situation: {e}")))?;
                if let Some(seed) = seed {
                    self.env.set_seed(seed);
                }
                self.env.reset_to(&s).map_err(bad)?
            }
            None => self.env.reset(seed),
        };
        self.start = Some(situation_of(&self.env));
        self.actions.clear();
        let info = serde_json::to_string(&info).map_err(bad)?;
        Ok((obs.into_pyarray(py), info))
    }

    /// Gymnasium `step`: `(obs, reward, terminated, truncated, info)`, the info as JSON
    /// (`step`, `events`, `outcome`).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool, String)> {
        if self.start.is_none() {
            return Err(bad("call reset before step"));
        }
        let a = action.as_array().to_vec();
        let r: StepResult = self.env.step(&a).map_err(bad)?;
        self.actions.push(a);
        let info = serde_json::to_string(&r.info).map_err(bad)?;
        Ok((
            r.obs.into_pyarray(py),
            r.reward,
            r.terminated,
            r.truncated,
            info,
        ))
    }

    /// The episode so far as the project's SVG picture: its actions flown again from its
    /// start, so the picture is the simulator's own (an episode under way is drawn to
    /// this step, its outcome "truncated").
    #[pyo3(signature = (title=None))]
    fn render_svg(&self, title: Option<&str>) -> PyResult<String> {
        let (mission, plan) = self.replayed()?;
        let title = title.map_or_else(|| mission.scenario().name.clone(), str::to_string);
        Ok(sead_planner::render::plan_svg(&mission, &plan, &title))
    }

    /// [`Env::render_svg`] as an `[height, width, 3]` array of bytes (Gymnasium's
    /// `rgb_array` frame).
    #[pyo3(signature = (title=None))]
    fn render_rgb<'py>(
        &self,
        py: Python<'py>,
        title: Option<&str>,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        let (w, h, rgba) =
            sead_planner::render::svg_to_rgba(&self.render_svg(title)?).map_err(bad)?;
        let rgb: Vec<u8> = rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        let a = numpy::ndarray::Array3::from_shape_vec((h as usize, w as usize, 3), rgb)
            .map_err(bad)?;
        Ok(a.into_pyarray(py))
    }

    /// [`Env::render_svg`] as PNG bytes.
    #[pyo3(signature = (title=None))]
    fn render_png(&self, title: Option<&str>) -> PyResult<Vec<u8>> {
        sead_planner::render::svg_to_png(&self.render_svg(title)?).map_err(bad)
    }
}

impl Env {
    /// The episode so far as a plan: its actions flown again from its start — to its
    /// end if it has ended, else to this step only (the picture's outcome then reads
    /// "truncated": cut at this step, the mission under way).
    fn replayed(&self) -> PyResult<(Mission, sead_planner::planner::Plan)> {
        let start = self.start.clone().ok_or_else(|| bad("call reset first"))?;
        let mut sc = self.env.scenario().clone();
        let so_far = self.actions.len() as u32;
        if !self.env.is_done() {
            sc.max_steps = so_far.max(1);
        }
        let mission = Mission::new(sc, start).map_err(bad)?;
        let mut plan = plan_mission(&mission, &Replay(self.actions.clone())).map_err(bad)?;
        if so_far == 0 {
            // Nothing flown yet: the start alone.
            plan.steps = 0;
            plan.mission_time_s = 0.0;
            plan.decisions.clear();
            plan.actions.clear();
            plan.events.retain(|e| e.step == 0);
            for t in &mut plan.tracks {
                t.truncate(1);
            }
        }
        Ok((mission, plan))
    }
}

/// The seed [`VecEnv::reset`] gives environment `i` for `seed`.
#[pyfunction]
fn derived_seed(seed: u64, i: u64) -> u64 {
    Rng::derive(seed, i).next_u64()
}

mod vector;
use vector::VecEnv;

/// The module.
#[pymodule]
fn _sead(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Env>()?;
    m.add_class::<VecEnv>()?;
    m.add_function(wrap_pyfunction!(derived_seed, m)?)?;
    Ok(())
}
