//! The simulator's one random number generator, named and pinned so seeded results
//! never change under a dependency upgrade.

use rand::RngCore;

/// PCG-64 (MCG variant) from `rand_pcg` 0.9, pinned in the workspace.
pub type SimRng = rand_pcg::Pcg64Mcg;

/// Uniform draw in `[lo, hi)`; returns `lo` when the range is empty.
#[inline]
pub fn uniform(rng: &mut SimRng, lo: f32, hi: f32) -> f32 {
    // Built from a 24-bit integer so the value is exactly reproducible and never `hi`.
    let u = (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0);
    lo + (hi - lo) * u
}

/// Mixes a base seed and a stream index into an independent seed (SplitMix64), so env
/// `i` of a vector env and episode `k` of an evaluation get unrelated streams.
#[inline]
pub fn derive_seed(base: u64, stream: u64) -> u64 {
    let mut z = base ^ stream.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One standard normal draw by the Box-Muller transform's cosine branch (rand 0.9 has no
/// normal distribution without `rand_distr`; `reppo_nn::init::standard_normal` is the
/// same construction in f64). Every call consumes exactly two draws.
#[inline]
pub fn standard_normal(rng: &mut SimRng) -> f32 {
    // u1 in (0, 1] so that ln(u1) is finite.
    let u1 = 1.0 - uniform(rng, 0.0, 1.0);
    let u2 = uniform(rng, 0.0, 1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
}
