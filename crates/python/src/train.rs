//! The trainer for Python: a [`reppo_run::Run`] stepped one update at a time with the
//! GIL released (`reppo.train`, `reppo.Run`, `reppo.ray.Trainable` build on it), and the
//! training config resolved by the same rule as `reppo train`'s flags.

use crate::config::to_json;
use pyo3::exceptions::{PyFileExistsError, PyIOError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use reppo_ppo::TrainConfig;
use reppo_run::{option_of, Run, RunError, TrainOptions};
use reppo_sim::ConfigError;
use std::path::PathBuf;
use std::sync::Mutex;

/// A config error told in terms of the `reppo.train` keyword that set its field, or of
/// the `config` entry.
fn train_error(e: &ConfigError, config_label: &str) -> PyErr {
    keyword_error(e, config_label, option_of(&e.field))
}

/// A config error told in terms of keyword `keyword` when the caller gave it, else of
/// the config (regression: a config's `total_steps = 0` was blamed on `steps`).
fn keyword_error(e: &ConfigError, config_label: &str, keyword: Option<&str>) -> PyErr {
    match keyword {
        Some(kw) => PyValueError::new_err(format!(
            "invalid `{kw}` = {}: {} (config field `{}`)",
            e.value, e.reason, e.field
        )),
        None if e.field == "(toml)" => {
            PyValueError::new_err(format!("in {config_label}: {}", e.reason))
        }
        None => PyValueError::new_err(format!(
            "invalid config field `{}` = {}: {} (in {config_label})",
            e.field, e.value, e.reason
        )),
    }
}

/// A run-folder error as the matching Python exception.
fn run_error(e: RunError) -> PyErr {
    match e {
        RunError::Io { .. } => PyIOError::new_err(e.to_string()),
        RunError::Config { .. } | RunError::InitFrom { .. } => PyValueError::new_err(e.to_string()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

/// The training config of `reppo.train`: `config` (TOML text, or a dict of the TOML's
/// tables and keys) with the keyword options applied, exactly as `reppo train --config
/// F --scenario .. --steps ..` resolves them. Returns the run's full TOML and its
/// default folder name. `config_label` names the config in errors (e.g. its file).
#[pyfunction]
#[pyo3(signature = (config=None, scenario=None, method=None, rewards=None, steps=None, seed=None, eval_seed=None, threads=None, eval_episodes=None, config_label="`config`", scene=None, config_dir=None, recipe=None, worlds=None, precision=None, init_from=None))]
#[allow(clippy::too_many_arguments)]
pub fn resolve_train_config(
    config: Option<&Bound<'_, PyAny>>,
    scenario: Option<String>,
    method: Option<String>,
    rewards: Option<String>,
    steps: Option<u64>,
    seed: Option<u64>,
    eval_seed: Option<u64>,
    threads: Option<usize>,
    eval_episodes: Option<usize>,
    config_label: &str,
    scene: Option<PathBuf>,
    config_dir: Option<PathBuf>,
    recipe: Option<String>,
    worlds: Option<PathBuf>,
    precision: Option<String>,
    init_from: Option<PathBuf>,
) -> PyResult<(String, String)> {
    let base = match config {
        None => None,
        Some(c) if c.is_none() => None,
        Some(c) => {
            let text = if let Ok(t) = c.extract::<String>() {
                t
            } else if let Ok(d) = c.cast::<PyDict>() {
                let json = to_json("config", d.as_any())?;
                let bad = |e: &dyn std::fmt::Display| {
                    PyValueError::new_err(format!("{config_label} is not a TOML document: {e}"))
                };
                let value = toml::Value::try_from(json).map_err(|e| bad(&e))?;
                toml::to_string(&value).map_err(|e| bad(&e))?
            } else {
                return Err(PyTypeError::new_err(
                    "`config` takes a dict of the config's sections, TOML text or a path",
                ));
            };
            // A relative `sim.scene.file` is read from the config file's folder.
            let cfg = reppo_run::world::parse_train_config(&text, config_dir.as_deref())
                .map_err(|e| train_error(&e, config_label))?;
            Some(cfg)
        }
    };
    let options = TrainOptions {
        scenario,
        scene,
        method,
        rewards,
        recipe,
        steps,
        seed,
        eval_seed,
        threads,
        eval_episodes,
        worlds,
        precision,
        init_from: init_from.map(|p| p.to_string_lossy().into_owned()),
    };
    let cfg = options
        .resolve(base)
        .map_err(|e| keyword_error(&e, config_label, options.given_option(&e.field)))?;
    // How a recipe given with a method was resolved, said as `reppo train --print-config`
    // says it: a comment line above the config.
    let text = match options.recipe_note() {
        Some(note) => format!("# {note}\n{}", cfg.to_toml()),
        None => cfg.to_toml(),
    };
    Ok((text, reppo_run::run_name(&cfg)))
}

/// A training config's TOML (as [`resolve_train_config`] returns it) as JSON, validated.
#[pyfunction]
pub fn train_config_json(config_toml: &str) -> PyResult<String> {
    let cfg = TrainConfig::from_toml(config_toml).map_err(|e| train_error(&e, "the config"))?;
    Ok(serde_json::to_string(&cfg).expect("config serialises"))
}

/// What a run folder's `config.toml` holds, as JSON: `{"config": ..., "planned_steps": N}`.
#[pyfunction]
pub fn run_summary(path: PathBuf) -> PyResult<String> {
    let file = path.join(reppo_run::CONFIG_FILE);
    let text = std::fs::read_to_string(&file).map_err(|e| {
        PyIOError::new_err(format!(
            "{} is not a run folder: cannot read {}: {e}",
            path.display(),
            file.display()
        ))
    })?;
    let cfg =
        TrainConfig::from_toml(&text).map_err(|e| train_error(&e, &file.display().to_string()))?;
    // Serialised directly, not through `serde_json::Value`, so f32 fields keep their
    // shortest form (0.3, not 0.30000001192092896), as `train_config_json` writes them.
    Ok(format!(
        "{{\"config\":{},\"planned_steps\":{}}}",
        serde_json::to_string(&cfg).expect("config serialises"),
        cfg.planned_steps()
    ))
}

/// A run folder being trained (the native half of `reppo.Run`). Each update runs with
/// the GIL released; the folder stays locked until [`Trainer::close`] or the object is
/// dropped.
#[pyclass(module = "reppo._reppo")]
pub struct Trainer {
    run: Mutex<Option<Run>>,
    path: PathBuf,
}

impl Trainer {
    fn holding(run: Run, path: PathBuf) -> Self {
        Self {
            run: Mutex::new(Some(run)),
            path,
        }
    }

    fn with_run<T>(&self, f: impl FnOnce(&mut Run) -> PyResult<T>) -> PyResult<T> {
        let mut guard = self
            .run
            .lock()
            .map_err(|_| PyRuntimeError::new_err("the trainer's lock is poisoned"))?;
        let run = guard
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("the trainer is closed"))?;
        f(run)
    }
}

#[pymethods]
impl Trainer {
    /// Starts a new run with `config_toml` (from [`resolve_train_config`]) in `out`.
    #[staticmethod]
    fn create(py: Python<'_>, config_toml: &str, out: PathBuf) -> PyResult<Self> {
        let cfg = TrainConfig::from_toml(config_toml).map_err(|e| train_error(&e, "the config"))?;
        let run = py.detach(|| Run::create(cfg, &out)).map_err(|e| match e {
            RunError::Exists { .. } => PyFileExistsError::new_err(format!(
                "{e}: continue it with reppo.Run.resume({:?}) or choose another `out`",
                out.display().to_string()
            )),
            RunError::NotEmpty { .. } => {
                PyFileExistsError::new_err(format!("{e}; choose another `out`"))
            }
            e => run_error(e),
        })?;
        Ok(Self::holding(run, out))
    }

    /// Continues the run in `src` in the new folder `out` under `config_toml`, which may
    /// change only the PPO settings a fork may (`reppo_run::FORKABLE`; PBT's exploit).
    #[staticmethod]
    fn fork(py: Python<'_>, src: PathBuf, config_toml: &str, out: PathBuf) -> PyResult<Self> {
        let cfg = TrainConfig::from_toml(config_toml).map_err(|e| train_error(&e, "the config"))?;
        let run = py
            .detach(|| Run::fork(&src, cfg, &out))
            .map_err(|e| match e {
                RunError::Mismatch { .. } => PyValueError::new_err(e.to_string()),
                e => run_error(e),
            })?;
        Ok(Self::holding(run, out))
    }

    /// Continues the run in `path` from its latest checkpoint (threads change no result).
    #[staticmethod]
    #[pyo3(signature = (path, threads=None))]
    fn resume(py: Python<'_>, path: PathBuf, threads: Option<usize>) -> PyResult<Self> {
        let run = py
            .detach(|| Run::resume_with_threads(&path, threads))
            .map_err(run_error)?;
        Ok(Self::holding(run, path))
    }

    /// Runs up to `updates` updates (fewer if the run ends) with the GIL released;
    /// returns one dict per update: the `metrics.csv` columns plus `recent_success` and
    /// `recent_return` (over the last 100 training episodes) and `episodes` (how many
    /// finished in the update).
    #[pyo3(signature = (updates=1))]
    fn step<'py>(&self, py: Python<'py>, updates: usize) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let progress = self.with_run(|run| {
            py.detach(|| {
                let mut out = Vec::new();
                while out.len() < updates && !run.finished() {
                    out.push(run.step()?);
                }
                Ok::<_, RunError>(out)
            })
            .map_err(run_error)
        })?;
        progress
            .into_iter()
            .map(|p| {
                let d = PyDict::new(py);
                for (name, v) in p.metrics.columns() {
                    match v {
                        reppo_ppo::MetricValue::Count(c) => d.set_item(name, c)?,
                        other => d.set_item(name, other.as_f64())?,
                    }
                }
                d.set_item("recent_success", p.recent_success)?;
                d.set_item("recent_return", p.recent_return)?;
                d.set_item("episodes", p.episodes.len())?;
                Ok(d)
            })
            .collect()
    }

    /// Writes `checkpoints/latest.safetensors` now.
    fn save_checkpoint(&self, py: Python<'_>) -> PyResult<()> {
        self.with_run(|run| py.detach(move || run.save_checkpoint()).map_err(run_error))
    }

    /// The end of a finished run (curves, `eval.json`, `report.md`, as `reppo train`);
    /// returns the evaluation as JSON (None when `eval_episodes = 0`).
    fn finish(&self, py: Python<'_>) -> PyResult<Option<String>> {
        self.with_run(|run| {
            if !run.finished() {
                return Err(PyRuntimeError::new_err(format!(
                    "the run is at step {} of {}: finish() needs every update done",
                    run.global_step(),
                    run.config().planned_steps()
                )));
            }
            let eval = py.detach(|| run.finish()).map_err(run_error)?;
            Ok(eval.map(|r| serde_json::to_string(&r).expect("report serialises")))
        })
    }

    /// Releases the folder (its lock); the trainer cannot be used afterwards.
    fn close(&self) -> PyResult<()> {
        let mut guard = self
            .run
            .lock()
            .map_err(|_| PyRuntimeError::new_err("the trainer's lock is poisoned"))?;
        guard.take();
        Ok(())
    }

    /// Env steps so far.
    #[getter]
    fn global_step(&self) -> PyResult<u64> {
        self.with_run(|run| Ok(run.global_step()))
    }

    /// Whether every update is done.
    #[getter]
    fn finished(&self) -> PyResult<bool> {
        self.with_run(|run| Ok(run.finished()))
    }

    /// Updates of the whole run.
    #[getter]
    fn total_updates(&self) -> PyResult<u64> {
        self.with_run(|run| Ok(run.config().total_updates()))
    }

    /// Env steps of the whole run.
    #[getter]
    fn planned_steps(&self) -> PyResult<u64> {
        self.with_run(|run| Ok(run.config().planned_steps()))
    }

    /// Threads the learner uses.
    #[getter]
    fn threads(&self) -> PyResult<usize> {
        self.with_run(|run| Ok(run.learner().threads()))
    }

    /// The run folder.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }
}

/// Flies `episodes` held-out episodes with the checkpoint at `path` on its own world
/// (or `scenario`, or the scene file `scene`); returns the `eval.json` report as JSON.
#[pyfunction]
#[pyo3(signature = (path, episodes=100, seed=1, stochastic=false, scenario=None, scene=None))]
pub fn evaluate_checkpoint(
    py: Python<'_>,
    path: PathBuf,
    episodes: usize,
    seed: u64,
    stochastic: bool,
    scenario: Option<&str>,
    scene: Option<PathBuf>,
) -> PyResult<String> {
    if !(1..=100_000).contains(&episodes) {
        return Err(PyValueError::new_err(format!(
            "invalid `episodes` = {episodes}: must be in 1..=100000"
        )));
    }
    let ck = reppo_ppo::checkpoint::load(&path).map_err(|e| PyIOError::new_err(e.to_string()))?;
    // The world by the rule of every front end (`reppo_run::world`), as `reppo eval`: the
    // scenario parsed once, and checked against the scene before its file is read.
    let err = |e: ConfigError| crate::config::config_error(&e);
    let kind = reppo_run::world::requested_scenario(scenario, scene.is_some())
        .map_err(|e| crate::config::scenario_error(&e))?;
    let scene = scene
        .as_deref()
        .map(reppo_sim::Scene::load)
        .transpose()
        .map_err(err)?;
    let sim = reppo_run::resolve_world_kind(Some(ck.config.sim.clone()), kind, scene);
    sim.check_feasible()
        .map_err(|e| crate::config::config_error(&e))?;
    let report = py.detach(|| {
        reppo_ppo::evaluate(
            &ck.model,
            ck.method.name(),
            ck.config.net_spec().obs_mode,
            &sim,
            episodes,
            seed,
            stochastic,
        )
    });
    Ok(serde_json::to_string(&report).expect("report serialises"))
}
