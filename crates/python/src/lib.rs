//! `reppo._reppo`: the native half of the `reppo` Python package.
//!
//! The Python package (`python/reppo/`) wraps these classes into a `gymnasium.Env`
//! (`reppo.UavEnv`), a `gymnasium.vector.VectorEnv` (`reppo.UavVectorEnv`) and a
//! checkpoint policy (`reppo.Policy`). Nothing here is meant to be used directly; the
//! type stubs are in `python/reppo/_reppo.pyi`.
//!
//! * [`Env`]: one environment; each call returns fresh NumPy arrays.
//! * [`VecCore`]: N environments stepped on a thread pool with the GIL released,
//!   writing into NumPy arrays it owns (no per-step allocation on the Rust side).
//! * [`Policy`]: a trained network from a `reppo train` checkpoint.
//! * [`train::Trainer`]: a run folder trained one update at a time, GIL released
//!   (`reppo.train`, `reppo.Run`, `reppo.ray.Trainable`).
//! * `grid_*`: the reproduce/study grids as steps for the Ray sweep (`reppo.sweep`).
//!
//! This crate is not in the workspace's `default-members`: `cargo test` at the root
//! never builds it, so the core crates need no Python.

mod config;
mod core;
mod grid;
mod pilots;
mod policy;
mod stats;
mod train;
mod vector;

use crate::core::{check_nan, obs_mode, EnvCore, NanAction};
use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// One UAV environment (the native part of `reppo.UavEnv`).
#[pyclass(module = "reppo._reppo")]
#[derive(Clone)]
pub struct Env {
    core: EnvCore,
    nan: NanAction,
    obs_dim: usize,
    state_dim: usize,
    action_dim: usize,
    contract_json: String,
    config_json: String,
}

impl Env {
    /// The env of a resolved world.
    fn of(
        world: &config::EnvWorld,
        mode: reppo_sim::ObsMode,
        nan: NanAction,
        record_path: bool,
    ) -> Self {
        let spec = world.spec(mode);
        Self {
            obs_dim: spec.obs_dim(),
            state_dim: spec.state_dim,
            action_dim: spec.action_dim,
            contract_json: crate::core::spec_json(&spec),
            config_json: serde_json::to_string(world.config()).expect("config serialises"),
            core: EnvCore::new(world, mode, record_path),
            nan,
        }
    }
}

#[pymethods]
impl Env {
    /// `Env(scenario, overrides, obs_mode, nan_action, record_path, worlds)`: `overrides`
    /// are the config keyword arguments (see the package README for the scheme);
    /// `worlds` a mixture file (then no scenario, scene or keyword; docs/WORLDS.md).
    #[new]
    #[pyo3(signature = (scenario=None, overrides=None, obs_mode="relative", nan_action="zero", record_path=false, worlds=None))]
    fn new(
        scenario: Option<&str>,
        overrides: Option<&Bound<'_, PyDict>>,
        obs_mode: &str,
        nan_action: &str,
        record_path: bool,
        worlds: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let world = config::resolve_env(scenario, overrides, worlds)?;
        let mode = crate::core::obs_mode(obs_mode)?;
        let nan = NanAction::parse(nan_action)?;
        Ok(Self::of(&world, mode, nan, record_path))
    }

    /// A copy with the same state (`copy.deepcopy`; Gymnasium and SB3 wrappers use it).
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    /// A copy with the same state (`copy.copy`).
    fn __copy__(&self) -> Self {
        self.clone()
    }

    /// Pickling: the config and the episode's exact state as JSON.
    fn __reduce__(&self, py: Python<'_>) -> PyResult<(Py<PyAny>, (String, String))> {
        let state = serde_json::to_string(&self.core.state())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let nan = serde_json::to_string(&self.nan).expect("serialises");
        let f = py
            .import("reppo._reppo")?
            .getattr("_env_from_state")?
            .unbind();
        Ok((f, (state, nan)))
    }

    /// Restarts the episode-seed stream from `seed` (Gymnasium's `reset(seed=...)`).
    fn reseed(&mut self, seed: u64) {
        self.core.reseed(seed);
    }

    /// Whether the episode-seed stream has been seeded.
    #[getter]
    fn seeded(&self) -> bool {
        self.core.seeded()
    }

    /// Starts an episode (the stream's next, or `episode_seed`): `(obs, episode_seed)`.
    #[pyo3(signature = (episode_seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        episode_seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, u64)> {
        if episode_seed.is_none() && !self.core.seeded() {
            return Err(PyValueError::new_err("reseed() before the first reset"));
        }
        let info = self.core.start(episode_seed);
        Ok((self.obs(py), info.episode_seed))
    }

    /// One step: `(obs, reward, terminated, truncated, outcome, avoidance, step,
    /// navigation, progress, steps)` (the reward terms of [`reppo_sim::REWARD_TERMS`]), `outcome` as a code (0 running, 1 success, 2 collision,
    /// 3 timeout).
    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (a0, a1, a2=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        a0: f32,
        a1: f32,
        a2: Option<f32>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        u8,
        f64,
        f64,
        f64,
        f64,
        u32,
    )> {
        let a: Vec<f32> = [a0, a1].into_iter().chain(a2).collect();
        if a.len() != self.action_dim {
            return Err(PyValueError::new_err(format!(
                "action must have {} components, got {}",
                self.action_dim,
                a.len()
            )));
        }
        check_nan(&a, a.len(), self.nan)?;
        let (info, v) = self.core.step(&a);
        Ok((
            self.obs(py),
            info.reward as f64,
            info.terminated,
            info.truncated,
            v.outcome,
            v.comps[0] as f64,
            v.comps[1] as f64,
            v.comps[2] as f64,
            v.comps[3] as f64,
            v.steps,
        ))
    }

    /// The current observation (a new array).
    fn obs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        let mut o = vec![0.0f32; self.obs_dim];
        self.core.observe(&mut o);
        PyArray1::from_vec(py, o)
    }

    /// The top-down picture, `[height, width, 3]` uint8.
    #[pyo3(signature = (width=600, height=630, title=""))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        height: u32,
        title: &str,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let buf = py.detach(|| self.core.render(width, height, title))?;
        let arr = PyArray1::from_vec(py, buf);
        arr.reshape([height as usize, width as usize, 3])
    }

    /// Numbers per observation (`4 * rays + state_dim`).
    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Numbers of the state part (4 in the plane, 6 at free altitude).
    #[getter]
    fn state_dim(&self) -> usize {
        self.state_dim
    }
    /// The world's contract as JSON (`crate::core::spec_json`): bounds and names.
    #[getter]
    fn contract_json(&self) -> &str {
        &self.contract_json
    }
    /// Numbers per action (2 in the plane, 3 at free altitude).
    #[getter]
    fn action_dim(&self) -> usize {
        self.action_dim
    }
    /// The resolved simulator config as JSON (of a mixture: its first world's).
    #[getter]
    fn config_json(&self) -> &str {
        &self.config_json
    }
    /// The mixture of worlds as JSON (`name`, `entries`: each world's `name`, `weight`
    /// and `sim` config), or None for one world.
    #[getter]
    fn mixture_json(&self) -> Option<String> {
        self.core
            .mixture()
            .map(|m| serde_json::to_string(m).expect("mixture serialises"))
    }
    /// The index, in the mixture, of the running episode's world (0 for one world).
    #[getter]
    fn world(&self) -> usize {
        self.core.slot.world()
    }
    /// Steps taken in the running episode.
    #[getter]
    fn steps(&self) -> u32 {
        self.core.env().steps()
    }
    /// The running episode's seed.
    #[getter]
    fn episode_seed(&self) -> u64 {
        self.core.env().episode_seed()
    }
    /// `(x, y, heading, speed)` of the UAV, world units.
    #[getter]
    fn pose(&self) -> (f32, f32, f32, f32) {
        let p = self.core.env().pose();
        (p.pos.x, p.pos.y, p.heading, p.speed)
    }
    /// `(x, y, heading)` of the episode's start.
    #[getter]
    fn start(&self) -> (f32, f32, f32) {
        let p = self.core.env().start();
        (p.pos.x, p.pos.y, p.heading)
    }
    /// `(x, y)` of the target.
    #[getter]
    fn target(&self) -> (f32, f32) {
        let t = self.core.env().target();
        (t.x, t.y)
    }
}

/// Rebuilds a pickled [`Env`].
#[pyfunction]
fn _env_from_state(state: &str, nan: &str) -> PyResult<Env> {
    let state: crate::core::CoreState = serde_json::from_str(state)
        .map_err(|e| PyValueError::new_err(format!("pickled env state: {e}")))?;
    let nan: NanAction = serde_json::from_str(nan)
        .map_err(|e| PyValueError::new_err(format!("pickled env state: {e}")))?;
    let world = EnvCore::world_of(&state);
    let mode = state.mode;
    let core = EnvCore::from_state(state)?;
    Ok(Env {
        core,
        ..Env::of(&world, mode, nan, false)
    })
}

/// The validated config of `scenario` with `overrides`, as JSON (raises like `Env`).
#[pyfunction]
#[pyo3(signature = (scenario, overrides=None))]
fn resolve_config(scenario: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    let cfg = config::resolve(scenario, overrides)?;
    Ok(serde_json::to_string(&cfg).expect("config serialises"))
}

/// Checks an `obs_mode` string (raises `ValueError`).
#[pyfunction]
fn check_obs_mode(mode: &str) -> PyResult<()> {
    obs_mode(mode).map(|_| ())
}

/// The resumable checkpoint of the run folder `run` (`checkpoints/latest.safetensors`:
/// the one spelling of the path, shared with the CLI and the lab).
#[pyfunction]
fn latest_checkpoint(run: std::path::PathBuf) -> std::path::PathBuf {
    reppo_run::latest_checkpoint(&run)
}

/// The checkpoint of pretrained model `name` (`models/<name>/model.safetensors`, found by
/// `reppo_run::models::model_dir`), or a `ValueError` naming the models there are.
#[pyfunction]
fn model_path(name: &str) -> PyResult<std::path::PathBuf> {
    reppo_run::models::model_dir(name)
        .map(|d| d.join(reppo_run::models::MODEL_FILE))
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
}

/// The evaluation seed of the grids' held-out episodes for a run trained with
/// `train_seed` (`1000 + train_seed`, as `reppo reproduce` and `reppo study` use).
#[pyfunction]
fn held_out_eval_seed(train_seed: u64) -> u64 {
    reppo_ppo::held_out_eval_seed(train_seed)
}

/// The episode seeds of `episodes` held-out evaluation episodes under `eval_seed`, exactly
/// those `reppo eval --seed` and `eval.json` fly (each >= 2^63, so disjoint from every
/// training episode): `UavEnv.reset(options={"episode_seed": s})` plays one, so another
/// learner can be evaluated on the same episodes.
#[pyfunction]
fn eval_episode_seeds(eval_seed: u64, episodes: u64) -> PyResult<Vec<u64>> {
    if episodes > 1_000_000 {
        return Err(PyValueError::new_err(format!(
            "episodes = {episodes}: at most 1000000"
        )));
    }
    Ok((0..episodes)
        .map(|k| reppo_ppo::eval_episode_seed(eval_seed, k))
        .collect())
}

/// The native module.
#[pymodule]
fn _reppo(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Env>()?;
    m.add_class::<vector::VecCore>()?;
    m.add_class::<policy::Policy>()?;
    m.add_class::<pilots::Pilot>()?;
    m.add_class::<train::Trainer>()?;
    m.add_function(wrap_pyfunction!(train::resolve_train_config, m)?)?;
    m.add_function(wrap_pyfunction!(eval_episode_seeds, m)?)?;
    m.add_function(wrap_pyfunction!(held_out_eval_seed, m)?)?;
    m.add_function(wrap_pyfunction!(latest_checkpoint, m)?)?;
    m.add_function(wrap_pyfunction!(model_path, m)?)?;
    m.add_function(wrap_pyfunction!(train::evaluate_checkpoint, m)?)?;
    m.add_function(wrap_pyfunction!(train::run_summary, m)?)?;
    m.add_function(wrap_pyfunction!(train::train_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(grid::grid_prepare, m)?)?;
    m.add_function(wrap_pyfunction!(grid::grid_done, m)?)?;
    m.add_function(wrap_pyfunction!(grid::grid_run, m)?)?;
    m.add_function(wrap_pyfunction!(grid::grid_baselines, m)?)?;
    m.add_function(wrap_pyfunction!(grid::grid_long_runs, m)?)?;
    m.add_function(wrap_pyfunction!(grid::grid_report, m)?)?;
    m.add_function(wrap_pyfunction!(resolve_config, m)?)?;
    m.add_function(wrap_pyfunction!(_env_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_iqm, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_poi, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_profile, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_percentile_interval, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_iqm_interval, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_poi_interval, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_bootstrap, m)?)?;
    m.add_function(wrap_pyfunction!(check_obs_mode, m)?)?;
    m.add_function(wrap_pyfunction!(policy::write_init_checkpoint, m)?)?;
    m.add_function(wrap_pyfunction!(policy::export_onnx, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The scenario of a request that names none, shared with `reppo train` and `reppo env`.
    m.add("DEFAULT_SCENARIO", reppo_run::DEFAULT_SCENARIO.name())?;
    // Names Python's `info` and spaces use, from the simulator's contract.
    m.add("REWARD_TERMS", reppo_sim::REWARD_TERMS.to_vec())?;
    let outcomes: Vec<&str> = reppo_sim::Outcome::ALL.iter().map(|o| o.name()).collect();
    m.add("OUTCOMES", outcomes)?;
    Ok(())
}
