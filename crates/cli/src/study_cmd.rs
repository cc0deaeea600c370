//! `reppo study`: where does representation enhancement matter?

use anyhow::Result;
use clap::Args;
use reppo_lab::{run_study, write_study_report, RunInfo, StudyConfig};
use std::path::PathBuf;
use std::time::Instant;

/// Options of `reppo study`.
#[derive(Args)]
pub struct StudyArgs {
    /// Output folder: runs/, baselines/, STUDY.md, study.json, figures. Rerunning skips
    /// finished runs and resumes interrupted ones.
    #[arg(long)]
    out: PathBuf,
    /// Seeds on the rungs other than the paper's worlds (default 5; --quick 3).
    #[arg(long)]
    seeds: Option<usize>,
    /// Seeds on the paper's worlds and in their reward study (default 10; --quick 3).
    #[arg(long)]
    paper_seeds: Option<usize>,
    /// Parallel runs (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// The small ladder (a, b, b-sensor-5, city), 3 seeds, a tenth of the budgets.
    #[arg(long)]
    quick: bool,
    /// Fraction of the paper's budgets (overrides --quick's 0.1).
    #[arg(long)]
    scale: Option<f64>,
    /// Evaluation episodes per model (default 100, --quick 50).
    #[arg(long)]
    eval_episodes: Option<usize>,
    /// The long-budget column's factor (default 5, --quick 3; 0 = none).
    #[arg(long)]
    long_factor: Option<f64>,
    /// Rollout steps per env per update (small values make tiny test studies).
    #[arg(long, hide = true)]
    num_steps: Option<usize>,
}

/// Runs `reppo study`.
pub fn run(a: StudyArgs) -> Result<()> {
    let t0 = Instant::now();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut cfg = if a.quick {
        StudyConfig::quick()
    } else {
        StudyConfig::default()
    };
    cfg.jobs = a.jobs.unwrap_or(cores);
    if let Some(s) = a.seeds {
        cfg.seeds = s;
    }
    if let Some(s) = a.paper_seeds {
        cfg.paper_seeds = s;
    }
    if let Some(s) = a.scale {
        cfg.scale = s;
    }
    if let Some(e) = a.eval_episodes {
        cfg.eval_episodes = e;
    }
    if let Some(f) = a.long_factor {
        cfg.long_factor = f;
    }
    if let Some(n) = a.num_steps {
        cfg.ppo.num_steps = n;
    }
    cfg.validate().map_err(|e| {
        crate::util::flag_error(
            e,
            &[
                ("seeds", "--seeds"),
                ("paper_seeds", "--paper-seeds"),
                ("jobs", "--jobs"),
                ("scale", "--scale"),
                ("eval_episodes", "--eval-episodes"),
                ("long_factor", "--long-factor"),
                ("ppo.num_steps", "--num-steps"),
            ],
        )
    })?;
    let mut fixed = cfg.clone();
    fixed.jobs = 0; // the worker count does not change results
    crate::util::pin_settings(&a.out, "study.toml", "study", &toml::to_string(&fixed)?)?;
    let main = reppo_lab::study::main_grid(&cfg);
    let (typical, most) = reppo_lab::grid::write_estimate(&cfg.runner(), &main);
    eprintln!(
        "study: {} rungs, {} runs in the main column and reward study, then the long-budget column; {} jobs -> {}",
        cfg.rungs().len(),
        main.len(),
        cfg.jobs,
        a.out.display()
    );
    eprintln!(
        "the main column writes about {:.0} MB (at most {:.0} MB)",
        typical as f64 / 1e6,
        most as f64 / 1e6
    );
    let long = run_study(&cfg, &a.out, |line| eprintln!("{line}"))?;
    let info = RunInfo {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        cores,
        wall_seconds: t0.elapsed().as_secs_f64(),
    };
    write_study_report(&a.out, &cfg, &long, &info)?;
    eprintln!(
        "wrote {} in {}",
        a.out.join("STUDY.md").display(),
        reppo_lab::grid::fmt_duration(info.wall_seconds)
    );
    Ok(())
}
