//! The grids of `reppo reproduce` and `reppo study` as steps for another scheduler
//! (`python -m reppo.sweep` runs each run as a Ray task). Thin: [`reppo_lab::Grid`] does
//! the work, so the runs, folders, markers and report are the CLI's.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use reppo_lab::options::grid_option_of;
use reppo_lab::{Grid, GridOptions, LabError, RunInfo};
use std::path::PathBuf;

fn grid(kind: &str, options_json: &str) -> PyResult<Grid> {
    let options: GridOptions = serde_json::from_str(options_json)
        .map_err(|e| PyValueError::new_err(format!("invalid grid options: {e}")))?;
    Grid::new(kind, &options).map_err(|e| {
        let name = grid_option_of(&e.field).unwrap_or(&e.field);
        PyValueError::new_err(format!("invalid `{name}` = {}: {}", e.value, e.reason))
    })
}

fn lab_error(e: LabError) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

/// `(name, relative cost)` of each run, in the CLI's order (most expensive first).
fn listed(runs: &[reppo_lab::RunSpec]) -> Vec<(String, u64)> {
    let mut v: Vec<(String, u64)> = runs
        .iter()
        .map(|r| (r.name.clone(), reppo_lab::grid::cost(r)))
        .collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    v
}

/// Pins the grid's settings in `out` and lists its main runs as `(name, cost)`.
#[pyfunction]
pub fn grid_prepare(kind: &str, options_json: &str, out: PathBuf) -> PyResult<Vec<(String, u64)>> {
    let g = grid(kind, options_json)?;
    g.pin(&out).map_err(lab_error)?;
    Ok(listed(&g.main_runs()))
}

/// Whether run `name` of the grid in `out` is done.
#[pyfunction]
pub fn grid_done(out: PathBuf, name: &str) -> bool {
    Grid::done(&out, name)
}

/// Trains and evaluates run `name` (resuming it if interrupted) with the GIL released.
#[pyfunction]
pub fn grid_run(
    py: Python<'_>,
    kind: &str,
    options_json: &str,
    out: PathBuf,
    name: &str,
    threads: usize,
) -> PyResult<()> {
    let g = grid(kind, options_json)?;
    py.detach(|| g.run(&out, name, threads)).map_err(lab_error)
}

/// Evaluates the oracle and reactive baselines.
#[pyfunction]
pub fn grid_baselines(
    py: Python<'_>,
    kind: &str,
    options_json: &str,
    out: PathBuf,
) -> PyResult<()> {
    let g = grid(kind, options_json)?;
    py.detach(|| g.baselines(&out)).map_err(lab_error)
}

/// The study's long-budget column: `(rungs, [(name, cost)])` (empty for reproduce).
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn grid_long_runs(
    kind: &str,
    options_json: &str,
    out: PathBuf,
) -> PyResult<(Vec<String>, Vec<(String, u64)>)> {
    let g = grid(kind, options_json)?;
    let (rungs, runs) = g.long_runs(&out).map_err(lab_error)?;
    Ok((rungs.iter().map(|s| s.to_string()).collect(), listed(&runs)))
}

/// Writes the report with the CLI's code (`command`, `cores`, `wall_seconds` go into its
/// header).
#[pyfunction]
pub fn grid_report(
    py: Python<'_>,
    kind: &str,
    options_json: &str,
    out: PathBuf,
    command: String,
    cores: usize,
    wall_seconds: f64,
) -> PyResult<()> {
    let g = grid(kind, options_json)?;
    let info = RunInfo {
        command,
        cores,
        wall_seconds,
    };
    py.detach(|| g.report(&out, &info)).map_err(lab_error)
}
