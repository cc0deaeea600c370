//! Single-threaded timing of the two workloads that matter, on the paper's re-ppo network.
//!
//! * W1: one PPO minibatch of 32 sequences x 16 steps: `forward_seq`, `backward_seq` (full
//!   BPTT), gradient clipping and one Adam step.
//! * W2: one inference `step` for 16 environments.
//! * The peak they are measured against: one core's FMA rate, measured
//!   ([`fma_peak_gflops`]), since a VM does not report the clock a peak would be
//!   computed from.
//!
//! `matrixmultiply` is built without its `threading` feature, so everything runs on the
//! calling thread.

use crate::adam::{clip_grad_norm, Adam};
use crate::config::NetConfig;
use crate::model::{ActorCritic, SeqCache, StepWorkspace};
use serde::Serialize;
use std::hint::black_box;
use std::time::Instant;

/// Sequence length of the W1 minibatch.
pub const W1_SEQ_LEN: usize = 16;
/// Sequences in the W1 minibatch.
pub const W1_SEQS: usize = 32;
/// Environments in the W2 inference step.
pub const W2_ENVS: usize = 16;

/// One workload's timing.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Timing {
    /// Iterations timed (after warm-up).
    pub iters: usize,
    /// Median seconds per iteration.
    pub median_s: f64,
    /// Fastest iteration, seconds.
    pub min_s: f64,
    /// Matrix-product floating-point operations per iteration (2 m n k summed).
    pub flops: u64,
    /// `flops / median_s / 1e9`.
    pub gflops: f64,
}

/// Both workloads.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NnBench {
    /// W1 median, milliseconds.
    pub w1_ms: f64,
    /// W2 median, microseconds.
    pub w2_us: f64,
    /// W1 details.
    pub w1: Timing,
    /// W2 details.
    pub w2: Timing,
    /// Parameters of the benchmarked network.
    pub num_params: usize,
    /// One core's measured `f32` FMA rate, GFLOP/s ([`fma_peak_gflops`]; absent where
    /// it cannot be measured).
    pub fma_peak_gflops: Option<f64>,
}

/// Independent FMA chains of eight lanes in [`fma_peak_gflops`]: more than the FMA pipes
/// times their latency on current x86 cores (2 x 4 on Zen 3 and 4, 2 x 4 on Intel's).
const PEAK_CHAINS: usize = 12;

/// One core's `f32` fused multiply-add rate in GFLOP/s, measured: [`PEAK_CHAINS`]
/// independent chains of 8-lane FMAs for about `seconds` (the best of five slices), 2
/// FLOP per lane. The ceiling the products' GFLOP/s are compared with (BENCHMARKS.md's
/// accounting). `None` where the CPU has no AVX2 and FMA (or is not x86-64).
pub fn fma_peak_gflops(seconds: f64) -> Option<f64> {
    #[cfg(target_arch = "x86_64")]
    {
        if !(std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma"))
        {
            return None;
        }
        let flop_per_iter = (PEAK_CHAINS * 8 * 2) as f64;
        // Size a slice from a short calibration run.
        let t0 = Instant::now();
        // SAFETY: `fma_chains` is compiled for `avx2,fma` and touches no memory but its
        // registers; both features were detected at the top of this block.
        black_box(unsafe { fma_chains(100_000) });
        let per_iter = t0.elapsed().as_secs_f64().max(1e-9) / 100_000.0;
        let iters = ((seconds / 5.0 / per_iter) as usize).max(1000);
        let best = (0..5)
            .map(|_| {
                let t = Instant::now();
                // SAFETY: the same call with another count: `avx2` and `fma` were
                // detected at the top of this block, and no memory is touched.
                black_box(unsafe { fma_chains(iters) });
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min);
        Some(iters as f64 * flop_per_iter / best.max(1e-12) / 1e9)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = seconds;
        None
    }
}

/// `iters` rounds of one FMA on each lane of each chain (compiled for FMA, so `mul_add`
/// is one instruction and each chain one vector register).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn fma_chains(iters: usize) -> f32 {
    let mut acc = [[0.0f32; 8]; PEAK_CHAINS];
    let (x, y) = (black_box(0.999f32), black_box(0.001f32));
    for _ in 0..iters {
        for chain in acc.iter_mut() {
            for lane in chain.iter_mut() {
                *lane = lane.mul_add(x, y);
            }
        }
    }
    acc.iter().flatten().sum()
}

fn time(iters: usize, flops: u64, mut f: impl FnMut()) -> Timing {
    let warm = (iters / 10).max(3);
    for _ in 0..warm {
        f();
    }
    let mut ts: Vec<f64> = (0..iters.max(1))
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    let median_s = ts[ts.len() / 2];
    Timing {
        iters: ts.len(),
        median_s,
        min_s: ts[0],
        flops,
        gflops: flops as f64 / median_s / 1e9,
    }
}

/// Deterministic pseudo-random inputs in [-1, 1) (a tiny LCG: no need for quality here).
fn inputs(n: usize, seed: u64) -> Vec<f32> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        })
        .collect()
}

/// Times W1 over `iters` minibatches.
pub fn bench_w1(iters: usize) -> Timing {
    let mut net = ActorCritic::<f32>::new(&NetConfig::default(), 0).expect("default config");
    let (t, b, hs, a) = (W1_SEQ_LEN, W1_SEQS, net.hidden_size(), net.action_dim());
    let n = t * b;
    let obs = inputs(n * net.obs_dim(), 1);
    let h0 = inputs(b * hs, 2);
    let mut starts = vec![0.0f32; n];
    starts[5 * b + 3] = 1.0;
    let d_mean = inputs(n * a, 3);
    let d_value = inputs(n, 4);
    let d_log_std = vec![0.1f32; a];
    let mut grads = vec![0.0f32; net.num_params()];
    let mut cache = SeqCache::default();
    let mut adam = Adam::<f32>::new(net.num_params(), 1e-4);
    let flops = net.forward_flops(n) + net.backward_flops(n);
    time(iters, flops, || {
        net.forward_seq(&obs, &h0, &starts, t, b, &mut cache);
        grads.fill(0.0);
        net.backward_seq(&mut cache, &d_mean, &d_value, &d_log_std, &mut grads);
        clip_grad_norm(&mut grads, 0.5);
        adam.step(net.params_mut(), &grads);
        black_box(&grads);
    })
}

/// Times W2 over `iters` inference steps.
pub fn bench_w2(iters: usize) -> Timing {
    let net = ActorCritic::<f32>::new(&NetConfig::default(), 0).expect("default config");
    let (b, hs, a) = (W2_ENVS, net.hidden_size(), net.action_dim());
    let obs = inputs(b * net.obs_dim(), 5);
    let mut h = vec![0.0f32; b * hs];
    let (mut mean, mut value) = (vec![0.0f32; b * a], vec![0.0f32; b]);
    let mut ws = StepWorkspace::default();
    let flops = net.forward_flops(b);
    time(iters, flops, || {
        net.step(&obs, &mut h, b, &mut mean, &mut value, &mut ws);
        black_box(&mean);
    })
}

/// Runs both workloads (`w1_iters` minibatches, `w2_iters` steps).
pub fn bench_all(w1_iters: usize, w2_iters: usize) -> NnBench {
    let w1 = bench_w1(w1_iters);
    let w2 = bench_w2(w2_iters);
    let num_params = ActorCritic::<f32>::new(&NetConfig::default(), 0)
        .expect("default config")
        .num_params();
    NnBench {
        w1_ms: w1.median_s * 1e3,
        w2_us: w2.median_s * 1e6,
        w1,
        w2,
        num_params,
        fma_peak_gflops: fma_peak_gflops(0.2),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn bench_runs_and_counts_flops() {
        let r = super::bench_all(2, 5);
        assert!(r.w1_ms > 0.0 && r.w2_us > 0.0);
        // Forward per row of the re-ppo net: 2 * 147_648 MACs.
        assert_eq!(r.w2.flops, 16 * 2 * 147_648);
        assert_eq!(r.num_params, 149_061);
    }

    #[test]
    fn the_fma_peak_is_a_rate_where_the_cpu_has_fma() {
        match super::fma_peak_gflops(0.01) {
            // Any working x86-64 core with FMA does more than 1 GFLOP/s; none does 10,000.
            Some(g) => assert!(g > 1.0 && g < 10_000.0, "{g}"),
            None => eprintln!("no AVX2 + FMA here: no peak measured"),
        }
    }
}
