//! Single-threaded timing of the two workloads that matter, on the paper's re-ppo network.
//!
//! * W1: one PPO minibatch of 32 sequences x 16 steps: `forward_seq`, `backward_seq` (full
//!   BPTT), gradient clipping and one Adam step.
//! * W2: one inference `step` for 16 environments.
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
}
