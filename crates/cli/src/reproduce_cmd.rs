//! `reppo reproduce`: the paper's section 4 with one command.

use anyhow::Result;
use clap::Args;
use reppo_lab::{grid, run_all, write_report, ReproduceConfig, RunInfo};
use std::path::PathBuf;
use std::time::Instant;

/// Options of `reppo reproduce`.
#[derive(Args)]
pub struct ReproduceArgs {
    /// Output folder: runs/, REPORT.md, results.json, figures. Rerunning skips finished
    /// runs and resumes interrupted ones.
    #[arg(long)]
    out: PathBuf,
    /// Seeds per cell.
    #[arg(long, default_value_t = 3)]
    seeds: usize,
    /// Parallel runs (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// The same grid at a tenth of the budget and 50 evaluation episodes (minutes).
    #[arg(long)]
    quick: bool,
    /// Fraction of the paper's budgets (overrides --quick's 0.1).
    #[arg(long)]
    scale: Option<f64>,
    /// Evaluation episodes per model (default 100, or 50 with --quick).
    #[arg(long)]
    eval_episodes: Option<usize>,
    /// Rollout steps per env per update (default 128; small values make tiny test grids).
    #[arg(long, hide = true)]
    num_steps: Option<usize>,
}

/// Runs `reppo reproduce`.
pub fn run(a: ReproduceArgs) -> Result<()> {
    let t0 = Instant::now();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut cfg = ReproduceConfig {
        seeds: a.seeds,
        jobs: a.jobs.unwrap_or(cores),
        scale: a.scale.unwrap_or(if a.quick { 0.1 } else { 1.0 }),
        eval_episodes: a.eval_episodes.unwrap_or(if a.quick { 50 } else { 100 }),
        ..ReproduceConfig::default()
    };
    if let Some(n) = a.num_steps {
        cfg.ppo.num_steps = n;
    }
    cfg.validate().map_err(|e| {
        crate::util::flag_error(
            e,
            &[
                ("seeds", "--seeds"),
                ("jobs", "--jobs"),
                ("scale", "--scale"),
                ("eval_episodes", "--eval-episodes"),
                ("ppo.num_steps", "--num-steps"),
            ],
        )
    })?;
    let mut fixed = cfg.clone();
    fixed.jobs = 0; // the worker count does not change results
    crate::util::pin_settings(&a.out, "reproduce.toml", "grid", &toml::to_string(&fixed)?)?;
    let runs = grid(&cfg);
    eprintln!(
        "reproduce: {} runs (A {} steps, B/City {} steps, {} seeds) on {} workers -> {}",
        runs.len(),
        cfg.budget(reppo_sim::ScenarioKind::A),
        cfg.budget(reppo_sim::ScenarioKind::B),
        cfg.seeds,
        cfg.jobs,
        a.out.display()
    );
    let (typical, most) = reppo_lab::grid::write_estimate(&cfg, &runs);
    eprintln!(
        "the grid writes about {:.0} MB under {} (at most {:.0} MB)",
        typical as f64 / 1e6,
        a.out.display(),
        most as f64 / 1e6
    );
    run_all(&cfg, &runs, &a.out, |line| eprintln!("{line}"))?;
    eprintln!("evaluating the oracle and reactive baselines");
    reppo_lab::grid::run_baselines(&cfg, &a.out)?;
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let info = RunInfo {
        command,
        cores,
        wall_seconds: t0.elapsed().as_secs_f64(),
    };
    write_report(&a.out, &cfg, &runs, &info)?;
    eprintln!(
        "wrote {} in {}",
        a.out.join("REPORT.md").display(),
        reppo_lab::grid::fmt_duration(info.wall_seconds)
    );
    Ok(())
}
