//! The statistics of "Deep RL at the Edge of the Statistical Precipice" (Agarwal et al.,
//! NeurIPS 2021), as its library `rliable` computes them, for one score per run.
//!
//! * [`iqm`]: the interquartile mean, `scipy.stats.trim_mean(scores, 0.25)`: the mean of
//!   the middle 50% of runs (robust to outlier runs, more efficient than the median).
//! * [`stratified_bootstrap`]: percentile confidence intervals from resampling runs with
//!   replacement within each task (rliable's `StratifiedBootstrap`; here a task is a
//!   rung of the ladder, and most figures use one task at a time).
//! * [`probability_of_improvement`]: `P(X > Y)`, the probability that a random run of X
//!   scores above a random run of Y (ties count half: the Mann-Whitney U statistic over
//!   `m n`), averaged over tasks; its interval resamples X's and Y's runs independently.
//! * [`performance_profile`]: the fraction of runs whose score exceeds `tau`.
//!
//! `crates/python/tests/test_rliable.py` checks every number against `rliable` itself on
//! a fixed input (the intervals with rliable's own resampling indices).

use rand::{Rng, SeedableRng};

/// Interquartile mean: sort, cut `floor(0.25 n)` values at each end, average the rest
/// (scipy's `trim_mean(x, 0.25)`).
pub fn iqm(scores: &[f64]) -> f64 {
    if scores.is_empty() {
        return f64::NAN;
    }
    let mut v = scores.to_vec();
    v.sort_by(f64::total_cmp);
    let cut = (0.25 * v.len() as f64) as usize;
    let mid = &v[cut..v.len() - cut];
    mid.iter().sum::<f64>() / mid.len() as f64
}

/// The mean.
pub fn mean(scores: &[f64]) -> f64 {
    scores.iter().sum::<f64>() / scores.len() as f64
}

/// `P(X > Y)` on one task: pairs where x beats y, ties counting half, over all pairs
/// (0.5 when the two samples are identical, as rliable).
pub fn poi_task(x: &[f64], y: &[f64]) -> f64 {
    if x == y {
        return 0.5;
    }
    let mut u = 0.0;
    for a in x {
        for b in y {
            u += if a > b {
                1.0
            } else if a == b {
                0.5
            } else {
                0.0
            };
        }
    }
    u / (x.len() * y.len()) as f64
}

/// `P(X > Y)` averaged over tasks (`x[t]`, `y[t]`: the runs of task `t`).
pub fn probability_of_improvement(x: &[Vec<f64>], y: &[Vec<f64>]) -> f64 {
    mean(
        &x.iter()
            .zip(y)
            .map(|(a, b)| poi_task(a, b))
            .collect::<Vec<_>>(),
    )
}

/// The fraction of `scores` strictly above `tau` (rliable's score distribution).
pub fn performance_profile(scores: &[f64], tau: f64) -> f64 {
    scores.iter().filter(|s| **s > tau).count() as f64 / scores.len().max(1) as f64
}

/// The `q`-quantile of `sorted` with linear interpolation between order statistics
/// (numpy's default `percentile`, which rliable's intervals use).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let pos = q * (n - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// A point estimate with its confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Interval {
    /// The statistic on the data.
    pub point: f64,
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// The percentile interval of size `size` (e.g. 0.95) of bootstrap statistics.
pub fn percentile_interval(mut stats: Vec<f64>, size: f64) -> (f64, f64) {
    stats.sort_by(f64::total_cmp);
    let alpha = (1.0 - size) / 2.0;
    (quantile(&stats, alpha), quantile(&stats, 1.0 - alpha))
}

/// Bootstrap resamples of the study's intervals.
pub const REPS: usize = 10_000;

/// `stat` over runs resampled with replacement within each task (`data[t]`: runs of
/// task `t`), `reps` times from `seed`; its 95% percentile interval.
pub fn stratified_bootstrap(
    data: &[Vec<f64>],
    stat: impl Fn(&[Vec<f64>]) -> f64,
    reps: usize,
    seed: u64,
) -> Interval {
    let point = stat(data);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let mut resampled: Vec<Vec<f64>> = data.iter().map(|t| vec![0.0; t.len()]).collect();
    let stats = (0..reps)
        .map(|_| {
            for (t, out) in data.iter().zip(resampled.iter_mut()) {
                for o in out.iter_mut() {
                    *o = t[rng.random_range(0..t.len())];
                }
            }
            stat(&resampled)
        })
        .collect();
    let (lo, hi) = percentile_interval(stats, 0.95);
    Interval { point, lo, hi }
}

/// The IQM of all runs of all tasks (rliable's `aggregate_iqm` over a `[runs, tasks]`
/// matrix) with its stratified-bootstrap interval.
pub fn iqm_interval(data: &[Vec<f64>], seed: u64) -> Interval {
    stratified_bootstrap(
        data,
        |d| iqm(&d.iter().flatten().copied().collect::<Vec<_>>()),
        REPS,
        seed,
    )
}

/// `P(X > Y)` with its interval: X's and Y's runs resampled independently within each
/// task (rliable's `StratifiedIndependentBootstrap`).
pub fn poi_interval(x: &[Vec<f64>], y: &[Vec<f64>], seed: u64) -> Interval {
    let k = x.len();
    let joint: Vec<Vec<f64>> = x.iter().chain(y).cloned().collect();
    stratified_bootstrap(
        &joint,
        |d| probability_of_improvement(&d[..k], &d[k..]),
        REPS,
        seed,
    )
}

/// The performance profile at each `tau` (pooled over tasks as their mean), each with
/// its stratified-bootstrap interval.
pub fn profile_intervals(data: &[Vec<f64>], taus: &[f64], seed: u64) -> Vec<Interval> {
    taus.iter()
        .enumerate()
        .map(|(i, &tau)| {
            stratified_bootstrap(
                data,
                |d| {
                    mean(
                        &d.iter()
                            .map(|t| performance_profile(t, tau))
                            .collect::<Vec<_>>(),
                    )
                },
                REPS / 4,
                seed + i as u64,
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iqm_trims_a_quarter_at_each_end() {
        assert_eq!(iqm(&[1.0, 2.0, 3.0, 4.0]), 2.5);
        // 10 runs: cut 2 at each end.
        let v: Vec<f64> = (0..10).map(|i| i as f64).collect();
        assert_eq!(iqm(&v), (2.0 + 3.0 + 4.0 + 5.0 + 6.0 + 7.0) / 6.0);
        assert_eq!(iqm(&[0.0, 0.0, 0.0, 100.0]), 0.0);
    }

    #[test]
    fn poi_is_the_mann_whitney_fraction() {
        assert_eq!(poi_task(&[1.0, 2.0], &[0.0, 3.0]), 0.5);
        assert_eq!(poi_task(&[1.0, 1.0], &[1.0, 0.0]), 0.75);
        assert_eq!(poi_task(&[0.3], &[0.3]), 0.5);
        assert_eq!(
            probability_of_improvement(&[vec![1.0], vec![0.0]], &[vec![0.0], vec![1.0]]),
            0.5
        );
    }

    #[test]
    fn intervals_contain_the_point_and_a_constant_has_none() {
        let data = vec![vec![0.1, 0.5, 0.9, 0.4, 0.6, 0.7, 0.2]];
        let i = iqm_interval(&data, 3);
        assert!(i.lo <= i.point && i.point <= i.hi && i.hi - i.lo > 0.05);
        let c = iqm_interval(&[vec![0.5; 6]], 3);
        assert_eq!((c.lo, c.point, c.hi), (0.5, 0.5, 0.5));
        assert_eq!(quantile(&[0.0, 1.0, 2.0, 3.0], 0.5), 1.5);
    }
}
