//! Honest statistics over seeds: a two-level bootstrap (seeds, then episodes within
//! each drawn seed), so a 95% interval reflects both run-to-run and episode-to-episode
//! variation even with the paper's three seeds.

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// A mean with its 95% bootstrap confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Mean over seeds of the per-seed mean.
    pub mean: f64,
    /// 2.5th percentile of the bootstrap distribution.
    pub lo: f64,
    /// 97.5th percentile.
    pub hi: f64,
    /// Number of seeds.
    pub seeds: usize,
}

impl Estimate {
    /// Whether this interval lies wholly above `other`'s.
    pub fn clearly_above(&self, other: &Estimate) -> bool {
        self.lo > other.hi
    }
}

/// Bootstrap resamples.
pub const RESAMPLES: usize = 4000;

/// Two-level bootstrap of the mean over seeds of per-seed means: `per_seed[s]` holds the
/// per-episode values of seed `s` (e.g. 1.0 for a success, 0.0 otherwise).
pub fn bootstrap(per_seed: &[Vec<f64>], seed: u64) -> Estimate {
    let seeds: Vec<&Vec<f64>> = per_seed.iter().filter(|v| !v.is_empty()).collect();
    let k = seeds.len();
    if k == 0 {
        return Estimate {
            mean: f64::NAN,
            lo: f64::NAN,
            hi: f64::NAN,
            seeds: 0,
        };
    }
    let mean_of = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mean = seeds.iter().map(|v| mean_of(v)).sum::<f64>() / k as f64;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let mut stats = Vec::with_capacity(RESAMPLES);
    for _ in 0..RESAMPLES {
        let mut total = 0.0;
        for _ in 0..k {
            let v = seeds[rng.random_range(0..k)];
            let mut s = 0.0;
            for _ in 0..v.len() {
                s += v[rng.random_range(0..v.len())];
            }
            total += s / v.len() as f64;
        }
        stats.push(total / k as f64);
    }
    stats.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    let q = |p: f64| stats[((p * (RESAMPLES - 1) as f64).round() as usize).min(RESAMPLES - 1)];
    Estimate {
        mean,
        lo: q(0.025),
        hi: q(0.975),
        seeds: k,
    }
}

/// Mean and (population) standard deviation.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (
        m,
        (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n).sqrt(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_contains_the_mean_and_shrinks_with_data() {
        let few = vec![vec![1.0, 0.0, 1.0, 1.0], vec![0.0, 1.0, 0.0, 1.0]];
        let e = bootstrap(&few, 1);
        assert!((e.mean - 0.625).abs() < 1e-12);
        assert!(e.lo <= e.mean && e.mean <= e.hi);
        let many: Vec<Vec<f64>> = (0..3)
            .map(|s| (0..400).map(|i| ((i + s) % 4 != 0) as u8 as f64).collect())
            .collect();
        let m = bootstrap(&many, 1);
        assert!((m.mean - 0.75).abs() < 0.01);
        assert!(m.hi - m.lo < 0.1 && e.hi - e.lo > 0.2, "{m:?} {e:?}");
        assert_eq!(bootstrap(&few, 1), bootstrap(&few, 1), "seeded");
    }

    #[test]
    fn constant_data_gives_a_point_interval() {
        let e = bootstrap(&[vec![1.0; 10], vec![1.0; 10]], 3);
        assert_eq!((e.lo, e.mean, e.hi), (1.0, 1.0, 1.0));
        assert!(bootstrap(&[], 1).mean.is_nan());
    }
}
