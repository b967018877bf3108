//! [`VecEnv`]: N environments of one scenario stepped in one call with the GIL
//! released, numpy arrays in and out, Gymnasium 1.x's `NEXT_STEP` autoreset.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use sead_planner::rng::Rng;
use sead_planner::sim::{Env as SimEnv, Scenario};

use crate::{bad, outcome_code, scenario_for_model, scenario_of};

/// N environments of one scenario stepped together.
#[pyclass(module = "sead_gym._sead")]
pub struct VecEnv {
    envs: Vec<SimEnv>,
    /// Ended at the last step: reset by the next (Gymnasium's `NEXT_STEP` autoreset).
    ended: Vec<bool>,
    obs_dim: usize,
    act_dim: usize,
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (scenario, num_envs, observation=None, action_frame=None, randomise=None, package=None, map_size_km=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scenario: &str,
        num_envs: usize,
        observation: Option<&str>,
        action_frame: Option<&str>,
        randomise: Option<&str>,
        package: Option<(usize, usize, usize, usize)>,
        map_size_km: Option<f64>,
    ) -> PyResult<VecEnv> {
        let sc = scenario_of(
            scenario,
            observation,
            action_frame,
            randomise,
            package,
            map_size_km,
        )?;
        VecEnv::of(sc, num_envs)
    }

    /// `num_envs` environments of what a model with ONNX `metadata` plays (see
    /// [`Env::for_model`]).
    #[staticmethod]
    #[pyo3(signature = (metadata, num_envs, randomise=None))]
    fn for_model(
        metadata: std::collections::BTreeMap<String, String>,
        num_envs: usize,
        randomise: Option<&str>,
    ) -> PyResult<VecEnv> {
        VecEnv::of(scenario_for_model(&metadata, randomise)?, num_envs)
    }

    /// Sets how the next random starts of every environment are drawn: `none`,
    /// `local` or `wide`.
    fn set_randomise(&mut self, randomise: &str) -> PyResult<()> {
        let r = crate::randomisation(randomise)?;
        self.envs.iter_mut().for_each(|e| e.set_randomisation(r));
        Ok(())
    }

    /// How random starts are drawn now.
    #[getter]
    fn randomise(&self) -> &'static str {
        crate::randomisation_name(self.envs[0].scenario().randomisation)
    }

    /// Environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// Length of one observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Length of one action.
    #[getter]
    fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Resets every environment: environment `i` with the seed derived from
    /// `(seed, i)` (`None`: each goes on with its stream). Returns `obs [N, obs_dim]`.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let d = self.obs_dim;
        let obs = py.detach(|| {
            let mut obs = Vec::with_capacity(self.envs.len() * d);
            for (i, env) in self.envs.iter_mut().enumerate() {
                let s = seed.map(|s| Rng::derive(s, i as u64).next_u64());
                obs.extend(env.reset(s).0);
            }
            obs
        });
        self.ended.iter_mut().for_each(|e| *e = false);
        let n = self.envs.len();
        Ok(Array2::from_shape_vec((n, d), obs)
            .map_err(bad)?
            .into_pyarray(py))
    }

    /// Resets environment `i` with `seeds[i]` exactly (one seed per environment: the
    /// starts of an evaluation). Returns `obs [N, obs_dim]`.
    fn reset_each<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (n, d) = (self.envs.len(), self.obs_dim);
        if seeds.len() != n {
            return Err(bad(format!("{} seeds for {n} environments", seeds.len())));
        }
        let obs = py.detach(|| {
            let mut obs = Vec::with_capacity(n * d);
            for (env, &s) in self.envs.iter_mut().zip(&seeds) {
                obs.extend(env.reset(Some(s)).0);
            }
            obs
        });
        self.ended.iter_mut().for_each(|e| *e = false);
        Ok(Array2::from_shape_vec((n, d), obs)
            .map_err(bad)?
            .into_pyarray(py))
    }

    /// Steps every environment with its row of `actions [N, act_dim]`. An environment
    /// whose episode ended at the last call is reset instead (its action ignored;
    /// reward 0, neither flag). Returns `(obs [N, obs_dim], rewards [N],
    /// terminated [N], truncated [N], outcome [N])`, the outcome coded 0 (going on),
    /// 1 success, 2 failure, 3 truncated.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<i8>>,
    )> {
        let (n, d, a) = (self.envs.len(), self.obs_dim, self.act_dim);
        if actions.shape() != [n, a] {
            return Err(bad(format!(
                "actions must be [{n}, {a}], not {:?}",
                actions.shape()
            )));
        }
        // A copy: the GIL is released below, and another thread may write the array.
        let owned: Vec<f32> = match actions.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => actions.as_array().iter().copied().collect(),
        };
        let flat = owned.as_slice();
        let (envs, ended) = (&mut self.envs, &mut self.ended);
        let out = py.detach(|| -> Result<_, String> {
            let mut obs = Vec::with_capacity(n * d);
            let mut rew = vec![0.0f64; n];
            let mut term = vec![false; n];
            let mut trunc = vec![false; n];
            let mut code = vec![0i8; n];
            for (i, env) in envs.iter_mut().enumerate() {
                if ended[i] {
                    obs.extend(env.reset(None).0);
                    ended[i] = false;
                    continue;
                }
                let r = env
                    .step(&flat[i * a..(i + 1) * a])
                    .map_err(|e| e.to_string())?;
                rew[i] = r.reward;
                term[i] = r.terminated;
                trunc[i] = r.truncated;
                code[i] = outcome_code(r.info.outcome.as_ref());
                ended[i] = r.terminated || r.truncated;
                obs.extend(r.obs);
            }
            Ok((obs, rew, term, trunc, code))
        });
        let (obs, rew, term, trunc, code) = out.map_err(bad)?;
        Ok((
            Array2::from_shape_vec((n, d), obs)
                .map_err(bad)?
                .into_pyarray(py),
            rew.into_pyarray(py),
            term.into_pyarray(py),
            trunc.into_pyarray(py),
            code.into_pyarray(py),
        ))
    }
}

impl VecEnv {
    fn of(sc: Scenario, num_envs: usize) -> PyResult<VecEnv> {
        if num_envs == 0 {
            return Err(bad("num_envs must be at least 1"));
        }
        let envs = (0..num_envs)
            .map(|_| SimEnv::new(sc.clone()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(bad)?;
        Ok(VecEnv {
            ended: vec![false; num_envs],
            obs_dim: sc.obs_dim(),
            act_dim: sc.act_dim(),
            envs,
        })
    }
}
