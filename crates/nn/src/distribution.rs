//! The diagonal Gaussian policy head: log-probability, entropy, their gradients, sampling.

use crate::init::standard_normal;
use crate::real::Real;
use rand::Rng;

/// `0.5 * ln(2 pi)`.
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// Helpers for a Gaussian with independent dimensions, mean `mean` and std `exp(log_std)`.
///
/// All slices have the action dimension as length.
#[derive(Clone, Copy, Debug, Default)]
pub struct DiagGaussian;

impl DiagGaussian {
    /// `log p(action)` summed over dimensions.
    pub fn log_prob<T: Real>(mean: &[T], log_std: &[T], action: &[T]) -> T {
        let c = T::from_f64(HALF_LN_2PI);
        let half = T::from_f64(0.5);
        let mut s = T::ZERO;
        for ((m, l), a) in mean.iter().zip(log_std).zip(action) {
            let u = (*a - *m) / l.exp();
            s += -half * u * u - *l - c;
        }
        s
    }

    /// Accumulates `scale * d log_prob / d mean` into `d_mean` and `scale * d log_prob /
    /// d log_std` into `d_log_std`, and returns `log_prob`.
    ///
    /// `d/d mean = (a - mean) / sigma^2`, `d/d log_std = ((a - mean) / sigma)^2 - 1`.
    pub fn log_prob_grad<T: Real>(
        mean: &[T],
        log_std: &[T],
        action: &[T],
        scale: T,
        d_mean: &mut [T],
        d_log_std: &mut [T],
    ) -> T {
        let c = T::from_f64(HALF_LN_2PI);
        let half = T::from_f64(0.5);
        let mut s = T::ZERO;
        for i in 0..mean.len() {
            let inv_sigma = (-log_std[i]).exp();
            let u = (action[i] - mean[i]) * inv_sigma;
            s += -half * u * u - log_std[i] - c;
            d_mean[i] += scale * u * inv_sigma;
            d_log_std[i] += scale * (u * u - T::ONE);
        }
        s
    }

    /// Entropy summed over dimensions: `sum(0.5 + 0.5 ln(2 pi) + log_std)`.
    pub fn entropy<T: Real>(log_std: &[T]) -> T {
        let c = T::from_f64(0.5 + HALF_LN_2PI);
        log_std.iter().fold(T::ZERO, |s, l| s + c + *l)
    }

    /// Accumulates `scale * d entropy / d log_std` (which is `scale` per dimension).
    pub fn entropy_grad<T: Real>(log_std: &[T], scale: T, d_log_std: &mut [T]) {
        d_log_std[..log_std.len()]
            .iter_mut()
            .for_each(|d| *d += scale);
    }

    /// Writes `mean + exp(log_std) * eps`, `eps` standard normal, into `out`.
    pub fn sample<T: Real, R: Rng + ?Sized>(mean: &[T], log_std: &[T], rng: &mut R, out: &mut [T]) {
        for i in 0..mean.len() {
            out[i] = mean[i] + log_std[i].exp() * T::from_f64(standard_normal(rng));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gradcheck::{assert_grad_close, fd_grad, rand_vec};
    use rand::SeedableRng;

    #[test]
    fn gaussian_gradients_match_finite_differences() {
        let a = 3;
        let x = rand_vec(2 * a, 31); // mean then log_std
        let act = rand_vec(a, 32);
        let f = |x: &[f64]| DiagGaussian::log_prob(&x[..a], &x[a..], &act);
        let mut g = vec![0.0; 2 * a];
        let (dm, dl) = g.split_at_mut(a);
        let lp = DiagGaussian::log_prob_grad(&x[..a], &x[a..], &act, 1.0, dm, dl);
        assert!((lp - f(&x)).abs() < 1e-14);
        assert_grad_close(&g, &fd_grad(&x, f), 1e-7);
        let mut de = vec![0.0; a];
        DiagGaussian::entropy_grad(&x[a..], 1.0, &mut de);
        assert_grad_close(&de, &fd_grad(&x[a..], DiagGaussian::entropy), 1e-7);
    }

    #[test]
    fn gaussian_matches_closed_form() {
        // One dimension, mean 1, sigma e^0.5, at a = 2.
        let lp = DiagGaussian::log_prob(&[1.0f64], &[0.5], &[2.0]);
        let s = 0.5f64.exp();
        let want = -0.5 * (1.0 / s).powi(2) - s.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln();
        assert!((lp - want).abs() < 1e-14);
        let h = DiagGaussian::entropy(&[0.5f64, -1.0]);
        let want_h = 2.0 * 0.5 * (1.0 + (2.0 * std::f64::consts::PI).ln()) - 0.5;
        assert!((h - want_h).abs() < 1e-14);
    }

    #[test]
    fn samples_have_the_right_moments() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let (mean, log_std) = ([1.0f64, -2.0], [0.0f64, (0.5f64).ln()]);
        let n = 100_000;
        let mut sum = [0.0; 2];
        let mut sq = [0.0; 2];
        let mut out = [0.0; 2];
        for _ in 0..n {
            DiagGaussian::sample(&mean, &log_std, &mut rng, &mut out);
            for i in 0..2 {
                sum[i] += out[i];
                sq[i] += out[i] * out[i];
            }
        }
        for i in 0..2 {
            let m = sum[i] / n as f64;
            let sd = (sq[i] / n as f64 - m * m).sqrt();
            assert!((m - mean[i]).abs() < 0.02, "mean {m}");
            assert!((sd - log_std[i].exp()).abs() < 0.02, "sd {sd}");
        }
    }
}
