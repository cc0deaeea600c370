//! `reppo bench ...`: measurements, never assertions.

use anyhow::{bail, Result};
use clap::Subcommand;

/// Benchmark subcommands.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// The network engine, 1 thread: W1 = one PPO minibatch of 32 sequences x 16 steps
    /// (forward, backward through time, Adam), W2 = one inference step for 16 envs.
    Nn {
        /// W1 repetitions.
        #[arg(long, default_value_t = 30)]
        w1_iters: usize,
        /// W2 repetitions.
        #[arg(long, default_value_t = 300)]
        w2_iters: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// End-to-end training throughput (env steps per second, rollout + learning) for
    /// each method with the paper's settings, or for one recipe.
    Train(crate::bench_train::TrainBench),
}

/// Runs a bench subcommand.
pub fn run(cmd: BenchCommand) -> Result<()> {
    match cmd {
        BenchCommand::Nn {
            w1_iters,
            w2_iters,
            json,
        } => {
            if w1_iters == 0 || w2_iters == 0 {
                bail!("--w1-iters and --w2-iters must be >= 1");
            }
            let r = reppo_nn::bench::bench_all(w1_iters, w2_iters);
            if json {
                println!("{}", serde_json::to_string(&r)?);
            } else {
                println!(
                    "W1 (32 x 16 minibatch, fwd + BPTT + Adam): {:.2} ms  ({:.0} MFLOP, {:.1} GFLOP/s)",
                    r.w1_ms,
                    r.w1.flops as f64 / 1e6,
                    r.w1.gflops
                );
                println!(
                    "W2 (16-env inference step):               {:.1} us  ({:.2} MFLOP, {:.1} GFLOP/s)",
                    r.w2_us,
                    r.w2.flops as f64 / 1e6,
                    r.w2.gflops
                );
                println!("parameters: {}", r.num_params);
                if let Some(peak) = r.fma_peak_gflops {
                    println!(
                        "one core's FMA peak (measured): {peak:.1} GFLOP/s; W1 at {:.0}% of it, W2 at {:.0}%",
                        100.0 * r.w1.gflops / peak,
                        100.0 * r.w2.gflops / peak
                    );
                }
            }
        }
        BenchCommand::Train(b) => crate::bench_train::run(b)?,
    }
    Ok(())
}
