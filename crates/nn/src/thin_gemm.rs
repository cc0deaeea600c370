//! Products of a few rows (`m <= THIN_ROWS`) with a row-major right-hand side, without
//! packing: the GRU's recurrent products in training, one per time step for the few
//! sequences of a gradient shard (4 rows x 128 x 384 under the `strong` recipe).
//!
//! # Why
//! `matrixmultiply` packs the whole right-hand side (the 128 x 384 recurrent weight, 196
//! KB) on every call and pads the rows to its 16-row tile, so a 4-row product costs it
//! about what a 64-row one does (`reppo bench train --phases`: the recurrent recipe's
//! epochs ran at 27 GFLOP/s against 120 for W1's large products).
//!
//! # Same bits as `matrixmultiply`
//! Training must stay bit-identical (the golden hashes). `matrixmultiply`'s FMA kernels
//! (AVX-512 and AVX2+FMA, whichever the CPU has) compute each element of `A B` as one
//! fused multiply-add chain over `p = 0, 1, ...` from zero, in blocks of `KC = 256` along
//! `k`; the first block is combined as `C = alpha * chain + beta * C` and every later one
//! as `C = C + chain`. With `alpha = 1` every one of its code paths (full and edge tiles)
//! rounds that combination once, as `round(chain + round(beta * C))` (`C` not read when
//! `beta` is zero). This kernel computes exactly those operations in that order, eight
//! columns to a vector register, so only the speed differs. It is used only when `alpha = 1` and the
//! CPU has the FMA units those kernels use; otherwise `matrixmultiply` runs as before.
//! The tests hold it bit for bit against `matrixmultiply` on random shapes.

use crate::gemm::MatRef;

/// Largest row count sent here.
pub const THIN_ROWS: usize = 16;

/// `matrixmultiply`'s block along `k` for `f32` (`archparam_defaults::S_KC`).
const KC: usize = 256;

/// Whether this CPU has the two features this kernel is compiled for (`avx2`, `fma`).
///
/// Both are checked, whatever else the CPU has: it once accepted `avx512f` alone on the
/// grounds that AVX-512F implies both, which holds for every CPU sold but not for what
/// CPUID may report (a hypervisor can mask features one by one), and running this kernel
/// without them would be undefined behaviour (issue 41). Where `avx512f` is present
/// `matrixmultiply` runs its AVX-512 kernel, whose sums are the same FMA chains in the same
/// order (see the module docs), so the bits do not depend on which of the two runs.
fn has_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `C (m x n, row-major) <- A (m x k) B (k x n, rows `rsb` apart, contiguous) + beta C`
/// when it can be done here bit-identically (see the module docs); returns `false`, with
/// nothing written, when the caller must use `matrixmultiply`.
///
/// The caller has checked every view's extent (as [`crate::gemm::gemm`] does).
#[allow(clippy::too_many_arguments)]
pub(crate) fn sgemm_thin(
    m: usize,
    k: usize,
    n: usize,
    alpha: f32,
    a: MatRef<'_, f32>,
    b: MatRef<'_, f32>,
    beta: f32,
    c: &mut [f32],
) -> bool {
    if m == 0 || m > THIN_ROWS || k == 0 || n == 0 || alpha != 1.0 || b.cs != 1 || !has_fma() {
        return false;
    }
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `thin_fma` is compiled for `avx2,fma`, and `has_fma` detected both at
        // run time, so its instructions exist on this CPU. Its memory accesses need no
        // precondition from here: `block` asserts the largest index it reads of A and B
        // (with checked arithmetic) before reading unchecked, and everything else,
        // `tail` and every access to `c`, goes through checked slices.
        unsafe { thin_fma(m, k, n, a, b.data, b.rs, beta, c) };
        true
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (a, beta, c);
        false
    }
}

/// The kernel, in AVX2 vectors of eight FMA chains; rows go in blocks of up to [`R`] so
/// each loaded row of `B` serves them all. Written with explicit intrinsics because the
/// compiler's own vectorisation of the same loops ran at 20-44% of one core's FMA peak
/// and these run at 45-78% (`cargo run --release -p reppo-nn --example thin_products`,
/// BENCHMARKS.md 2026-12-23); a block checks its largest indices once, then reads
/// without checks.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
fn thin_fma(
    m: usize,
    k: usize,
    n: usize,
    a: MatRef<'_, f32>,
    b: &[f32],
    rsb: usize,
    beta: f32,
    c: &mut [f32],
) {
    let mut i = 0;
    while i < m {
        let v = View {
            k,
            n,
            a,
            b,
            rsb,
            beta,
        };
        // Fewer rows get wider column blocks, so that every block keeps at least eight
        // independent FMA chains in flight (AVX2's two FMA pipes of latency four); the
        // chain of each element, and so its bits, does not depend on the block's shape.
        i += match m - i {
            1 => rows::<1, 8>(&v, i, c),
            2 => rows::<2, 4>(&v, i, c),
            3 => rows::<3, 2>(&v, i, c),
            _ => rows::<R, 2>(&v, i, c),
        };
    }
}

/// Rows per block.
const R: usize = 4;

/// The operands of one product.
#[cfg(target_arch = "x86_64")]
struct View<'a> {
    k: usize,
    n: usize,
    a: MatRef<'a, f32>,
    b: &'a [f32],
    rsb: usize,
    beta: f32,
}

/// Rows `i0 .. i0 + Q` of `C`, in column blocks of `8 V`, then of 8, then the rest;
/// returns `Q`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn rows<const Q: usize, const V: usize>(v: &View<'_>, i0: usize, c: &mut [f32]) -> usize {
    let mut j = 0;
    while v.n - j >= 8 * V {
        block::<Q, V>(v, i0, j, c);
        j += 8 * V;
    }
    while v.n - j >= 8 {
        block::<Q, 1>(v, i0, j, c);
        j += 8;
    }
    if j < v.n {
        tail::<Q>(v, i0, j, c);
    }
    Q
}

/// Columns `j .. j + 8 V` of rows `i0 .. i0 + Q`: `Q x V` vectors of eight FMA chains,
/// each loaded row of `B` serving all `Q` rows.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn block<const Q: usize, const V: usize>(v: &View<'_>, i0: usize, j: usize, c: &mut [f32]) {
    use std::arch::x86_64::{
        _mm256_fmadd_ps, _mm256_loadu_ps, _mm256_set1_ps, _mm256_setzero_ps, _mm256_storeu_ps,
    };
    let (k, n, a) = (v.k, v.n, v.a);
    // The largest indices read below, checked once (without overflow) so the loop can
    // read unchecked: A's `(i0 + Q - 1, k - 1)`, B's `(k - 1, j + 8 V - 1)`.
    let bound = |rows: usize, rs: usize, cols: usize, cs: usize| {
        rows.checked_mul(rs)
            .and_then(|x| cols.checked_mul(cs).and_then(|y| x.checked_add(y)))
    };
    assert!(Q > 0 && k > 0, "thin product of an empty block");
    assert!(bound(i0 + Q - 1, a.rs, k - 1, a.cs).is_some_and(|i| i < a.data.len()));
    assert!(bound(k - 1, v.rsb, j + 8 * V - 1, 1).is_some_and(|i| i < v.b.len()));
    let (ap, bp) = (a.data.as_ptr(), v.b.as_ptr());
    let mut out = [[_mm256_setzero_ps(); V]; Q];
    for (kb, p0) in (0..k).step_by(KC).enumerate() {
        let mut acc = [[_mm256_setzero_ps(); V]; Q];
        for p in p0..(p0 + KC).min(k) {
            let mut row = [_mm256_setzero_ps(); V];
            for (t, r) in row.iter_mut().enumerate() {
                // SAFETY: `p < k`, so this is below the second assert's bound.
                *r = unsafe { _mm256_loadu_ps(bp.add(p * v.rsb + j + 8 * t)) };
            }
            for (q, acc) in acc.iter_mut().enumerate() {
                // SAFETY: `q < Q` and `p < k`: below the first assert's bound.
                let x = _mm256_set1_ps(unsafe { *ap.add((i0 + q) * a.rs + p * a.cs) });
                for (acc, r) in acc.iter_mut().zip(&row) {
                    *acc = _mm256_fmadd_ps(x, *r, *acc);
                }
            }
        }
        for (q, (out, acc)) in out.iter_mut().zip(&acc).enumerate() {
            for (t, (out, acc)) in out.iter_mut().zip(acc).enumerate() {
                *out = combine(*out, *acc, kb, v.beta, &c[(i0 + q) * n + j + 8 * t..][..8]);
            }
        }
    }
    for (q, out) in out.iter().enumerate() {
        for (t, out) in out.iter().enumerate() {
            let dst = &mut c[(i0 + q) * n + j + 8 * t..][..8];
            // SAFETY: `dst` holds eight floats (the slice above checked it).
            unsafe { _mm256_storeu_ps(dst.as_mut_ptr(), *out) };
        }
    }
}

/// `matrixmultiply`'s combination of a block's chains with what is already there: the
/// first block as `chain + beta * C` (`C` not read when `beta` is zero), later ones as
/// `out + chain`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn combine(
    out: std::arch::x86_64::__m256,
    acc: std::arch::x86_64::__m256,
    kb: usize,
    beta: f32,
    c: &[f32],
) -> std::arch::x86_64::__m256 {
    use std::arch::x86_64::{_mm256_add_ps, _mm256_loadu_ps, _mm256_mul_ps, _mm256_set1_ps};
    if kb > 0 {
        _mm256_add_ps(out, acc)
    } else if beta == 0.0 {
        acc
    } else {
        assert!(c.len() >= 8);
        // SAFETY: `c` holds at least eight floats.
        let cv = unsafe { _mm256_loadu_ps(c.as_ptr()) };
        _mm256_add_ps(acc, _mm256_mul_ps(_mm256_set1_ps(beta), cv))
    }
}

/// The last `n - j < 8` columns of rows `i0 .. i0 + Q`, one element at a time.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn tail<const Q: usize>(v: &View<'_>, i0: usize, j: usize, c: &mut [f32]) {
    let (k, n, a) = (v.k, v.n, v.a);
    let w = n - j;
    let mut out = [[0.0f32; 8]; Q];
    for (kb, p0) in (0..k).step_by(KC).enumerate() {
        let mut acc = [[0.0f32; 8]; Q];
        for p in p0..(p0 + KC).min(k) {
            let row = &v.b[p * v.rsb + j..p * v.rsb + j + w];
            for (q, acc) in acc.iter_mut().enumerate() {
                let x = a.data[(i0 + q) * a.rs + p * a.cs];
                for l in 0..w {
                    acc[l] = x.mul_add(row[l], acc[l]);
                }
            }
        }
        for (q, (out, acc)) in out.iter_mut().zip(&acc).enumerate() {
            let c_row = &c[(i0 + q) * n + j..(i0 + q) * n + j + w];
            for l in 0..w {
                out[l] = if kb > 0 {
                    out[l] + acc[l]
                } else if v.beta == 0.0 {
                    acc[l]
                } else {
                    acc[l] + v.beta * c_row[l]
                };
            }
        }
    }
    for (q, out) in out.iter().enumerate() {
        c[(i0 + q) * n + j..(i0 + q) * n + j + w].copy_from_slice(&out[..w]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn mm(
        m: usize,
        k: usize,
        n: usize,
        a: MatRef<'_, f32>,
        b: MatRef<'_, f32>,
        beta: f32,
        c: &mut [f32],
    ) {
        // SAFETY: the views are built below to cover exactly these shapes.
        unsafe {
            matrixmultiply::sgemm(
                m,
                k,
                n,
                1.0,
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
            )
        }
    }

    /// Bit for bit what `matrixmultiply` gives, for every row count sent here, column
    /// counts around the register block, `k` across the 256-block boundary, strided and
    /// transposed left-hand sides and the three kinds of `beta`.
    #[test]
    fn thin_products_equal_matrixmultiply_to_the_bit() {
        if !has_fma() {
            eprintln!("no FMA on this CPU: the kernel is never used here");
            return;
        }
        let mut rng = Pcg64::seed_from_u64(7);
        let mut checked = 0;
        for &m in &[1usize, 2, 3, 4, 5, 7, 8, 16] {
            for &k in &[1usize, 7, 128, 255, 256, 257, 384, 600] {
                for &n in &[1usize, 15, 16, 17, 31, 32, 33, 64, 72, 100, 128, 130] {
                    for &(beta, a_t) in &[(0.0f32, false), (1.0, false), (0.75, true)] {
                        let av: Vec<f32> =
                            (0..m * k).map(|_| rng.random_range(-2.0..2.0)).collect();
                        let rsb = n + 3;
                        let bv: Vec<f32> =
                            (0..k * rsb).map(|_| rng.random_range(-2.0..2.0)).collect();
                        let c0: Vec<f32> =
                            (0..m * n).map(|_| rng.random_range(-2.0..2.0)).collect();
                        let a = if a_t {
                            MatRef::rows_t(&av, m)
                        } else {
                            MatRef::rows(&av, k)
                        };
                        let b = MatRef {
                            data: &bv,
                            rs: rsb,
                            cs: 1,
                        };
                        let (mut want, mut got) = (c0.clone(), c0.clone());
                        mm(m, k, n, a, b, beta, &mut want);
                        assert!(sgemm_thin(m, k, n, 1.0, a, b, beta, &mut got));
                        let same = want
                            .iter()
                            .zip(&got)
                            .all(|(x, y)| x.to_bits() == y.to_bits());
                        assert!(same, "m {m} k {k} n {n} beta {beta} a_t {a_t}");
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 8 * 8 * 12 * 3);
    }

    #[test]
    fn other_products_are_left_to_matrixmultiply() {
        let v = vec![1.0f32; 64 * 64];
        let mut c = vec![5.0f32; 64 * 64];
        let (a, b) = (MatRef::rows(&v, 64), MatRef::rows(&v, 64));
        assert!(
            !sgemm_thin(THIN_ROWS + 1, 64, 64, 1.0, a, b, 0.0, &mut c),
            "too many rows"
        );
        assert!(
            !sgemm_thin(4, 64, 64, 0.5, a, b, 0.0, &mut c),
            "alpha is not 1"
        );
        assert!(
            !sgemm_thin(4, 64, 64, 1.0, a, MatRef::rows_t(&v, 64), 0.0, &mut c),
            "strided B"
        );
        assert!(c.iter().all(|&x| x == 5.0), "nothing written");
    }
}
