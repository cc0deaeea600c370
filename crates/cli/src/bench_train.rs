//! `reppo bench train`: end-to-end training throughput, and with `--phases` the accounting
//! of where an update's time goes (BENCHMARKS.md, issue 22).

use crate::util::check_range;
use anyhow::Result;
use reppo_ppo::{ComputeCount, Learner, Method, PhaseTimes, TrainConfig};
use reppo_run::TrainOptions;
use reppo_sim::{ScenarioKind, SimConfig};

/// What `reppo bench train` was asked.
#[derive(clap::Args)]
pub struct TrainBench {
    // The world's name; the help lists the registry.
    #[arg(long, default_value = "a", help = crate::help::env_scenario("default a"))]
    pub scenario: String,
    /// Steps per method.
    #[arg(long, default_value_t = 20480)]
    pub steps: u64,
    /// Threads.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Only this method (default: all four with the paper's settings, or the recipe's own).
    #[arg(long)]
    pub method: Option<String>,
    // The help lists the built-in recipes.
    #[arg(long, help = crate::help::recipe_short("Train under this recipe instead of the paper's settings"))]
    pub recipe: Option<String>,
    /// Arithmetic of the learner's products: f32 (default) or bf16.
    #[arg(long)]
    pub precision: Option<String>,
    /// Also print where each update's time went (rollout inference, env step, GAE,
    /// the epochs' phases), their FLOPs and rates.
    #[arg(long)]
    pub phases: bool,
    /// Print JSON lines.
    #[arg(long)]
    pub json: bool,
}

/// The configs to time: with a recipe (or a precision), the recipe's method (or
/// `--method`) under it;
/// without, each method with the paper's settings.
fn configs(b: &TrainBench) -> Result<Vec<TrainConfig>> {
    let kind = ScenarioKind::parse(&b.scenario)?;
    if b.recipe.is_some() || b.precision.is_some() {
        let options = TrainOptions {
            scenario: Some(b.scenario.clone()),
            method: b.method.clone(),
            recipe: b.recipe.clone(),
            precision: b.precision.clone(),
            steps: Some(b.steps),
            threads: Some(b.threads),
            eval_episodes: Some(0),
            ..TrainOptions::default()
        };
        return Ok(vec![options.resolve(None)?]);
    }
    let methods = match &b.method {
        Some(m) => vec![Method::parse(m)?],
        None => Method::ALL.to_vec(),
    };
    Ok(methods
        .into_iter()
        .map(|m| TrainConfig {
            method: m,
            total_steps: b.steps,
            threads: b.threads,
            eval_episodes: 0,
            sim: SimConfig::for_scenario(kind),
            ..TrainConfig::default()
        })
        .collect())
}

/// FLOPs of one update's matrix products: the rollout's inference steps (one per step
/// and one after the rollout, bootstraps of truncated episodes not counted) and the
/// epochs' forward and backward passes ([`ComputeCount`]'s accounting).
fn update_flops(t: &Learner) -> Result<(u64, u64)> {
    let c = ComputeCount::of(t.config())?.per_update();
    Ok((c.inference_flops, c.learn_flops))
}

/// Runs `reppo bench train`.
pub fn run(b: TrainBench) -> Result<()> {
    check_range("--threads", b.threads, 1, 1024)?;
    // The products' own share of the shards' time (a few nanoseconds per product).
    reppo_nn::product_clock::run(b.phases);
    for cfg in configs(&b)? {
        let (m, kind) = (cfg.method, cfg.sim.scenario);
        // The learner alone: what training costs without the run folder's files.
        let mut t = Learner::new(cfg)?;
        let t0 = std::time::Instant::now();
        while !t.finished() {
            t.update()?;
        }
        let secs = t0.elapsed().as_secs_f64();
        let sps = t.global_step() as f64 / secs;
        let times = *t.phase_times();
        let (fi, fl) = update_flops(&t)?;
        if b.json {
            let mut j = serde_json::json!({"method": m.name(), "scenario": kind.name(), "threads": b.threads, "steps": t.global_step(), "seconds": secs, "steps_per_second": sps, "arithmetic": t.arithmetic()});
            if b.phases {
                j["phases_ms_per_update"] = phases_json(&times);
                j["flops_per_update"] = serde_json::json!({"inference": fi, "learn": fl});
                let products = |time, flops: u64| {
                    serde_json::json!({
                        "thread_ms": per_update_ms(time, &times),
                        "flops": flops / times.updates.max(1),
                    })
                };
                j["products_per_update"] = serde_json::json!({
                    "inference": products(times.inference_products, times.inference_product_flops),
                    "shards": products(times.shard_products, times.shard_product_flops),
                });
                let (shared, alone) = t.pool_job_modes();
                j["learner_pool_jobs"] = serde_json::json!({"shared": shared, "alone": alone});
            }
            println!("{j}");
            continue;
        }
        println!(
            "{:<10} scenario {}: {:>8.0} env steps/s ({} steps in {:.1} s, {} threads, {})",
            m.label(),
            kind,
            sps,
            t.global_step(),
            secs,
            b.threads,
            t.arithmetic()
        );
        if b.phases {
            print_phases(&times, fi, fl, &t);
        }
    }
    Ok(())
}

fn per_update_ms(d: std::time::Duration, t: &PhaseTimes) -> f64 {
    d.as_secs_f64() * 1e3 / t.updates.max(1) as f64
}

fn phases_json(t: &PhaseTimes) -> serde_json::Value {
    let mut j = serde_json::Map::new();
    for (name, d) in t.named() {
        j.insert(name.into(), per_update_ms(d, t).into());
    }
    j.insert("total".into(), per_update_ms(t.total(), t).into());
    serde_json::Value::Object(j)
}

/// The products inside a phase: their thread time against the phase's (wall time x
/// threads), and their own rate per thread against one core's peak, which is what the
/// kernels can be held to (the rest of the shards is activations, the GRU's gates,
/// losses and copies; of the inference, the same for one step).
fn print_products(
    t: &PhaseTimes,
    time: std::time::Duration,
    flops: u64,
    phase: std::time::Duration,
    threads: usize,
    peak: Option<f64>,
) {
    let thread_s = time.as_secs_f64();
    let share = thread_s / (phase.as_secs_f64() * threads as f64).max(1e-12);
    let g = flops as f64 / thread_s.max(1e-12) / 1e9;
    let of_peak = match peak {
        Some(p) => format!(
            " ({:.0}% of one core's peak)",
            100.0 * g * threads as f64 / p
        ),
        None => String::new(),
    };
    println!(
        "    of which products  {:>9.2} ms of thread time ({:.0}% of {threads} x the phase), {:.1} MFLOP, {g:.1} GFLOP/s per thread{of_peak}",
        per_update_ms(time, t),
        100.0 * share,
        flops as f64 / t.updates.max(1) as f64 / 1e6,
    );
}

fn print_phases(t: &PhaseTimes, inference_flops: u64, learn_flops: u64, l: &Learner) {
    let total = t.total().as_secs_f64().max(1e-12);
    let p = &l.config().ppo;
    println!(
        "  per update ({} updates; {} envs x {} steps, {} epochs, {} minibatches of {} shards):",
        t.updates,
        p.num_envs,
        p.num_steps,
        p.update_epochs,
        t.minibatches / t.updates.max(1),
        p.grad_shards
    );
    // The ceiling: one core's measured FMA rate times the threads the learner ran on.
    let peak = reppo_nn::bench::fma_peak_gflops(0.2).map(|g| g * l.threads() as f64);
    let rate = |flops: u64, d: std::time::Duration| {
        let s = d.as_secs_f64() / t.updates.max(1) as f64;
        let g = flops as f64 / s.max(1e-12) / 1e9;
        match peak {
            Some(p) => format!("{g:>6.1} GFLOP/s ({:.0}% of the peak)", 100.0 * g / p),
            None => format!("{g:>6.1} GFLOP/s"),
        }
    };
    for (name, d) in t.named() {
        let extra = match name {
            "rollout: inference" => {
                format!(
                    "{:>8.1} MFLOP {}",
                    inference_flops as f64 / 1e6,
                    rate(inference_flops, d)
                )
            }
            "learn: shards fwd+bwd" => {
                format!(
                    "{:>8.1} MFLOP {}",
                    learn_flops as f64 / 1e6,
                    rate(learn_flops, d)
                )
            }
            _ => String::new(),
        };
        println!(
            "  {:<22} {:>9.2} ms {:>5.1}% {extra}",
            name,
            per_update_ms(d, t),
            100.0 * d.as_secs_f64() / total
        );
        let products = match name {
            "rollout: inference" => Some((t.inference_products, t.inference_product_flops)),
            "learn: shards fwd+bwd" => Some((t.shard_products, t.shard_product_flops)),
            _ => None,
        };
        if let Some((time, flops)) = products.filter(|p| p.0 > std::time::Duration::ZERO) {
            print_products(t, time, flops, d, l.threads(), peak);
        }
    }
    println!(
        "  {:<22} {:>9.2} ms (rollout {:.2}, GAE {:.2}, learn {:.2})",
        "total",
        per_update_ms(t.total(), t),
        per_update_ms(t.rollout(), t),
        per_update_ms(t.gae, t),
        per_update_ms(t.learn(), t)
    );
    if let Some(p) = peak {
        println!(
            "  peak: {p:.1} GFLOP/s (one core's FMA rate, measured, x {} threads)",
            l.threads()
        );
    }
    let (shared, alone) = l.pool_job_modes();
    if shared + alone > 0 {
        println!(
            "  learner pool: {shared} of {} jobs (gradient shards, their sum, Adam) shared with the workers ({:.0}%), the rest on one thread (where the pool's tuner did not measure sharing more than 5% faster)",
            shared + alone,
            100.0 * shared as f64 / (shared + alone) as f64
        );
    }
}
