//! A `reppo train` checkpoint as a policy callable from Python (mean action and value).

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyIOError, PyValueError};
use pyo3::prelude::*;
use reppo_nn::{ActorCritic, StepWorkspace};
use reppo_ppo::Method;
use reppo_sim::ObsMode;
use std::path::PathBuf;

/// A trained network loaded from a checkpoint (`reppo.Policy`).
#[pyclass(module = "reppo._reppo")]
pub struct Policy {
    model: ActorCritic<f32>,
    method: Method,
    obs_mode: ObsMode,
    net_json: String,
    sim_json: String,
    scenario: String,
}

#[pymethods]
impl Policy {
    /// Loads a `.safetensors` checkpoint written by `reppo train`.
    #[new]
    fn new(path: PathBuf) -> PyResult<Self> {
        let ck =
            reppo_ppo::checkpoint::load(&path).map_err(|e| PyIOError::new_err(e.to_string()))?;
        let obs_mode = ck.config.net_spec().obs_mode;
        Ok(Self {
            net_json: serde_json::to_string(ck.model.config()).expect("net config serialises"),
            sim_json: serde_json::to_string(&ck.config.sim).expect("sim config serialises"),
            scenario: ck.config.sim.scenario.name().to_string(),
            model: ck.model,
            method: ck.method,
            obs_mode,
        })
    }

    /// One step for a batch: `obs` `[n, obs_dim]` float32 and `hidden` `[n, hidden_size]`
    /// (zeros when None) give `(mean [n, action_dim], value [n], new hidden)`.
    #[pyo3(signature = (obs, hidden=None))]
    #[allow(clippy::type_complexity)]
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f32>,
        hidden: Option<PyReadonlyArray2<'py, f32>>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray2<f32>>,
    )> {
        let (od, hs, ad) = (
            self.model.obs_dim(),
            self.model.hidden_size(),
            self.model.action_dim(),
        );
        let n = obs.shape()[0];
        if obs.shape()[1] != od {
            return Err(PyValueError::new_err(format!(
                "obs must have shape (n, {od}), got {:?}",
                obs.shape()
            )));
        }
        let obs = obs.as_slice()?.to_vec();
        if ad == 0 || obs.len() != n * od {
            return Err(PyValueError::new_err(
                "obs must be a C-contiguous (n, obs_dim) array",
            ));
        }
        let mut h = match &hidden {
            None => vec![0.0f32; n * hs],
            Some(h) => {
                if h.shape() != [n, hs] {
                    return Err(PyValueError::new_err(format!(
                        "hidden must have shape ({n}, {hs}), got {:?}",
                        h.shape()
                    )));
                }
                h.as_slice()?.to_vec()
            }
        };
        let mut mean = vec![0.0f32; n * ad];
        let mut value = vec![0.0f32; n];
        py.detach(|| {
            let mut ws = StepWorkspace::default();
            if n > 0 {
                self.model
                    .step(&obs, &mut h, n, &mut mean, &mut value, &mut ws);
            }
        });
        Ok((
            PyArray1::from_vec(py, mean).reshape([n, ad])?,
            PyArray1::from_vec(py, value),
            PyArray1::from_vec(py, h).reshape([n, hs])?,
        ))
    }

    /// The method (`re-ppo`, `omi-ppo`, `drpar-ppo`, `ppo`).
    #[getter]
    fn method(&self) -> &'static str {
        self.method.name()
    }
    /// The observation mode the method was trained with (`relative` or `absolute`).
    #[getter]
    fn obs_mode(&self) -> &'static str {
        self.obs_mode.name()
    }
    /// Observation width.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.model.obs_dim()
    }
    /// Action width.
    #[getter]
    fn action_dim(&self) -> usize {
        self.model.action_dim()
    }
    /// GRU width (0 for the MLP body).
    #[getter]
    fn hidden_size(&self) -> usize {
        self.model.hidden_size()
    }
    /// The state-independent log standard deviation.
    #[getter]
    fn log_std<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, self.model.log_std())
    }
    /// The network config (JSON, as in the checkpoint's `net_config` metadata).
    #[getter]
    fn net_config_json(&self) -> &str {
        &self.net_json
    }
    /// The simulator config it was trained on (JSON).
    #[getter]
    fn sim_config_json(&self) -> &str {
        &self.sim_json
    }
    /// The scenario it was trained on.
    #[getter]
    fn scenario(&self) -> &str {
        &self.scenario
    }
}

/// Writes the ONNX model of the checkpoint at `path` to `out` (`reppo.export_onnx`).
#[pyfunction]
pub fn export_onnx(path: PathBuf, out: PathBuf) -> PyResult<()> {
    let ck = reppo_ppo::checkpoint::load(&path).map_err(|e| PyIOError::new_err(e.to_string()))?;
    reppo_export::export_onnx(&ck, &out).map_err(|e| PyIOError::new_err(e.to_string()))
}

/// Writes an untrained (freshly initialised) checkpoint of `method` for `scenario`,
/// network seeded with `seed`, in the exact format `reppo train` writes (tests);
/// `separate_critic` gives the critic its own copy of the method's body.
#[pyfunction]
#[pyo3(signature = (path, method="re-ppo", seed=0, scenario="b", separate_critic=false))]
pub fn write_init_checkpoint(
    path: PathBuf,
    method: &str,
    seed: u64,
    scenario: &str,
    separate_critic: bool,
) -> PyResult<()> {
    let method = Method::parse(method).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let sim = reppo_sim::SimConfig::for_scenario(crate::config::scenario(scenario)?);
    reppo_ppo::checkpoint::write_perturbed_init(&path, method, seed, sim, separate_critic)
        .map_err(|e| PyIOError::new_err(e.to_string()))
}
