//! N environments stepped natively (the engine of `reppo.UavVectorEnv`): a
//! [`reppo_sim::VecEnv`], the vector env the learner trains on, in either auto-reset mode.
//!
//! The core owns its output arrays as NumPy arrays; `step` writes into them in place on
//! a thread pool with the GIL released, then the Python side reads them (and copies
//! them when the caller asked for copies). Each env only touches its own rows, so the
//! results do not depend on the thread count.
//!
//! # Auto-reset
//! * NEXT_STEP (Gymnasium's default): the step that ends an episode returns its last
//!   observation; the env's next `step` ignores its action, starts the next episode and
//!   returns that episode's first observation with reward 0 and both flags false.
//!   `flag[i]` is true where that reset happened on this call.
//! * SAME_STEP: the ending step starts the next episode at once; `obs` is the new
//!   episode's first observation, `final_obs`/`final_*` hold the ended episode's last
//!   observation and step info, and `flag[i]` marks the envs whose episode ended.

use crate::config::EnvWorld;
use crate::core::{check_nan, InfoVals, NanAction};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use reppo_sim::{derive_seed, AutoReset, Outcome, Vec2, VecEnv};

/// The keys of `info`, in the order `UavEnv` writes them; an env over a mixture of
/// worlds adds `world` (the name of the episode's world).
const INFO_KEYS: [&str; 9] = [
    "outcome",
    "is_success",
    "reward_avoidance",
    "reward_step",
    "reward_navigation",
    "reward_progress",
    "episode_seed",
    "steps",
    "world",
];

/// The info values of each env after the latest call.
#[derive(Clone, Copy, Debug, Default)]
struct Out {
    /// NEXT_STEP: reset on this call; SAME_STEP: episode ended on this call.
    flag: bool,
    /// The `info` of the env's current state.
    info: InfoVals,
    /// SAME_STEP: the `final_info` of the episode that ended.
    fin: InfoVals,
}

/// N environments with NumPy output buffers (see the module docs).
#[pyclass(module = "reppo._reppo")]
pub struct VecCore {
    venv: VecEnv,
    seeded: Vec<bool>,
    paths: Option<Vec<Vec<Vec2>>>,
    outs: Vec<Out>,
    same_step: bool,
    nan: NanAction,
    obs_dim: usize,
    action_dim: usize,
    rays_dim: usize,
    contract_json: String,
    config_json: String,
    /// The mixture as JSON, when the envs fly one.
    mixture_json: Option<String>,
    /// The names of the mixture's worlds (empty for one world: no `world` key).
    world_names: Vec<Py<PyString>>,
    /// `[n, obs_dim]` float32: current observations.
    #[pyo3(get)]
    obs: Py<PyArray2<f32>>,
    /// `[n, obs_dim]` float32: SAME_STEP's final observations (valid where `flag`).
    #[pyo3(get)]
    final_obs: Py<PyArray2<f32>>,
    /// `[n]` float64 rewards of the latest step.
    #[pyo3(get)]
    reward: Py<PyArray1<f64>>,
    /// `[n]` bool.
    #[pyo3(get)]
    terminated: Py<PyArray1<bool>>,
    /// `[n]` bool.
    #[pyo3(get)]
    truncated: Py<PyArray1<bool>>,
    /// `[n]` bool: NEXT_STEP: reset on this call; SAME_STEP: episode ended on this call.
    #[pyo3(get)]
    flag: Py<PyArray1<bool>>,
    names: Vec<Py<PyString>>,
    keys: Vec<Py<PyString>>,
}

macro_rules! rw {
    ($py:expr, $arr:expr) => {
        $arr.bind($py).readwrite()
    };
}

#[pymethods]
impl VecCore {
    /// `VecCore(scenario, num_envs, overrides, obs_mode, nan_action, threads,
    /// same_step, record_path, worlds)`.
    #[new]
    #[pyo3(signature = (scenario, num_envs, overrides=None, obs_mode="relative", nan_action="zero", threads=1, same_step=false, record_path=false, worlds=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: Option<&str>,
        num_envs: usize,
        overrides: Option<&Bound<'_, PyDict>>,
        obs_mode: &str,
        nan_action: &str,
        threads: usize,
        same_step: bool,
        record_path: bool,
        worlds: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        if num_envs == 0 || num_envs > reppo_sim::MAX_ENVS {
            return Err(PyValueError::new_err(format!(
                "num_envs must be in 1..={}, got {num_envs}",
                reppo_sim::MAX_ENVS
            )));
        }
        if threads == 0 || threads > 1024 {
            return Err(PyValueError::new_err("threads must be in 1..=1024"));
        }
        let world = crate::config::resolve_env(scenario, overrides, worlds)?;
        let mode = crate::core::obs_mode(obs_mode)?;
        let nan = NanAction::parse(nan_action)?;
        let n = num_envs;
        let spec = world.spec(mode);
        let d = spec.obs_dim();
        let autoreset = if same_step {
            AutoReset::SameStep
        } else {
            AutoReset::NextStep
        };
        let venv = match &world {
            EnvWorld::One(cfg) => VecEnv::new(cfg, n, 0, mode, threads),
            EnvWorld::Mix(mix) => VecEnv::new_mixed(mix, n, 0, mode, threads),
        }
        .map_err(|e| PyValueError::new_err(e.to_string()))?
        .with_autoreset(autoreset);
        let mixture = world.mixture();
        Ok(Self {
            venv,
            seeded: vec![false; n],
            paths: record_path.then(|| vec![Vec::new(); n]),
            outs: vec![Out::default(); n],
            same_step,
            nan,
            obs_dim: d,
            action_dim: spec.action_dim,
            rays_dim: spec.ray_dim(),
            contract_json: crate::core::spec_json(&spec),
            config_json: serde_json::to_string(world.config()).expect("config serialises"),
            mixture_json: mixture.map(|m| serde_json::to_string(m).expect("mixture serialises")),
            world_names: mixture
                .map(|m| {
                    m.entries
                        .iter()
                        .map(|e| PyString::intern(py, &e.name).unbind())
                        .collect()
                })
                .unwrap_or_default(),
            obs: PyArray2::zeros(py, [n, d], false).unbind(),
            final_obs: PyArray2::zeros(py, [n, d], false).unbind(),
            reward: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::zeros(py, n, false).unbind(),
            truncated: PyArray1::zeros(py, n, false).unbind(),
            flag: PyArray1::zeros(py, n, false).unbind(),
            names: Outcome::ALL
                .iter()
                .map(|o| PyString::intern(py, o.name()).unbind())
                .collect(),
            keys: INFO_KEYS
                .iter()
                .flat_map(|k| [k.to_string(), format!("_{k}")])
                .map(|k| PyString::intern(py, &k).unbind())
                .collect(),
        })
    }

    /// Vector envs hold threads and shared NumPy buffers: not copied (a clear error
    /// instead of a broken copy). Make a new one with the same arguments instead.
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyResult<()> {
        Err(pyo3::exceptions::PyTypeError::new_err(
            "a UavVectorEnv cannot be deep-copied; create another with the same arguments (single UavEnvs can be copied and pickled)",
        ))
    }

    /// Not picklable (see `__deepcopy__`).
    fn __reduce__(&self) -> PyResult<()> {
        Err(pyo3::exceptions::PyTypeError::new_err(
            "a UavVectorEnv cannot be pickled; create another with the same arguments (single UavEnvs can be copied and pickled)",
        ))
    }

    /// Number of envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.venv.len()
    }
    /// Numbers per observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Numbers per action (2 in the plane, 3 at free altitude).
    #[getter]
    fn action_dim(&self) -> usize {
        self.action_dim
    }
    /// Numbers of the state part of an observation.
    #[getter]
    fn state_dim(&self) -> usize {
        self.obs_dim - self.rays_dim
    }
    /// The world's contract as JSON (`crate::core::spec_json`): bounds and names.
    #[getter]
    fn contract_json(&self) -> &str {
        &self.contract_json
    }
    /// The resolved simulator config as JSON (of a mixture: its first world's).
    #[getter]
    fn config_json(&self) -> &str {
        &self.config_json
    }
    /// The mixture of worlds as JSON, or None for one world.
    #[getter]
    fn mixture_json(&self) -> Option<String> {
        self.mixture_json.clone()
    }
    /// Threads used for stepping.
    #[getter]
    fn threads(&self) -> usize {
        self.venv.threads()
    }
    /// Whether each env's seed stream is set.
    fn seeded(&self) -> Vec<bool> {
        self.seeded.clone()
    }

    /// Resets every env: env `i` is reseeded from `seeds[i]` when that is not None
    /// (every env must have been seeded once), then starts its stream's next episode.
    /// Writes `obs`; `infos()` then gives the reset infos.
    fn reset(&mut self, py: Python<'_>, seeds: Vec<Option<u64>>) -> PyResult<()> {
        let n = self.venv.len();
        if seeds.len() != n {
            return Err(PyValueError::new_err(format!(
                "reset needs {n} seeds, got {}",
                seeds.len()
            )));
        }
        if (0..n).any(|i| seeds[i].is_none() && !self.seeded[i]) {
            return Err(PyValueError::new_err(
                "every env needs a seed at its first reset",
            ));
        }
        for (i, s) in seeds.iter().enumerate() {
            if let Some(s) = s {
                self.venv.reseed(i, derive_seed(*s, 0));
                self.seeded[i] = true;
            }
        }
        for i in 0..n {
            let seed = self.venv.start_next(i);
            self.outs[i] = Out {
                info: InfoVals {
                    episode_seed: seed,
                    world: self.venv.world(i) as u16,
                    ..InfoVals::default()
                },
                ..Out::default()
            };
            if let Some(p) = &mut self.paths {
                p[i].clear();
                p[i].push(self.venv.env(i).pose().pos);
            }
        }
        rw!(py, self.obs)
            .as_slice_mut()?
            .copy_from_slice(self.venv.obs());
        for a in [&self.terminated, &self.truncated, &self.flag] {
            a.bind(py).readwrite().as_slice_mut()?.fill(false);
        }
        rw!(py, self.reward).as_slice_mut()?.fill(0.0);
        Ok(())
    }

    /// Steps every env with `actions` (`[n, action_dim]` float32, C-contiguous), GIL
    /// released. Returns whether any episode ended under SAME_STEP (then
    /// `final_obs_objects` and `infos(final_info=True)` describe them).
    fn step(&mut self, py: Python<'_>, actions: PyReadonlyArray2<'_, f32>) -> PyResult<bool> {
        let (n, d, a) = (self.venv.len(), self.obs_dim, self.action_dim);
        if actions.shape() != [n, a] {
            return Err(PyValueError::new_err(format!(
                "actions must have shape ({n}, {a}), got {:?}",
                actions.shape()
            )));
        }
        let acts = actions.as_slice()?;
        check_nan(acts, a, self.nan)?;
        let venv = &mut self.venv;
        py.detach(|| venv.step(acts));
        rw!(py, self.obs)
            .as_slice_mut()?
            .copy_from_slice(self.venv.obs());
        let mut fobs_g = rw!(py, self.final_obs);
        let fobs = fobs_g.as_slice_mut()?;
        let mut rew = rw!(py, self.reward);
        let mut term = rw!(py, self.terminated);
        let mut trunc = rw!(py, self.truncated);
        let mut flag = rw!(py, self.flag);
        let (rew, term, trunc, flag) = (
            rew.as_slice_mut()?,
            term.as_slice_mut()?,
            trunc.as_slice_mut()?,
            flag.as_slice_mut()?,
        );
        let mut any_final = false;
        for (i, st) in self.venv.steps().iter().enumerate() {
            rew[i] = st.reward as f64;
            term[i] = st.terminated;
            trunc[i] = st.truncated;
            let info = InfoVals::of(st);
            let out = if self.same_step && st.reset {
                // The ending step started the next episode: its reset info is current.
                fobs[i * d..(i + 1) * d]
                    .copy_from_slice(&self.venv.final_obs()[i * d..(i + 1) * d]);
                any_final = true;
                Out {
                    flag: true,
                    info: InfoVals {
                        episode_seed: self.venv.env(i).episode_seed(),
                        world: self.venv.world(i) as u16,
                        ..InfoVals::default()
                    },
                    fin: info,
                }
            } else {
                Out {
                    flag: st.reset,
                    info,
                    fin: InfoVals::default(),
                }
            };
            self.outs[i] = out;
            if let Some(p) = &mut self.paths {
                if st.reset {
                    p[i].clear();
                }
                p[i].push(self.venv.env(i).pose().pos);
            }
            flag[i] = out.flag;
        }
        Ok(any_final)
    }

    /// The latest `info` dict exactly as `SyncVectorEnv` batches `UavEnv` infos: per key
    /// a fresh array and a `_key` mask (all true). With `final=True`, SAME_STEP's
    /// `final_info` of the envs whose episode ended (masked to them).
    #[pyo3(signature = (final_info=false))]
    fn infos<'py>(&self, py: Python<'py>, final_info: bool) -> PyResult<Bound<'py, PyDict>> {
        let vals: Vec<Option<InfoVals>> = self
            .outs
            .iter()
            .map(|u| match (final_info, u.flag) {
                (false, _) => Some(u.info),
                (true, true) => Some(u.fin),
                (true, false) => None,
            })
            .collect();
        let mask: Vec<bool> = vals.iter().map(|v| v.is_some()).collect();
        let d = PyDict::new(py);
        let put = |k: usize, v: Bound<'py, PyAny>| -> PyResult<()> {
            d.set_item(self.keys[2 * k].bind(py), v)?;
            d.set_item(
                self.keys[2 * k + 1].bind(py),
                PyArray1::from_slice(py, &mask),
            )
        };
        let outcome: Vec<Py<PyAny>> = vals
            .iter()
            .map(|v| match v {
                Some(v) => self.names[v.outcome as usize].clone_ref(py).into_any(),
                None => py.None(),
            })
            .collect();
        put(0, PyArray1::from_vec(py, outcome).into_any())?;
        let success: Vec<bool> = vals
            .iter()
            .map(|v| v.is_some_and(|v| v.outcome == 1))
            .collect();
        put(1, PyArray1::from_slice(py, &success).into_any())?;
        for k in 0..4 {
            let x: Vec<f64> = vals
                .iter()
                .map(|v| v.map_or(0.0, |v| v.comps[k] as f64))
                .collect();
            put(2 + k, PyArray1::from_slice(py, &x).into_any())?;
        }
        let seeds: Vec<i64> = vals
            .iter()
            .map(|v| v.map_or(0, |v| v.episode_seed as i64))
            .collect();
        put(6, PyArray1::from_slice(py, &seeds).into_any())?;
        let steps: Vec<i64> = vals
            .iter()
            .map(|v| v.map_or(0, |v| v.steps as i64))
            .collect();
        put(7, PyArray1::from_slice(py, &steps).into_any())?;
        if !self.world_names.is_empty() {
            let world: Vec<Py<PyAny>> = vals
                .iter()
                .map(|v| match v {
                    Some(v) => self.world_names[v.world as usize].clone_ref(py).into_any(),
                    None => py.None(),
                })
                .collect();
            put(8, PyArray1::from_vec(py, world).into_any())?;
        }
        Ok(d)
    }

    /// SAME_STEP's `final_obs` as `SyncVectorEnv` gives it: an object array with a copy
    /// of the final observation where an episode ended and None elsewhere.
    fn final_obs_objects<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<Py<PyAny>>>> {
        let d = self.obs_dim;
        let f = self.final_obs.bind(py).readonly();
        let f = f.as_slice()?;
        let v: Vec<Py<PyAny>> = self
            .outs
            .iter()
            .enumerate()
            .map(|(i, u)| {
                if u.flag {
                    PyArray1::from_slice(py, &f[i * d..(i + 1) * d])
                        .into_any()
                        .unbind()
                } else {
                    py.None()
                }
            })
            .collect();
        Ok(PyArray1::from_vec(py, v))
    }

    /// The top-down picture of env `i`, `[height, width, 3]` uint8.
    #[pyo3(signature = (i, width=600, height=630, title=""))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        width: u32,
        height: u32,
        title: &str,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if i >= self.venv.len() {
            return Err(PyIndexError::new_err(format!("env {i} out of range")));
        }
        let env = self.venv.env(i);
        let path = self.paths.as_ref().map(|p| p[i].as_slice());
        let buf = py.detach(|| crate::core::render(env, path, width, height, title))?;
        PyArray1::from_vec(py, buf).reshape([height as usize, width as usize, 3])
    }

    /// Seed of env `i`'s running episode.
    fn episode_seed(&self, i: usize) -> PyResult<u64> {
        if i >= self.venv.len() {
            return Err(PyIndexError::new_err(format!("env {i} out of range")));
        }
        Ok(self.venv.env(i).episode_seed())
    }
}
