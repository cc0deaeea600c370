//! Seeded random draws and CleanRL-style orthogonal initialisation.
//!
//! Everything is drawn in `f64` and only then cast, so an `f32` and an `f64` model built from
//! the same seed hold the same weights up to rounding.

use rand::Rng;

/// One standard normal draw by the Box-Muller transform (rand 0.9 without `rand_distr`
/// has no normal distribution).
///
/// Only the cosine branch is used, so every call consumes exactly two uniforms: the stream
/// stays reproducible whatever the call pattern.
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    // u1 in (0, 1] so that ln(u1) is finite.
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A `rows x cols` row-major matrix with orthonormal rows or columns (whichever are fewer),
/// scaled by `gain`: the same construction as `torch.nn.init.orthogonal_`.
///
/// A Gaussian matrix of shape `max x min` is orthonormalised column by column (modified
/// Gram-Schmidt, which equals QR with a positive diagonal of R, i.e. torch's sign fix), and
/// transposed when `rows < cols`.
pub fn orthogonal<R: Rng + ?Sized>(rows: usize, cols: usize, gain: f64, rng: &mut R) -> Vec<f64> {
    let (tall, short) = if rows >= cols {
        (rows, cols)
    } else {
        (cols, rows)
    };
    // q is tall x short, stored column-major: column j is q[j*tall..(j+1)*tall].
    let mut q: Vec<f64> = (0..tall * short).map(|_| standard_normal(rng)).collect();
    for j in 0..short {
        for p in 0..j {
            let (done, rest) = q.split_at_mut(j * tall);
            let qp = &done[p * tall..(p + 1) * tall];
            let qj = &mut rest[..tall];
            let dot: f64 = qp.iter().zip(qj.iter()).map(|(a, b)| a * b).sum();
            qj.iter_mut().zip(qp).for_each(|(x, y)| *x -= dot * y);
        }
        let col = &mut q[j * tall..(j + 1) * tall];
        let norm = col.iter().map(|x| x * x).sum::<f64>().sqrt();
        col.iter_mut().for_each(|x| *x /= norm);
    }
    let mut out = vec![0.0; rows * cols];
    for i in 0..rows {
        for c in 0..cols {
            // rows >= cols: out = q (tall=rows, column c); else out = q^T (column i).
            out[i * cols + c] = gain
                * if rows >= cols {
                    q[c * tall + i]
                } else {
                    q[i * tall + c]
                };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    fn check_orthonormal(rows: usize, cols: usize) {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let w = orthogonal(rows, cols, 2.0, &mut rng);
        // W W^T = 4 I when rows <= cols, W^T W = 4 I otherwise.
        let (outer, inner, ri, ci) = if rows <= cols {
            (rows, cols, cols, 1)
        } else {
            (cols, rows, 1, cols)
        };
        for a in 0..outer {
            for b in 0..outer {
                let dot: f64 = (0..inner)
                    .map(|k| w[a * ri + k * ci] * w[b * ri + k * ci])
                    .sum();
                let want = if a == b { 4.0 } else { 0.0 };
                assert!(
                    (dot - want).abs() < 1e-10,
                    "{rows}x{cols} ({a},{b}) = {dot}"
                );
            }
        }
    }

    #[test]
    fn orthogonal_is_orthonormal_for_tall_wide_and_square() {
        check_orthonormal(7, 3);
        check_orthonormal(3, 7);
        check_orthonormal(5, 5);
    }

    #[test]
    fn standard_normal_has_unit_moments() {
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "var {var}");
    }
}
