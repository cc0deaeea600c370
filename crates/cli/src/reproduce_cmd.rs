//! `reppo reproduce`: the paper's section 4 with one command.

use anyhow::Result;
use clap::Args;
use reppo_lab::{grid, GridOptions, RunInfo};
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
    let cfg = GridOptions {
        seeds: Some(a.seeds),
        jobs: a.jobs,
        quick: a.quick,
        scale: a.scale,
        eval_episodes: a.eval_episodes,
        num_steps: a.num_steps,
        ..GridOptions::default()
    }
    .reproduce()
    .map_err(crate::util::grid_flag_error)?;
    reppo_lab::options::pin_reproduce(&a.out, &cfg)?;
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
    let grid = reppo_lab::Grid::Reproduce(cfg);
    grid.run_local(&a.out, |line| eprintln!("{line}"))?;
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let info = RunInfo {
        command,
        cores,
        wall_seconds: t0.elapsed().as_secs_f64(),
    };
    grid.report(&a.out, &info)?;
    eprintln!(
        "wrote {} in {}",
        a.out.join("REPORT.md").display(),
        reppo_lab::grid::fmt_duration(info.wall_seconds)
    );
    Ok(())
}
