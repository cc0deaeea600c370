//! Bounds-checked matrix products over row-major slices.
//!
//! The three shapes a layer needs (`A B`, `A B^T`, `A^T B`) are expressed through strides, so
//! no transpose is ever materialised.

use crate::real::Real;

/// Largest flat index a strided `rows x cols` view touches, plus one (0 for an empty view);
/// `None` when that number does not fit in a `usize`.
///
/// Checked, not wrapping: `gemm` is a safe function over public fields, and in a release
/// build (overflow checks off) a wrapped extent let a 33-row view with a row stride of
/// 2^63 over 16 elements pass the bounds check, so the kernel read outside the slice
/// (issue 41, `gemm_refuses_views_whose_extent_overflows`).
fn extent(rows: usize, cols: usize, rs: usize, cs: usize) -> Option<usize> {
    if rows == 0 || cols == 0 {
        Some(0)
    } else {
        (rows - 1)
            .checked_mul(rs)?
            .checked_add((cols - 1).checked_mul(cs)?)?
            .checked_add(1)
    }
}

/// Whether `data` holds every element of a strided `rows x cols` view, and its strides fit
/// the kernel's `isize` (a stride above `isize::MAX` would turn negative in the cast; one
/// that is ever multiplied by a nonzero index is already bounded by the slice's length,
/// which is at most `isize::MAX`, so this refuses only strides of a single row or column).
fn view_fits<T>(data: &[T], rows: usize, cols: usize, rs: usize, cs: usize) -> bool {
    isize::try_from(rs).is_ok()
        && isize::try_from(cs).is_ok()
        && extent(rows, cols, rs, cs).is_some_and(|e| data.len() >= e)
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
/// If a view is too short for the requested shape, if a view's extent or `m * n` does not
/// fit in a `usize` (checked, also where overflow checks are off), or if a stride exceeds
/// `isize::MAX`.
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
    // Only a counter: saturating, so an absurd shape reaches the asserts below (and their
    // message) instead of an overflow panic here.
    let flops = 2u64
        .saturating_mul(m as u64)
        .saturating_mul(k as u64)
        .saturating_mul(n as u64);
    crate::product_clock::time(flops, || {
        assert!(view_fits(a.data, m, k, a.rs, a.cs), "gemm: A too short");
        assert!(view_fits(b.data, k, n, b.rs, b.cs), "gemm: B too short");
        let mn = m.checked_mul(n);
        assert!(mn.is_some_and(|mn| c.len() >= mn), "gemm: C too short");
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
        // SAFETY: `gemm_raw`'s contract is that every element addressed through the
        // pointers and strides is in bounds and that `C` does not alias `A` or `B`. The
        // kernel addresses A's `(i, p)` for `i < m`, `p < k` at `i * rs + p * cs`, at most
        // `extent(m, k, ..) - 1`, which the first assert bounds by `a.data.len()` with
        // arithmetic that cannot wrap (likewise B); the strides fit `isize`, so the casts
        // below keep their values; C is `m x n` row-major, `m * n <= c.len()` (checked
        // multiplication). `c` is a unique borrow, so it aliases neither shared slice.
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

    /// The panic message of `f`, or `None` when it returns.
    fn panic_message(f: impl FnOnce() + std::panic::UnwindSafe) -> Option<String> {
        let err = std::panic::catch_unwind(f).err()?;
        Some(
            err.downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| err.downcast_ref::<String>().cloned())
                .unwrap_or_default(),
        )
    }

    /// Issue 41: with wrapping arithmetic (a release build, overflow checks off, as CI's
    /// `cargo test --release` builds this test) `(33 - 1) * 2^63` wrapped to 0 and the view
    /// passed the bounds check, so the kernel read far outside a 16-element slice. Asserted
    /// by the bounds check's own message, so the test also fails in a build with overflow
    /// checks on, where the old code panicked with "attempt to multiply with overflow".
    #[test]
    fn gemm_refuses_views_whose_extent_overflows() {
        let a = vec![1.0f32; 16];
        let b = vec![1.0f32; 16];
        let msg = panic_message(|| {
            let mut c = vec![0.0f32; 33];
            let huge = MatRef {
                data: &a,
                rs: 1usize << 63,
                cs: 1,
            };
            gemm(33, 1, 1, 1.0, huge, MatRef::rows(&b, 1), 0.0, &mut c);
        });
        assert_eq!(msg.as_deref(), Some("gemm: A too short"));
        // The same through B's column stride (`(n - 1) * cs` wraps).
        let msg = panic_message(|| {
            let mut c = vec![0.0f32; 3 * 33];
            let huge = MatRef {
                data: &b,
                rs: 1,
                cs: usize::MAX / 16 + 1,
            };
            gemm(3, 1, 33, 1.0, MatRef::rows(&a, 1), huge, 0.0, &mut c);
        });
        assert_eq!(msg.as_deref(), Some("gemm: B too short"));
        // And in f64, which has no fast path.
        let a64 = vec![1.0f64; 16];
        let msg = panic_message(|| {
            let mut c = vec![0.0f64; 33];
            let huge = MatRef {
                data: &a64,
                rs: 1usize << 63,
                cs: 1,
            };
            gemm(33, 1, 1, 1.0, huge, MatRef::rows(&a64, 1), 0.0, &mut c);
        });
        assert_eq!(msg.as_deref(), Some("gemm: A too short"));
    }

    /// `m * n` wrapped to 0 for `m = n = 2^33`, so an empty `C` passed and the kernel
    /// wrote 2^66 elements through it; stride-0 views keep A and B one element long.
    #[test]
    fn gemm_refuses_an_output_whose_size_overflows() {
        let one = [1.0f32];
        let big = 1usize << 33;
        let msg = panic_message(|| {
            let mut c: Vec<f32> = Vec::new();
            let a = MatRef {
                data: &one[..],
                rs: 0,
                cs: 0,
            };
            gemm(big, 1, big, 1.0, a, a, 0.0, &mut c);
        });
        assert_eq!(msg.as_deref(), Some("gemm: C too short"));
    }

    /// A stride above `isize::MAX` would turn negative in the kernel's cast; it is refused
    /// even where the view has one row and the stride is never multiplied.
    #[test]
    fn gemm_refuses_strides_beyond_isize() {
        let a = vec![1.0f32; 4];
        let msg = panic_message(|| {
            let mut c = vec![0.0f32; 4];
            let v = MatRef {
                data: &a,
                rs: usize::MAX,
                cs: 1,
            };
            gemm(1, 4, 1, 1.0, v, MatRef::rows(&a, 1), 0.0, &mut c);
        });
        assert_eq!(msg.as_deref(), Some("gemm: A too short"));
    }

    /// Zero-stride views (one element broadcast) and empty shapes stay accepted.
    #[test]
    fn gemm_accepts_broadcast_and_empty_views() {
        let one = [2.0f64];
        let v = MatRef {
            data: &one[..],
            rs: 0,
            cs: 0,
        };
        let mut c = vec![0.0f64; 6];
        gemm(2, 5, 3, 1.0, v, v, 0.0, &mut c);
        assert!(c.iter().all(|&x| (x - 20.0).abs() < 1e-12));
        gemm(0, 5, 3, 1.0, v, v, 0.0, &mut []);
    }
}
