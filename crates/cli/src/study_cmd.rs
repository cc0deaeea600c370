//! `reppo study`: where does representation enhancement matter?

use anyhow::Result;
use clap::Args;
use reppo_lab::{write_study_report_with, GridOptions, RunInfo};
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
    // The help lists the built-in recipes.
    #[arg(long, help = format!(
        "{}: the paper's four methods with the recipe's network and PPO settings (memoryless \
         ones with `<NAME>-ppo` where it is built in) and its budget, on every rung but `a`, \
         3 seeds, no reward study or long-budget column",
        crate::help::recipe_short("Train the learned methods with this recipe")
    ))]
    recipe: Option<String>,
    /// Run only these rungs (comma-separated), e.g. to run a study in chunks into one
    /// folder; the report covers the rungs run.
    #[arg(long, value_delimiter = ',')]
    rungs: Option<Vec<String>>,
    /// With --recipe: only these learned methods (comma-separated), e.g. one method
    /// under a learning aid's recipe for its ablation.
    #[arg(long, value_delimiter = ',')]
    methods: Option<Vec<String>>,
    /// Hold every learned cell against the same cell of the study in this folder (e.g.
    /// a learning aid's arm against the recipe study); a report section only.
    #[arg(long)]
    control: Option<PathBuf>,
    /// Rollout steps per env per update (small values make tiny test studies).
    #[arg(long, hide = true)]
    num_steps: Option<usize>,
}

/// Runs `reppo study`.
pub fn run(a: StudyArgs) -> Result<()> {
    let t0 = Instant::now();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cfg = GridOptions {
        seeds: a.seeds,
        paper_seeds: a.paper_seeds,
        jobs: a.jobs,
        quick: a.quick,
        scale: a.scale,
        eval_episodes: a.eval_episodes,
        long_factor: a.long_factor,
        num_steps: a.num_steps,
        recipe: a.recipe,
        rungs: a.rungs,
        methods: a.methods,
    }
    .study()
    .map_err(crate::util::grid_flag_error)?;
    reppo_lab::options::pin_study(&a.out, &cfg)?;
    let main = reppo_lab::study::main_grid(&cfg);
    let (typical, most) = reppo_lab::grid::write_estimate(&cfg.runner(), &main);
    eprintln!(
        "study: {} rungs, {} runs{}; {} jobs -> {}",
        cfg.rungs().len(),
        main.len(),
        match &cfg.recipe {
            Some(r) => format!(" under the recipe `{}`", r.name),
            None => " in the main column and reward study, then the long-budget column".into(),
        },
        cfg.jobs,
        a.out.display()
    );
    eprintln!(
        "the main column writes about {:.0} MB (at most {:.0} MB)",
        typical as f64 / 1e6,
        most as f64 / 1e6
    );
    let grid = reppo_lab::Grid::Study(cfg.clone());
    grid.run_local(&a.out, |line| eprintln!("{line}"))?;
    let (long, _) = grid.long_runs(&a.out)?;
    let info = RunInfo {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        cores,
        wall_seconds: t0.elapsed().as_secs_f64(),
    };
    write_study_report_with(&a.out, &cfg, &long, &info, a.control.as_deref())?;
    eprintln!(
        "wrote {} in {}",
        a.out.join("STUDY.md").display(),
        reppo_lab::grid::fmt_duration(info.wall_seconds)
    );
    Ok(())
}
