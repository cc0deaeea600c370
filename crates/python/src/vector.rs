//! N environments stepped natively (the engine of `reppo.UavVectorEnv`).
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

use crate::core::{check_nan, EnvCore, InfoVals, NanAction};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use reppo_sim::spin_pool::SpinPool;
use std::sync::Mutex;

/// The keys of `info`, in the order `UavEnv` writes them.
const INFO_KEYS: [&str; 7] = [
    "outcome",
    "is_success",
    "reward_avoidance",
    "reward_step",
    "reward_navigation",
    "episode_seed",
    "steps",
];

#[derive(Clone, Copy, Debug, Default)]
struct Out {
    reward: f32,
    terminated: bool,
    truncated: bool,
    flag: bool,
    info: InfoVals,
    fin: InfoVals,
}

/// One thread's share of a step: env cores, pending-reset flags, actions, observation
/// rows, final-observation rows, per-env outputs.
type ChunkRows<'a> = (
    (
        (
            ((&'a mut [EnvCore], &'a mut [bool]), &'a [f32]),
            &'a mut [f32],
        ),
        &'a mut [f32],
    ),
    &'a mut [Out],
);

fn step_env(
    core: &mut EnvCore,
    pending: &mut bool,
    a: &[f32],
    obs: &mut [f32],
    fobs: &mut [f32],
    out: &mut Out,
    same_step: bool,
) {
    if *pending {
        // NEXT_STEP: this call resets; the action is ignored.
        *pending = false;
        let info = core.start(None);
        core.observe(obs);
        *out = Out {
            flag: true,
            info,
            ..Out::default()
        };
        return;
    }
    let (s, info) = core.step([a[0], a[1]]);
    let done = s.terminated || s.truncated;
    *out = Out {
        reward: s.reward,
        terminated: s.terminated,
        truncated: s.truncated,
        flag: false,
        info,
        fin: InfoVals::default(),
    };
    if done {
        if same_step {
            core.observe(fobs);
            out.fin = info;
            out.info = core.start(None);
            out.flag = true;
        } else {
            *pending = true;
        }
    }
    core.observe(obs);
}

/// N environments with NumPy output buffers (see the module docs).
#[pyclass(module = "reppo._reppo")]
pub struct VecCore {
    cores: Vec<EnvCore>,
    pending: Vec<bool>,
    outs: Vec<Out>,
    same_step: bool,
    nan: NanAction,
    obs_dim: usize,
    pool: Option<SpinPool>,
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
    /// same_step, record_path)`.
    #[new]
    #[pyo3(signature = (scenario, num_envs, overrides=None, obs_mode="relative", nan_action="zero", threads=1, same_step=false, record_path=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: &str,
        num_envs: usize,
        overrides: Option<&Bound<'_, PyDict>>,
        obs_mode: &str,
        nan_action: &str,
        threads: usize,
        same_step: bool,
        record_path: bool,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be >= 1"));
        }
        if threads == 0 || threads > 1024 {
            return Err(PyValueError::new_err("threads must be in 1..=1024"));
        }
        let cfg = crate::config::resolve(scenario, overrides)?;
        let mode = crate::core::obs_mode(obs_mode)?;
        let nan = NanAction::parse(nan_action)?;
        let n = num_envs;
        let d = cfg.obs_dim();
        // The caller steps one chunk and `threads - 1` spinning workers the others
        // (see reppo_sim::spin_pool: rayon's hand-off costs more than a step here).
        let pool = (threads > 1).then(|| SpinPool::new(threads - 1, "reppo-py"));
        Ok(Self {
            cores: vec![EnvCore::new(&cfg, mode, record_path); n],
            pending: vec![false; n],
            outs: vec![Out::default(); n],
            same_step,
            nan,
            obs_dim: d,
            pool,
            obs: PyArray2::zeros(py, [n, d], false).unbind(),
            final_obs: PyArray2::zeros(py, [n, d], false).unbind(),
            reward: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::zeros(py, n, false).unbind(),
            truncated: PyArray1::zeros(py, n, false).unbind(),
            flag: PyArray1::zeros(py, n, false).unbind(),
            names: ["running", "success", "collision", "timeout"]
                .iter()
                .map(|s| PyString::intern(py, s).unbind())
                .collect(),
            keys: INFO_KEYS
                .iter()
                .flat_map(|k| [k.to_string(), format!("_{k}")])
                .map(|k| PyString::intern(py, &k).unbind())
                .collect(),
        })
    }

    /// Number of envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.cores.len()
    }
    /// Numbers per observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Threads used for stepping.
    #[getter]
    fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, SpinPool::threads)
    }
    /// Whether each env's seed stream is set.
    fn seeded(&self) -> Vec<bool> {
        self.cores.iter().map(|c| c.seeded()).collect()
    }

    /// Resets every env: env `i` is reseeded from `seeds[i]` when that is not None
    /// (every env must have been seeded once), then starts its stream's next episode.
    /// Writes `obs`; `infos()` then gives the reset infos.
    fn reset(&mut self, py: Python<'_>, seeds: Vec<Option<u64>>) -> PyResult<()> {
        let n = self.cores.len();
        if seeds.len() != n {
            return Err(PyValueError::new_err(format!(
                "reset needs {n} seeds, got {}",
                seeds.len()
            )));
        }
        for (c, s) in self.cores.iter_mut().zip(&seeds) {
            match s {
                Some(s) => c.reseed(*s),
                None if !c.seeded() => {
                    return Err(PyValueError::new_err(
                        "every env needs a seed at its first reset",
                    ))
                }
                None => {}
            }
        }
        let d = self.obs_dim;
        let mut obs = rw!(py, self.obs);
        let obs = obs.as_slice_mut()?;
        for (i, c) in self.cores.iter_mut().enumerate() {
            let info = c.start(None);
            c.observe(&mut obs[i * d..(i + 1) * d]);
            self.outs[i] = Out {
                info,
                ..Out::default()
            };
        }
        self.pending.iter_mut().for_each(|p| *p = false);
        for a in [&self.terminated, &self.truncated, &self.flag] {
            a.bind(py).readwrite().as_slice_mut()?.fill(false);
        }
        rw!(py, self.reward).as_slice_mut()?.fill(0.0);
        Ok(())
    }

    /// Steps every env with `actions` (`[n, 2]` float32, C-contiguous), GIL released.
    /// Returns whether any episode ended under SAME_STEP (then `final_obs_objects` and
    /// `infos(final_info=True)` describe them).
    fn step(&mut self, py: Python<'_>, actions: PyReadonlyArray2<'_, f32>) -> PyResult<bool> {
        let n = self.cores.len();
        let d = self.obs_dim;
        if actions.shape() != [n, 2] {
            return Err(PyValueError::new_err(format!(
                "actions must have shape ({n}, 2), got {:?}",
                actions.shape()
            )));
        }
        let acts = actions.as_slice()?;
        check_nan(acts, self.nan)?;
        let mut obs_g = rw!(py, self.obs);
        let mut fobs_g = rw!(py, self.final_obs);
        let obs = obs_g.as_slice_mut()?;
        let fobs = fobs_g.as_slice_mut()?;
        let same = self.same_step;
        let cores = &mut self.cores;
        let pending = &mut self.pending;
        let outs = &mut self.outs;
        let pool = &self.pool;
        py.detach(|| {
            // One chunk per thread (the whole batch without a pool); each env touches only
            // its own rows, so the split does not change results.
            let chunk = n
                .div_ceil(pool.as_ref().map_or(1, SpinPool::threads))
                .max(1);
            let parts: Vec<Mutex<Option<ChunkRows<'_>>>> = cores
                .chunks_mut(chunk)
                .zip(pending.chunks_mut(chunk))
                .zip(acts.chunks(2 * chunk))
                .zip(obs.chunks_mut(chunk * d))
                .zip(fobs.chunks_mut(chunk * d))
                .zip(outs.chunks_mut(chunk))
                .map(|w| Mutex::new(Some(w)))
                .collect();
            let run = |k: usize| {
                let Some((((((c, p), a), o), f), u)) =
                    parts.get(k).and_then(|m| m.lock().ok()?.take())
                else {
                    return;
                };
                for i in 0..c.len() {
                    step_env(
                        &mut c[i],
                        &mut p[i],
                        &a[2 * i..2 * i + 2],
                        &mut o[i * d..(i + 1) * d],
                        &mut f[i * d..(i + 1) * d],
                        &mut u[i],
                        same,
                    );
                }
            };
            match pool {
                None => run(0),
                Some(pool) => pool.run(&run),
            }
        });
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
        for (i, u) in self.outs.iter().enumerate() {
            rew[i] = u.reward as f64;
            term[i] = u.terminated;
            trunc[i] = u.truncated;
            flag[i] = u.flag;
            any_final |= same && u.flag;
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
        for k in 0..3 {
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
        put(5, PyArray1::from_slice(py, &seeds).into_any())?;
        let steps: Vec<i64> = vals
            .iter()
            .map(|v| v.map_or(0, |v| v.steps as i64))
            .collect();
        put(6, PyArray1::from_slice(py, &steps).into_any())?;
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
        let c = self
            .cores
            .get(i)
            .ok_or_else(|| PyIndexError::new_err(format!("env {i} out of range")))?;
        let buf = py.detach(|| c.render(width, height, title))?;
        PyArray1::from_vec(py, buf).reshape([height as usize, width as usize, 3])
    }

    /// Seed of env `i`'s running episode.
    fn episode_seed(&self, i: usize) -> PyResult<u64> {
        self.cores
            .get(i)
            .map(|c| c.env.episode_seed())
            .ok_or_else(|| PyIndexError::new_err(format!("env {i} out of range")))
    }
}
