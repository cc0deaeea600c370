//! Times the GRU's per-step products of a few rows (`Q x 128 x 384` forward, `Q x 384 x
//! 128` backward), as the learner runs them: `cargo run --release -p reppo-nn --example
//! thin_products`. Prints one core's measured FMA peak, then GFLOP/s per shape through
//! `gemm` (medians of 7 rounds; products of up to 16 rows with a row-major right-hand side
//! go to `thin_gemm`, the rest to `matrixmultiply`).
use reppo_nn::gemm::{gemm, MatRef};
use std::time::Instant;

fn main() {
    match reppo_nn::bench::fma_peak_gflops(1.0) {
        Some(g) => println!("FMA peak, one thread: {g:.1} GFLOP/s"),
        None => println!("FMA peak: not measurable here (no AVX2 + FMA)"),
    }
    let shapes = [
        (1usize, 128usize, 384usize, false),
        (2, 128, 384, false),
        (4, 128, 384, false),
        (8, 128, 384, false),
        (16, 128, 384, false),
        (2, 384, 128, false),
        (4, 384, 128, false),
        (16, 384, 128, false),
        (384, 256, 128, true),
        (256, 384, 128, false),
        (64, 256, 128, true),
        (256, 64, 128, false),
        (128, 256, 60, true),
        (384, 512, 128, true),
        (512, 384, 128, false),
    ];
    for &(m, k, n, at) in &shapes {
        let a: Vec<f32> = (0..m * k)
            .map(|i| ((i * 7919) % 13) as f32 * 0.1 - 0.6)
            .collect();
        let b: Vec<f32> = (0..k * n)
            .map(|i| ((i * 104729) % 17) as f32 * 0.05 - 0.4)
            .collect();
        let mut c = vec![0.0f32; m * n];
        let flop = 2.0 * (m * k * n) as f64;
        let iters = (2e8 / flop) as usize + 1;
        let mut rounds = Vec::new();
        for _ in 0..7 {
            let t = Instant::now();
            for _ in 0..iters {
                gemm(
                    m,
                    k,
                    n,
                    1.0,
                    if at {
                        MatRef::rows_t(&a, m)
                    } else {
                        MatRef::rows(&a, k)
                    },
                    MatRef::rows(&b, n),
                    0.0,
                    &mut c,
                );
                std::hint::black_box(&mut c);
            }
            rounds.push(flop * iters as f64 / t.elapsed().as_secs_f64() / 1e9);
        }
        rounds.sort_by(|x, y| x.partial_cmp(y).unwrap());
        println!(
            "{m:>3} x {k:>3} x {n:>3} {}: {:6.1} GFLOP/s",
            if at { "A^T" } else { "   " },
            rounds[3]
        );
    }
}
