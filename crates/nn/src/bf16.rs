//! An opt-in bfloat16 path for `f32` products (issue 22): bf16 operands, `f32` sums.
//!
//! Inside [`with_bf16`], every `f32` product this thread makes through
//! [`crate::gemm::gemm`] rounds both operands to bfloat16 (to nearest, ties to even, as
//! `VCVTNE2PS2BF16` does) and multiplies them with `VDPBF16PS`, which adds each pair of
//! bf16 products into an `f32` accumulator. Everything else stays `f32`: the inputs and
//! outputs of every layer, the elementwise work, the gradients' sums across products, and
//! the master weights and Adam (the caller's). On CPUs with `avx512_bf16` that is twice
//! the multiply-adds per instruction of `f32` FMA, at a relative error of about 2^-8 per
//! operand. Like PyTorch's `torch.autocast`, the mode belongs to the thread that enters
//! it, so a pool's workers each enter it for their own part.
//!
//! # Packing, and why weights are packed once
//! `VDPBF16PS` multiplies adjacent pairs along the summed dimension, so each operand is
//! converted into pairs first: `A` (`m x k`) into `u32` words each holding
//! `(A[i][2p], A[i][2p + 1])`, `B` (`k x n`) into rows of words `(B[2p][j], B[2p + 1][j])`
//! padded to 16 columns. For a product of a few rows (a GRU step of 4 sequences)
//! converting `B` costs as much as the product, so a right-hand side that lies inside the
//! parameter slice given to [`with_bf16`] is converted once per scope and reused: that
//! slice is borrowed for the whole scope, so its values cannot change while the packed
//! copy is in use.
//!
//! # Availability
//! [`available`] is true on `x86_64` CPUs with `avx512f`, `avx512bw` and `avx512_bf16`
//! (detected at run time), unless the environment variable [`FORCE_F32_ENV`] is set (to
//! anything but `0` or the empty string), which forces the `f32` fallback so that both
//! paths can be tested on one machine. Outside a scope, or where not available,
//! [`with_bf16`] runs its closure in plain `f32`, bit for bit as without it.

use crate::gemm::MatRef;
use std::cell::RefCell;
use std::collections::HashMap;

/// Setting this environment variable (to anything but `0` or empty) makes [`available`]
/// false: the bf16 path is not used even where the CPU has it.
pub const FORCE_F32_ENV: &str = "REPPO_FORCE_F32";

/// Whether this CPU has the instructions of the bf16 path (`avx512f`, `avx512bw`,
/// `avx512_bf16`), whatever [`FORCE_F32_ENV`] says.
pub fn hardware_supported() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512bf16")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether the environment forces the `f32` fallback ([`FORCE_F32_ENV`]).
pub fn forced_f32() -> bool {
    std::env::var_os(FORCE_F32_ENV).is_some_and(|v| !v.is_empty() && v != "0")
}

/// Whether [`with_bf16`] will use bf16 products: the CPU has them and they are not
/// forced off.
pub fn available() -> bool {
    hardware_supported() && !forced_f32()
}

/// Why the bf16 path is or is not used here, in words (for run logs and reports).
pub fn describe() -> &'static str {
    // The user's explicit switch first: it is why the run was f32 on any CPU. (It came
    // second, so on a CPU without avx512_bf16 a forced run's report named the CPU, and
    // `precision_cli`'s test of the switch failed there.)
    if forced_f32() {
        "f32 (forced by REPPO_FORCE_F32)"
    } else if !hardware_supported() {
        "f32 (this CPU lacks avx512_bf16)"
    } else {
        "bf16 products with f32 sums (avx512_bf16)"
    }
}

/// One thread's bf16 scope: the parameter slice's address range and its packed weights.
struct Scope {
    /// `[lo, hi)`: the bytes of the parameter slice.
    lo: usize,
    hi: usize,
    /// Right-hand sides inside the parameter slice, packed, by view.
    weights: HashMap<ViewKey, PackedB>,
    /// Scratch for operands packed per call.
    a_buf: Vec<u32>,
    b_buf: PackedB,
}

/// A strided view's identity: where it starts, its shape and strides.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct ViewKey {
    addr: usize,
    k: usize,
    n: usize,
    rs: usize,
    cs: usize,
}

thread_local! {
    static SCOPE: RefCell<Option<Scope>> = const { RefCell::new(None) };
}

/// Restores the thread's previous scope when a [`with_bf16`] call ends (also on panic).
struct Restore(Option<Scope>);

impl Drop for Restore {
    fn drop(&mut self) {
        let prev = self.0.take();
        SCOPE.with(|s| *s.borrow_mut() = prev);
    }
}

/// Runs `f` with this thread's `f32` products in bf16 (when [`available`]), treating
/// right-hand sides inside `params` as constant weights, packed once. Scopes nest; the
/// previous one is restored when `f` returns or unwinds.
pub fn with_bf16<R>(params: &[f32], f: impl FnOnce() -> R) -> R {
    if !available() {
        return f();
    }
    let lo = params.as_ptr() as usize;
    let scope = Scope {
        lo,
        hi: lo + std::mem::size_of_val(params),
        weights: HashMap::new(),
        a_buf: Vec::new(),
        b_buf: PackedB::default(),
    };
    let prev = SCOPE.with(|s| s.borrow_mut().replace(scope));
    let _restore = Restore(prev);
    f()
}

/// Whether this thread is inside a [`with_bf16`] scope that uses bf16 products.
pub fn active() -> bool {
    SCOPE.with(|s| s.borrow().is_some())
}

/// `C <- alpha A B + beta C` in bf16 when this thread is in a scope; `false`, with nothing
/// written, otherwise. Views already checked by the caller ([`crate::gemm::gemm`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn gemm_in_scope(
    m: usize,
    k: usize,
    n: usize,
    alpha: f32,
    a: MatRef<'_, f32>,
    b: MatRef<'_, f32>,
    beta: f32,
    c: &mut [f32],
) -> bool {
    SCOPE.with(|s| {
        let mut guard = s.borrow_mut();
        let Some(scope) = guard.as_mut() else {
            return false;
        };
        let addr = b.data.as_ptr() as usize;
        let inside = addr >= scope.lo && addr + std::mem::size_of_val(b.data) <= scope.hi;
        let Scope {
            weights,
            a_buf,
            b_buf,
            ..
        } = scope;
        let packed_b = if inside {
            let key = ViewKey {
                addr,
                k,
                n,
                rs: b.rs,
                cs: b.cs,
            };
            &*weights.entry(key).or_insert_with(|| {
                let mut p = PackedB::default();
                pack_b(k, n, b, &mut p);
                p
            })
        } else {
            pack_b(k, n, b, b_buf);
            &*b_buf
        };
        let packed_a = pack_a(m, k, a, a_buf);
        product(m, n, alpha, &packed_a, packed_b, beta, c);
        true
    })
}

/// `B` (`k x n`) as pairs along `k`: row `p` holds the words `(B[2p][j], B[2p + 1][j])`
/// for `j < n`, zero beyond, `np` words long.
#[derive(Default)]
struct PackedB {
    /// Pairs along `k`: `ceil(k / 2)`.
    kp: usize,
    /// `n` rounded up to 16.
    np: usize,
    data: Vec<u32>,
}

/// `A` (`m x k`) as pairs along `k`; the word of row `i`, pair `p` is at
/// `data[i * rs + p * ps]`.
struct PackedA<'a> {
    kp: usize,
    rs: usize,
    ps: usize,
    data: &'a [u32],
}

/// `x` rounded to bfloat16, to nearest with ties to even; subnormals flush to zero and
/// NaN stays NaN (what `VCVTNE2PS2BF16` does).
pub fn to_bf16(x: f32) -> u16 {
    let bits = x.to_bits();
    if x.is_nan() {
        return ((bits >> 16) | 0x40) as u16;
    }
    if bits & 0x7f80_0000 == 0 {
        return ((bits >> 16) & 0x8000) as u16;
    }
    (bits.wrapping_add(0x7fff + ((bits >> 16) & 1)) >> 16) as u16
}

/// The `f32` a bfloat16 stands for (exact).
pub fn from_bf16(h: u16) -> f32 {
    f32::from_bits((h as u32) << 16)
}

fn pair(lo: f32, hi: f32) -> u32 {
    to_bf16(lo) as u32 | (to_bf16(hi) as u32) << 16
}

fn pack_b(k: usize, n: usize, b: MatRef<'_, f32>, out: &mut PackedB) {
    let kp = k.div_ceil(2);
    let np = n.div_ceil(16) * 16;
    out.kp = kp;
    out.np = np;
    // Every word below `n` of each row is written below; only the padding is zeroed.
    out.data.resize(kp * np, 0);
    if np > n {
        for row in out.data.chunks_exact_mut(np) {
            row[n..].fill(0);
        }
    }
    if b.cs == 1 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `pack_rows_pairwise` is compiled for `avx512f,avx512bw,avx512bf16`;
        // `pack_b` is called only from `gemm_in_scope` with a scope present, and
        // `with_bf16` creates a scope only when `available()` detected all three (the
        // `SCOPE` cell is private to this module, so no other code can create one). Its
        // memory accesses are within the slices passed (checked slicing here and there).
        unsafe {
            for p in 0..kp {
                let r0 = &b.data[2 * p * b.rs..][..n];
                let r1 = (2 * p + 1 < k).then(|| &b.data[(2 * p + 1) * b.rs..][..n]);
                pack_rows_pairwise(r0, r1, &mut out.data[p * np..(p + 1) * np]);
            }
            return;
        }
    }
    if b.rs == 1 {
        // A transposed view (a weight `W` read as `W^T`): column j is contiguous, so it
        // converts into pairs with vector loads, then goes to column j of the pairs.
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `pack_contiguous_pairs` has the target features of
        // `pack_rows_pairwise`, present for the reason given there (a scope exists only
        // where `available()` detected them); it reads and writes only inside the slices
        // passed, which are bounds-checked here.
        unsafe {
            let mut col = vec![0u32; kp];
            for j in 0..n {
                pack_contiguous_pairs(&b.data[j * b.cs..][..k], &mut col);
                for (p, w) in col.iter().enumerate() {
                    out.data[p * np + j] = *w;
                }
            }
            return;
        }
    }
    let at = |i: usize, j: usize| b.data[i * b.rs + j * b.cs];
    for p in 0..kp {
        let row = &mut out.data[p * np..p * np + n];
        for (j, w) in row.iter_mut().enumerate() {
            let hi = if 2 * p + 1 < k { at(2 * p + 1, j) } else { 0.0 };
            *w = pair(at(2 * p, j), hi);
        }
    }
}

/// Packs `A` into `buf`; row-major `A` keeps rows of pairs (`[m][kp]`), column-major `A`
/// (a transposed view) pairs of rows (`[kp][m]`), so that both pack with vector loads.
fn pack_a<'b>(m: usize, k: usize, a: MatRef<'_, f32>, buf: &'b mut Vec<u32>) -> PackedA<'b> {
    let kp = k.div_ceil(2);
    // Every word is written below (no padding in `A`).
    buf.resize(m * kp, 0);
    #[cfg(target_arch = "x86_64")]
    {
        if a.cs == 1 {
            // SAFETY: `pack_contiguous_pairs` needs `avx512f,avx512bw,avx512bf16`;
            // `pack_a` is called only from `gemm_in_scope` with a scope present, and a
            // scope exists only where `available()` detected them. Its accesses stay in
            // the slices passed, which are bounds-checked here.
            unsafe {
                for i in 0..m {
                    pack_contiguous_pairs(&a.data[i * a.rs..][..k], &mut buf[i * kp..(i + 1) * kp]);
                }
            }
            return PackedA {
                kp,
                rs: kp,
                ps: 1,
                data: buf,
            };
        }
        if a.rs == 1 {
            // Rows 2p and 2p + 1 of the stored matrix are columns 2p and 2p + 1 of `A`.
            // SAFETY: `pack_rows_pairwise` has the same three target features, present
            // for the same reason (only reached with a scope, created only where
            // `available()` detected them); its accesses stay in the checked slices.
            unsafe {
                for p in 0..kp {
                    let r0 = &a.data[2 * p * a.cs..][..m];
                    let r1 = (2 * p + 1 < k).then(|| &a.data[(2 * p + 1) * a.cs..][..m]);
                    pack_rows_pairwise(r0, r1, &mut buf[p * m..(p + 1) * m]);
                }
            }
            return PackedA {
                kp,
                rs: 1,
                ps: m,
                data: buf,
            };
        }
    }
    let at = |i: usize, p: usize| a.data[i * a.rs + p * a.cs];
    for i in 0..m {
        for p in 0..kp {
            let hi = if 2 * p + 1 < k { at(i, 2 * p + 1) } else { 0.0 };
            buf[i * kp + p] = pair(at(i, 2 * p), hi);
        }
    }
    PackedA {
        kp,
        rs: kp,
        ps: 1,
        data: buf,
    }
}

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// Lane masks of the first `n` of 16 lanes.
#[cfg(target_arch = "x86_64")]
fn lanes(n: usize) -> u16 {
    if n >= 16 {
        u16::MAX
    } else {
        (1u16 << n) - 1
    }
}

/// Words `(r0[j], r1[j])` (zero for a missing `r1`) for every `j`, into `out`
/// (`out.len() >= r0.len()`; the words past `r0.len()` up to a multiple of 16 are zero).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
fn pack_rows_pairwise(r0: &[f32], r1: Option<&[f32]>, out: &mut [u32]) {
    // Word j = bf16 lane 2j (from r0) and lane 2j + 1 (from r1) of the interleave.
    let idx: [u16; 32] =
        std::array::from_fn(|l| if l % 2 == 0 { l / 2 } else { 16 + l / 2 } as u16);
    // SAFETY: `idx` is 64 bytes.
    let idx = unsafe { _mm512_loadu_si512(idx.as_ptr().cast()) };
    let n = r0.len();
    let mut j = 0;
    while j < n {
        let w = (n - j).min(16);
        let mask = lanes(w);
        // SAFETY: masked loads touch only the first `w` lanes, all inside the slices;
        // the store writes `w` words inside `out` (checked by the slice).
        unsafe {
            let lo = _mm512_maskz_loadu_ps(mask, r0[j..j + w].as_ptr());
            let hi = match r1 {
                Some(r1) => _mm512_maskz_loadu_ps(mask, r1[j..j + w].as_ptr()),
                None => _mm512_setzero_ps(),
            };
            let bf: __m512i = std::mem::transmute(_mm512_cvtne2ps_pbh(hi, lo));
            let words = _mm512_permutexvar_epi16(idx, bf);
            _mm512_mask_storeu_epi32(out[j..j + w].as_mut_ptr().cast(), mask, words);
        }
        j += w;
    }
}

/// Words `(x[2p], x[2p + 1])` (zero past the end) for every pair `p`, into `out`
/// (`out.len() = ceil(x.len() / 2)`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
fn pack_contiguous_pairs(x: &[f32], out: &mut [u32]) {
    let k = x.len();
    let mut q = 0;
    while q < k {
        let w_lo = (k - q).min(16);
        let w_hi = (k - q).saturating_sub(16).min(16);
        let words = (w_lo + w_hi).div_ceil(2);
        // SAFETY: masked loads touch only lanes inside `x`; the store writes `words`
        // words inside `out` (checked by the slice).
        unsafe {
            let lo = _mm512_maskz_loadu_ps(lanes(w_lo), x[q..q + w_lo].as_ptr());
            let hi = _mm512_maskz_loadu_ps(lanes(w_hi), x[q + w_lo..q + w_lo + w_hi].as_ptr());
            // The low 16 bf16 lanes come from `lo`: word p = (x[2p], x[2p + 1]).
            let bf: __m512i = std::mem::transmute(_mm512_cvtne2ps_pbh(hi, lo));
            let dst = &mut out[q / 2..q / 2 + words];
            _mm512_mask_storeu_epi32(dst.as_mut_ptr().cast(), lanes(words), bf);
        }
        q += 32;
    }
}

/// `C <- alpha A B + beta C` from packed operands.
fn product(m: usize, n: usize, alpha: f32, a: &PackedA<'_>, b: &PackedB, beta: f32, c: &mut [f32]) {
    debug_assert_eq!(a.kp, b.kp);
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `product_avx512` needs `avx512f,avx512bw,avx512bf16`; `product` is called
    // only from `gemm_in_scope` with a scope present, and `with_bf16` creates one only
    // where `available()` detected the three. Every access it makes to `a`, `b` and `c`
    // goes through checked slices (its vector loads and stores take pointers from
    // slices of exactly the lanes they touch).
    unsafe {
        product_avx512(m, n, alpha, a, b, beta, c)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (m, n, alpha, a, b, beta, c);
        unreachable!("the bf16 path exists only on x86_64");
    }
}

/// Rows per block of `C`.
#[cfg(target_arch = "x86_64")]
const MR: usize = 8;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
fn product_avx512(
    m: usize,
    n: usize,
    alpha: f32,
    a: &PackedA<'_>,
    b: &PackedB,
    beta: f32,
    c: &mut [f32],
) {
    let mut j = 0;
    while j < b.np {
        let two = j + 32 <= b.np;
        let mut i = 0;
        while i < m {
            let rows = (m - i).min(MR);
            macro_rules! go {
                ($($r:literal),*) => {
                    match (rows, two) {
                        $(($r, true) => block::<$r, 2>(n, alpha, a, b, beta, c, i, j),
                          ($r, false) => block::<$r, 1>(n, alpha, a, b, beta, c, i, j),)*
                        _ => unreachable!(),
                    }
                };
            }
            go!(1, 2, 3, 4, 5, 6, 7, 8);
            i += rows;
        }
        j += if two { 32 } else { 16 };
    }
}

/// Rows `i0 .. i0 + R`, columns `j0 .. j0 + 16 Q` of `C` (columns past `n` are skipped).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
#[inline]
#[allow(clippy::too_many_arguments)]
fn block<const R: usize, const Q: usize>(
    n: usize,
    alpha: f32,
    a: &PackedA<'_>,
    b: &PackedB,
    beta: f32,
    c: &mut [f32],
    i0: usize,
    j0: usize,
) {
    let mut acc = [[_mm512_setzero_ps(); Q]; R];
    for p in 0..b.kp {
        let brow = &b.data[p * b.np + j0..p * b.np + j0 + 16 * Q];
        let mut bv = [_mm512_setzero_si512(); Q];
        for (q, v) in bv.iter_mut().enumerate() {
            // SAFETY: `brow` holds 16 Q words, so 16 from `16 q` are inside it.
            *v = unsafe { _mm512_loadu_si512(brow[16 * q..16 * q + 16].as_ptr().cast()) };
        }
        for (r, row) in acc.iter_mut().enumerate() {
            let av = _mm512_set1_epi32(a.data[(i0 + r) * a.rs + p * a.ps] as i32);
            for (q, x) in row.iter_mut().enumerate() {
                // SAFETY: reinterpretations between 512-bit vectors of the same size.
                *x = unsafe {
                    _mm512_dpbf16_ps(
                        *x,
                        std::mem::transmute::<__m512i, __m512bh>(av),
                        std::mem::transmute::<__m512i, __m512bh>(bv[q]),
                    )
                };
            }
        }
    }
    let va = _mm512_set1_ps(alpha);
    let vb = _mm512_set1_ps(beta);
    for (r, row) in acc.iter().enumerate() {
        for (q, x) in row.iter().enumerate() {
            let col = j0 + 16 * q;
            if col >= n {
                continue;
            }
            let w = (n - col).min(16);
            let mask = lanes(w);
            let dst = &mut c[(i0 + r) * n + col..(i0 + r) * n + col + w];
            let mut v = if alpha == 1.0 {
                *x
            } else {
                _mm512_mul_ps(va, *x)
            };
            // SAFETY: masked loads and stores touch only the first `w` lanes, inside `dst`.
            unsafe {
                if beta != 0.0 {
                    v = _mm512_fmadd_ps(vb, _mm512_maskz_loadu_ps(mask, dst.as_ptr()), v);
                }
                _mm512_mask_storeu_ps(dst.as_mut_ptr(), mask, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gemm::gemm;

    /// Splitmix-style deterministic values in [-1, 1).
    fn values(n: usize, seed: u64) -> Vec<f32> {
        let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
            })
            .collect()
    }

    /// Products `m x k x n`: odd and even sizes, a GRU step's (4 rows), the layers'.
    const SHAPES: [(usize, usize, usize); 9] = [
        (1, 1, 1),
        (4, 128, 384),
        (4, 384, 128),
        (7, 33, 17),
        (16, 64, 64),
        (128, 60, 128),
        (384, 128, 128),
        (9, 2, 40),
        (33, 31, 47),
    ];

    #[test]
    fn rounding_is_to_nearest_even_and_keeps_specials() {
        assert_eq!(from_bf16(to_bf16(1.0)), 1.0);
        assert_eq!(from_bf16(to_bf16(-2.5)), -2.5);
        // 1 + 2^-8 is halfway between 1 and 1 + 2^-7: ties go to the even mantissa (1).
        assert_eq!(from_bf16(to_bf16(1.0 + 2f32.powi(-8))), 1.0);
        // 1 + 3 * 2^-8 is halfway between 1 + 2^-7 and 1 + 2^-6: to 1 + 2^-6.
        assert_eq!(
            from_bf16(to_bf16(1.0 + 3.0 * 2f32.powi(-8))),
            1.0 + 2f32.powi(-6)
        );
        assert!(from_bf16(to_bf16(f32::NAN)).is_nan());
        assert_eq!(from_bf16(to_bf16(f32::INFINITY)), f32::INFINITY);
        assert_eq!(from_bf16(to_bf16(1e-40)), 0.0);
        for x in values(1000, 3) {
            let y = from_bf16(to_bf16(x * 100.0));
            assert!((y - x * 100.0).abs() <= (x * 100.0).abs() * 2f32.powi(-8));
        }
    }

    /// `gemm` inside a scope against an `f64` product, for every stride pattern and odd
    /// and even sizes: the norm-wise relative error within 1e-2 (issue 22's bound), and
    /// each element within the bf16 rounding bound of its terms.
    #[test]
    fn bf16_products_are_within_1e2_of_f64() {
        if !available() {
            eprintln!("skipped: {}", describe());
            return;
        }
        let params = values(64 * 200, 11);
        for &(m, k, n) in &SHAPES {
            for (ta, tb, b_in_params) in [
                (false, false, false),
                (true, false, false),
                (false, true, true),
                (false, false, true),
                (true, true, false),
            ] {
                let a_data = values(m * k, (m * 31 + k) as u64);
                let own_b = values(k * n, (k * 17 + n) as u64);
                let b_data: &[f32] = if b_in_params && k * n <= params.len() {
                    &params[..k * n]
                } else {
                    &own_b
                };
                let a = if ta {
                    MatRef::rows_t(&a_data, m)
                } else {
                    MatRef::rows(&a_data, k)
                };
                let b = if tb {
                    MatRef::rows_t(b_data, k)
                } else {
                    MatRef::rows(b_data, n)
                };
                let at = |i: usize, p: usize| a.data[i * a.rs + p * a.cs] as f64;
                let bt = |p: usize, j: usize| b.data[p * b.rs + j * b.cs] as f64;
                let c0 = values(m * n, 5);
                for (alpha, beta) in [(1.0f32, 0.0f32), (1.0, 1.0), (0.5, -2.0)] {
                    let mut c = c0.clone();
                    with_bf16(&params, || gemm(m, k, n, alpha, a, b, beta, &mut c));
                    let (mut err, mut norm) = (0.0f64, 0.0f64);
                    for i in 0..m {
                        for j in 0..n {
                            let dot: f64 = (0..k).map(|p| at(i, p) * bt(p, j)).sum();
                            let abs: f64 = (0..k).map(|p| (at(i, p) * bt(p, j)).abs()).sum();
                            let want = alpha as f64 * dot + beta as f64 * c0[i * n + j] as f64;
                            let got = c[i * n + j] as f64;
                            let bound = alpha.abs() as f64 * abs * 2.0 * 2f64.powi(-8)
                                + 1e-5 * (1.0 + want.abs());
                            assert!(
                                (got - want).abs() <= bound,
                                "{m}x{k}x{n} ta={ta} tb={tb} ({i},{j}): {got} vs {want}"
                            );
                            err += (got - want).powi(2);
                            norm += want * want;
                        }
                    }
                    let rel = (err / norm.max(1e-300)).sqrt();
                    assert!(
                        rel < 1e-2,
                        "{m}x{k}x{n} ta={ta} tb={tb}: relative error {rel}"
                    );
                }
            }
        }
    }

    /// Scratch reused across products of other shapes in one scope gives the bits a
    /// fresh scope gives (no stale words of an earlier, larger product).
    #[test]
    fn reused_scratch_gives_the_bits_of_a_fresh_scope() {
        if !available() {
            return;
        }
        let params = values(1, 1);
        // Larger and smaller products in turn, so a reused buffer holds stale words.
        let shapes = [
            SHAPES[8], SHAPES[1], SHAPES[0], SHAPES[3], SHAPES[7], SHAPES[6],
        ];
        let run = |m: usize, k: usize, n: usize, ta: bool| {
            let a_data = values(m * k, (m + k) as u64);
            let b_data = values(k * n, (k + n) as u64);
            let a = if ta {
                MatRef::rows_t(&a_data, m)
            } else {
                MatRef::rows(&a_data, k)
            };
            let mut c = vec![0.0; m * n];
            gemm(m, k, n, 1.0, a, MatRef::rows(&b_data, n), 0.0, &mut c);
            c
        };
        let fresh: Vec<Vec<f32>> = shapes
            .iter()
            .flat_map(|&(m, k, n)| [false, true].map(|ta| with_bf16(&params, || run(m, k, n, ta))))
            .collect();
        let shared: Vec<Vec<f32>> = with_bf16(&params, || {
            shapes
                .iter()
                .flat_map(|&(m, k, n)| [false, true].map(|ta| run(m, k, n, ta)))
                .collect()
        });
        assert_eq!(fresh, shared);
    }

    #[test]
    fn a_weight_packed_once_is_reused_and_a_scope_restores_the_previous_mode() {
        if !available() {
            return;
        }
        assert!(!active());
        let params = values(64 * 64, 2);
        let x = values(4 * 64, 9);
        // x W^T with the weight inside the scope's parameters.
        let product = || {
            let mut y = vec![0.0; 4 * 64];
            let (a, b) = (MatRef::rows(&x, 64), MatRef::rows(&params, 64));
            gemm(4, 64, 64, 1.0, a, b, 0.0, &mut y);
            y
        };
        let (y1, y2) = with_bf16(&params, || {
            assert!(active());
            let (y1, y2) = (product(), product());
            let cached = SCOPE.with(|s| s.borrow().as_ref().map_or(0, |s| s.weights.len()));
            assert_eq!(cached, 1);
            (y1, y2)
        });
        assert_eq!(y1, y2);
        assert!(!active());
        // Outside a scope the product is plain f32 again.
        let y3 = product();
        assert_ne!(y1, y3);
    }

    #[test]
    fn a_panicking_scope_leaves_the_thread_in_f32() {
        let params = vec![1.0f32; 4];
        let r = std::panic::catch_unwind(|| with_bf16(&params, || panic!("inside")));
        assert!(r.is_err());
        assert!(!active());
    }
}
