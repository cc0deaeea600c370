//! Helpers for the finite-difference tests.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// `n` uniform draws in [-1, 1).
pub fn rand_vec(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..n).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect()
}

/// Central finite-difference gradient of `f` at `x`.
pub fn fd_grad(x: &[f64], f: impl Fn(&[f64]) -> f64) -> Vec<f64> {
    let eps = 1e-5;
    let mut x = x.to_vec();
    (0..x.len())
        .map(|i| {
            let orig = x[i];
            x[i] = orig + eps;
            let up = f(&x);
            x[i] = orig - eps;
            let down = f(&x);
            x[i] = orig;
            (up - down) / (2.0 * eps)
        })
        .collect()
}

/// Asserts `|a - b| <= tol * max(1, |a|, |b|)` element-wise (relative for large values).
pub fn assert_grad_close(analytic: &[f64], numeric: &[f64], tol: f64) {
    assert_eq!(analytic.len(), numeric.len());
    let mut nonzero = 0;
    for (i, (a, n)) in analytic.iter().zip(numeric).enumerate() {
        let scale = 1f64.max(a.abs()).max(n.abs());
        assert!(
            (a - n).abs() <= tol * scale,
            "element {i}: analytic {a} vs numeric {n}"
        );
        nonzero += usize::from(a.abs() > 1e-9);
    }
    // A check where everything is zero proves nothing.
    assert!(nonzero > 0 || analytic.is_empty(), "all gradients are zero");
}
