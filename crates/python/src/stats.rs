//! The study's statistics (`reppo_lab::rliable`, `reppo_lab::stats`) for Python: the
//! public `reppo.stats` wraps them (the bench scripts' reports use them), and the test
//! suite checks them against `rliable` itself.

use pyo3::prelude::*;

/// Interquartile mean (`scipy.stats.trim_mean(x, 0.25)`).
#[pyfunction]
pub fn stats_iqm(scores: Vec<f64>) -> f64 {
    reppo_lab::rliable::iqm(&scores)
}

/// `P(X > Y)` averaged over tasks; `x[t]`, `y[t]` are the runs of task `t`.
#[pyfunction]
pub fn stats_poi(x: Vec<Vec<f64>>, y: Vec<Vec<f64>>) -> f64 {
    reppo_lab::rliable::probability_of_improvement(&x, &y)
}

/// The fraction of `scores` above `tau`.
#[pyfunction]
pub fn stats_profile(scores: Vec<f64>, tau: f64) -> f64 {
    reppo_lab::rliable::performance_profile(&scores, tau)
}

/// The percentile interval of bootstrap statistics.
#[pyfunction]
pub fn stats_percentile_interval(stats: Vec<f64>, size: f64) -> (f64, f64) {
    reppo_lab::rliable::percentile_interval(stats, size)
}

/// The IQM of the runs of each task with its 95% stratified-bootstrap interval
/// `(point, lo, hi)`, as the study's reports give it (`seed` picks the resamples).
#[pyfunction]
pub fn stats_iqm_interval(runs: Vec<Vec<f64>>, seed: u64) -> (f64, f64, f64) {
    let i = reppo_lab::rliable::iqm_interval(&runs, seed);
    (i.point, i.lo, i.hi)
}

/// `P(X > Y)` with its 95% stratified-bootstrap interval `(point, lo, hi)`, as the
/// study's reports give it.
#[pyfunction]
pub fn stats_poi_interval(x: Vec<Vec<f64>>, y: Vec<Vec<f64>>, seed: u64) -> (f64, f64, f64) {
    let i = reppo_lab::rliable::poi_interval(&x, &y, seed);
    (i.point, i.lo, i.hi)
}

/// The two-level bootstrap of the reproduction report (`reppo_lab::stats::bootstrap`:
/// seeds, then episodes within each drawn seed; 4000 resamples): the mean over seeds of
/// the per-seed means of `per_seed` with its 95% interval `(mean, lo, hi)` (NaN when no
/// seed has a value).
#[pyfunction]
pub fn stats_bootstrap(per_seed: Vec<Vec<f64>>, seed: u64) -> (f64, f64, f64) {
    let e = reppo_lab::stats::bootstrap(&per_seed, seed);
    (e.mean, e.lo, e.hi)
}
