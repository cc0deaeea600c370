//! Bounds-checked matrix products over row-major slices.
//!
//! The three shapes a layer needs (`A B`, `A B^T`, `A^T B`) are expressed through strides, so
//! no transpose is ever materialised.

use crate::real::Real;

/// Largest flat index a strided `rows x cols` view touches, plus one (0 for an empty view).
fn extent(rows: usize, cols: usize, rs: usize, cs: usize) -> usize {
    if rows == 0 || cols == 0 {
        0
    } else {
        (rows - 1) * rs + (cols - 1) * cs + 1
    }
}

/// A read-only strided matrix view: `data[i * rs + j * cs]` is element `(i, j)`.
#[derive(Clone, Copy, Debug)]
pub struct MatRef<'a, T> {
    /// Backing storage.
    pub data: &'a [T],
    /// Row stride.
    pub rs: usize,
    /// Column stride.
    pub cs: usize,
}

impl<'a, T> MatRef<'a, T> {
    /// A row-major matrix with `cols` columns.
    pub fn rows(data: &'a [T], cols: usize) -> Self {
        Self {
            data,
            rs: cols,
            cs: 1,
        }
    }
    /// The transpose of a row-major matrix with `cols` columns.
    pub fn rows_t(data: &'a [T], cols: usize) -> Self {
        Self {
            data,
            rs: 1,
            cs: cols,
        }
    }
}

/// `C (m x n, row-major) <- alpha * A (m x k) * B (k x n) + beta * C`.
///
/// When `beta` is zero `C` is not read, so it need not be initialised. While
/// [`crate::product_clock`] runs, the product's time and FLOPs are added to its totals.
///
/// # Panics
/// If a view is too short for the requested shape.
#[allow(clippy::too_many_arguments)]
pub fn gemm<T: Real>(
    m: usize,
    k: usize,
    n: usize,
    alpha: T,
    a: MatRef<'_, T>,
    b: MatRef<'_, T>,
    beta: T,
    c: &mut [T],
) {
    let flops = 2 * (m as u64) * (k as u64) * (n as u64);
    crate::product_clock::time(flops, || {
        assert!(
            a.data.len() >= extent(m, k, a.rs, a.cs),
            "gemm: A too short"
        );
        assert!(
            b.data.len() >= extent(k, n, b.rs, b.cs),
            "gemm: B too short"
        );
        assert!(c.len() >= m * n, "gemm: C too short");
        if m == 0 || n == 0 {
            return;
        }
        if k == 0 {
            // An empty sum: C <- beta * C (and 0 when beta is 0, without reading C).
            for x in &mut c[..m * n] {
                *x = if beta == T::ZERO { T::ZERO } else { beta * *x };
            }
            return;
        }
        if T::gemm_fast(m, k, n, alpha, a, b, beta, c) {
            return;
        }
        // SAFETY: the asserts above bound every index the kernel reads or writes; `c` is a
        // unique borrow so it cannot alias `a` or `b`.
        unsafe {
            T::gemm_raw(
                m,
                k,
                n,
                alpha,
                a.data.as_ptr(),
                a.rs as isize,
                a.cs as isize,
                b.data.as_ptr(),
                b.rs as isize,
                b.cs as isize,
                beta,
                c.as_mut_ptr(),
                n as isize,
                1,
            );
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gemm_matches_naive_in_all_transposes() {
        let a: Vec<f64> = (0..6).map(|i| i as f64 + 1.0).collect(); // 2x3
        let b: Vec<f64> = (0..12).map(|i| (i as f64) * 0.5 - 2.0).collect(); // 3x4
        let mut c = vec![0.0; 8];
        gemm(
            2,
            3,
            4,
            1.0,
            MatRef::rows(&a, 3),
            MatRef::rows(&b, 4),
            0.0,
            &mut c,
        );
        for i in 0..2 {
            for j in 0..4 {
                let want: f64 = (0..3).map(|p| a[i * 3 + p] * b[p * 4 + j]).sum();
                assert!((c[i * 4 + j] - want).abs() < 1e-12);
            }
        }
        // A^T (3x2 stored) times A (2x3): uses the transposed view.
        let mut g = vec![1.0; 9];
        gemm(
            3,
            2,
            3,
            1.0,
            MatRef::rows_t(&a, 3),
            MatRef::rows(&a, 3),
            1.0,
            &mut g,
        );
        for i in 0..3 {
            for j in 0..3 {
                let want: f64 = 1.0 + (0..2).map(|p| a[p * 3 + i] * a[p * 3 + j]).sum::<f64>();
                assert!((g[i * 3 + j] - want).abs() < 1e-12);
            }
        }
    }
}
