//! The scalar type every layer is generic over.
//!
//! Training runs in `f32`; the finite-difference checks run the very same code in `f64`,
//! where central differences are accurate to ~1e-9, so a wrong derivative cannot hide
//! behind rounding noise.

use std::fmt::{Debug, Display};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A floating-point scalar: `f32` or `f64`.
///
/// Besides arithmetic it dispatches the matrix product to `matrixmultiply`'s
/// `sgemm` / `dgemm`.
pub trait Real:
    Copy
    + Default
    + PartialOrd
    + Debug
    + Display
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// Additive identity.
    const ZERO: Self;
    /// Multiplicative identity.
    const ONE: Self;

    /// Converts from `f64` (rounding for `f32`).
    fn from_f64(x: f64) -> Self;
    /// Converts to `f64` (exact).
    fn to_f64(self) -> f64;
    /// `e^self`.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Logistic sigmoid `1 / (1 + e^-self)`.
    ///
    /// `mul_add` is avoided in the `f32` approximations: without `-C target-feature=+fma`
    /// it is a libm call and would stop vectorisation.
    fn sigmoid(self) -> Self;

    /// `C <- alpha * A B + beta * C` on strided matrices (`m x k` times `k x n`).
    ///
    /// # Safety
    /// Every element addressed through the pointers and strides must be in bounds, and `C`
    /// must not alias `A` or `B`. Use the checked wrapper [`crate::gemm::gemm`] instead.
    #[allow(clippy::too_many_arguments)]
    unsafe fn gemm_raw(
        m: usize,
        k: usize,
        n: usize,
        alpha: Self,
        a: *const Self,
        rsa: isize,
        csa: isize,
        b: *const Self,
        rsb: isize,
        csb: isize,
        beta: Self,
        c: *mut Self,
        rsc: isize,
        csc: isize,
    );

    /// `C <- alpha * A B + beta * C` by a faster path when one applies, `false`, with
    /// nothing written, when the caller must use [`Real::gemm_raw`]. For `f32`: bf16
    /// operands inside a [`crate::bf16::with_bf16`] scope, else a product of a few rows
    /// without packing that gives `gemm_raw`'s bits ([`crate::thin_gemm`]). Views already
    /// checked by the caller.
    #[allow(clippy::too_many_arguments)]
    fn gemm_fast(
        _m: usize,
        _k: usize,
        _n: usize,
        _alpha: Self,
        _a: crate::gemm::MatRef<'_, Self>,
        _b: crate::gemm::MatRef<'_, Self>,
        _beta: Self,
        _c: &mut [Self],
    ) -> bool {
        false
    }
}

/// The fast paths of `f32` products ([`Real::gemm_fast`]), in order of precedence.
#[allow(clippy::too_many_arguments)]
#[inline]
fn sgemm_fast(
    m: usize,
    k: usize,
    n: usize,
    alpha: f32,
    a: crate::gemm::MatRef<'_, f32>,
    b: crate::gemm::MatRef<'_, f32>,
    beta: f32,
    c: &mut [f32],
) -> bool {
    crate::bf16::gemm_in_scope(m, k, n, alpha, a, b, beta, c)
        || crate::thin_gemm::sgemm_thin(m, k, n, alpha, a, b, beta, c)
}

macro_rules! impl_real {
    ($t:ty, $gemm:path, $tanh:path, $sigmoid:path $(, $fast:path)?) => {
        impl Real for $t {
            $(
            #[inline]
            fn gemm_fast(
                m: usize,
                k: usize,
                n: usize,
                alpha: Self,
                a: crate::gemm::MatRef<'_, Self>,
                b: crate::gemm::MatRef<'_, Self>,
                beta: Self,
                c: &mut [Self],
            ) -> bool {
                $fast(m, k, n, alpha, a, b, beta, c)
            }
            )?
            #[inline(always)]
            fn tanh(self) -> Self {
                $tanh(self)
            }
            #[inline(always)]
            fn sigmoid(self) -> Self {
                $sigmoid(self)
            }
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            #[inline]
            fn from_f64(x: f64) -> Self {
                x as $t
            }
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline]
            fn exp(self) -> Self {
                <$t>::exp(self)
            }
            #[inline]
            fn ln(self) -> Self {
                <$t>::ln(self)
            }
            #[inline]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            #[inline]
            unsafe fn gemm_raw(
                m: usize,
                k: usize,
                n: usize,
                alpha: Self,
                a: *const Self,
                rsa: isize,
                csa: isize,
                b: *const Self,
                rsb: isize,
                csb: isize,
                beta: Self,
                c: *mut Self,
                rsc: isize,
                csc: isize,
            ) {
                // SAFETY: forwarded verbatim; the caller upholds the bounds contract.
                unsafe { $gemm(m, k, n, alpha, a, rsa, csa, b, rsb, csb, beta, c, rsc, csc) }
            }
        }
    };
}

impl_real!(
    f32,
    matrixmultiply::sgemm,
    tanh_f32,
    sigmoid_f32,
    sgemm_fast
);
impl_real!(f64, matrixmultiply::dgemm, f64::tanh, sigmoid_f64);

/// The exact logistic function for `f64` (used by the finite-difference checks).
#[inline]
fn sigmoid_f64(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// `tanh` for `f32` as a branch-free rational function, so loops over it vectorise.
///
/// glibc's `tanhf` (through a scalar `expm1f`) took 40 % of the inference profile. This is
/// Eigen's `generic_fast_tanh_float` minimax approximation (odd degree-13 numerator over
/// even degree-6 denominator on [-7.905, 7.905], saturating outside); the unit test bounds
/// its error against `f64::tanh` at a few `f32` ulps.
#[inline(always)]
fn tanh_f32(x: f32) -> f32 {
    const CLAMP: f32 = 7.905_311;
    let x = x.clamp(-CLAMP, CLAMP);
    let x2 = x * x;
    let mut p = -2.760_768_5e-16f32;
    p = p * x2 + 2.000_188e-13;
    p = p * x2 + -8.604_672e-11;
    p = p * x2 + 5.122_297e-8;
    p = p * x2 + 1.485_722_4e-5;
    p = p * x2 + 6.372_619e-4;
    p = p * x2 + 4.893_524_6e-3;
    p *= x;
    let mut q = 1.198_258_4e-6f32;
    q = q * x2 + 1.185_347e-4;
    q = q * x2 + 2.268_434_6e-3;
    q = q * x2 + 4.893_525e-3;
    p / q
}

/// `sigmoid` for `f32` as `0.5 + 0.5 tanh(x / 2)` (an identity), vectorisable like
/// [`tanh_f32`]; absolute error below 5e-7 (a few ulps near 1), ample for gates.
#[inline(always)]
fn sigmoid_f32(x: f32) -> f32 {
    0.5 * tanh_f32(0.5 * x) + 0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_f32_tanh_and_sigmoid_are_accurate() {
        let mut worst = 0.0f64;
        let mut x = -20.0f64;
        while x < 20.0 {
            let x32 = x as f32;
            let want = (x32 as f64).tanh();
            let got = tanh_f32(x32) as f64;
            worst = worst.max((got - want).abs() / want.abs().max(1e-30));
            let s = sigmoid_f32(x32) as f64;
            let s_want = 1.0 / (1.0 + (-(x32 as f64)).exp());
            assert!((s - s_want).abs() < 5e-7, "sigmoid({x}) = {s} vs {s_want}");
            x += 0.000_731;
        }
        assert!(worst < 1e-6, "worst relative tanh error {worst}");
        for tiny in [1e-9f32, -3e-12, 1e-7, 1e-4, 0.0] {
            let want = (tiny as f64).tanh();
            assert!(
                (tanh_f32(tiny) as f64 - want).abs() <= 1e-6 * want.abs(),
                "tanh({tiny})"
            );
        }
        assert_eq!(tanh_f32(100.0), tanh_f32(8.0));
        assert!((tanh_f32(-100.0) + 1.0).abs() < 1e-6);
    }
}
