//! `reppo train`: a run from flags and a config file, with progress, stop and resume.

use crate::util::stop_flag;
use anyhow::Result;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use reppo_ppo::TrainConfig;
use reppo_run::{run_name, Run, TrainEnd, TrainOptions};
use std::path::PathBuf;

/// Options of `reppo train`.
#[derive(Args)]
pub struct TrainArgs {
    /// A training config TOML (see `reppo train --print-config`); flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
    // The world's name; the help lists the registry (`crate::help`).
    #[arg(long, help = crate::help::train_scenario())]
    scenario: Option<String>,
    /// A scene file (TOML or JSON, docs/SCENES.md): train in that world (scenario
    /// `scene`; its content is copied into the run's config.toml).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// A mixture file (docs/WORLDS.md): train in its weighted list of worlds, each
    /// episode in one drawn by its seed (not with --scenario or --scene).
    #[arg(long, conflicts_with_all = ["scenario", "scene"])]
    worlds: Option<PathBuf>,
    // The method, reward set and recipe; the help lists the registries.
    #[arg(long, help = crate::help::method())]
    method: Option<String>,
    #[arg(long, help = crate::help::rewards())]
    rewards: Option<String>,
    #[arg(long, help = crate::help::recipe())]
    recipe: Option<String>,
    /// Environment steps (rounded up to whole updates of num_envs x num_steps).
    #[arg(long)]
    steps: Option<u64>,
    /// Seed of training (network, environments, sampling).
    #[arg(long)]
    seed: Option<u64>,
    /// Seed of the final evaluation's episodes (default 1; never training episodes).
    #[arg(long)]
    eval_seed: Option<u64>,
    /// Threads (results do not depend on it; more than the cores are not started).
    #[arg(long)]
    threads: Option<usize>,
    /// Evaluation episodes at the end (0 = none).
    #[arg(long)]
    eval_episodes: Option<usize>,
    /// Arithmetic of the learner's products: f32 (default) or bf16 (bfloat16 operands,
    /// f32 sums, where the CPU has avx512_bf16; f32 elsewhere or with REPPO_FORCE_F32=1).
    #[arg(long)]
    precision: Option<String>,
    /// Start from the network of this run folder (its latest checkpoint) or checkpoint
    /// file instead of the seed's initialisation, e.g. to fine-tune a pilot in a new
    /// world (same method and widths; optimiser and step count start fresh).
    #[arg(long)]
    init_from: Option<String>,
    /// Run folder (default runs/<method>-<scenario>-<rewards>-s<seed>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue the run in this folder from its last checkpoint, with its own config.
    /// (--threads may be given: it changes no result.)
    #[arg(long, conflicts_with_all = ["config", "scenario", "scene", "worlds", "method", "rewards", "recipe", "steps", "seed", "eval_seed", "eval_episodes", "precision", "init_from", "out", "print_config", "print_compute"])]
    resume: Option<PathBuf>,
    /// Print the resolved config and exit.
    #[arg(long)]
    print_config: bool,
    /// Print what the resolved config computes and exit: one JSON line of its updates,
    /// env steps, products' FLOPs (rollout inference, learning), optimiser steps and
    /// parameters, counted without training (the unit of bench/fast's compute budget).
    #[arg(long, conflicts_with = "print_config")]
    print_compute: bool,
    /// No progress bar (for scripts); a line per 10% instead.
    #[arg(long)]
    quiet: bool,
}

/// Resolves the training config from a file and flags, with the sentence that says how a
/// recipe given with a method was resolved (`TrainOptions::recipe_note`).
fn resolve(a: &TrainArgs) -> Result<(TrainConfig, Option<String>)> {
    let base = a
        .config
        .as_deref()
        .map(reppo_run::world::read_train_config)
        .transpose()?;
    let options = TrainOptions {
        scenario: a.scenario.clone(),
        scene: a.scene.clone(),
        method: a.method.clone(),
        rewards: a.rewards.clone(),
        recipe: a.recipe.clone(),
        steps: a.steps,
        seed: a.seed,
        eval_seed: a.eval_seed,
        threads: a.threads,
        eval_episodes: a.eval_episodes,
        worlds: a.worlds.clone(),
        precision: a.precision.clone(),
        init_from: a.init_from.clone(),
    };
    // A flag is named only when the user gave it; a value from the file names the file.
    let note = options.recipe_note();
    options.resolve(base).map(|cfg| (cfg, note)).map_err(|e| {
        match (options.given_option(&e.field), &a.config) {
            _ if a.worlds.is_some() && crate::util::is_mixture_field(&e.field) => {
                crate::util::worlds_flag_error(e)
            }
            (Some(flag), _) => crate::util::option_flag_error(e, Some(flag)),
            (None, Some(p)) => anyhow::Error::new(e).context(format!("in {}", p.display())),
            (None, None) => anyhow::Error::new(e),
        }
    })
}

/// Runs `reppo train`.
pub fn train(a: TrainArgs) -> Result<()> {
    let run = match &a.resume {
        Some(dir) => {
            let r = Run::resume_with_threads(dir, a.threads)?;
            if r.complete() {
                // Nothing to do; the folder is left byte for byte as it is.
                eprintln!(
                    "{} is already finished ({} steps, {} written): nothing to do",
                    dir.display(),
                    r.global_step(),
                    reppo_run::REPORT_FILE
                );
                return Ok(());
            }
            eprintln!("resuming {} at step {}", dir.display(), r.global_step());
            r
        }
        None => {
            let (cfg, note) = resolve(&a)?;
            if a.print_config {
                if let Some(note) = &note {
                    println!("# {note}");
                }
                print!("{}", cfg.to_toml());
                return Ok(());
            }
            if a.print_compute {
                let count = reppo_ppo::ComputeCount::of(&cfg)?;
                println!("{}", serde_json::to_string(&count)?);
                return Ok(());
            }
            if let Some(note) = &note {
                eprintln!("{note}");
            }
            let dir = a
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from("runs").join(run_name(&cfg)));
            Run::create(cfg, &dir).map_err(|e| match e {
                reppo_run::RunError::Exists { .. } => anyhow::Error::new(e).context(format!(
                    "resume it with --resume {} or choose another --out",
                    dir.display()
                )),
                e => e.into(),
            })?
        }
    };
    let mut run = run.with_stop_flag(stop_flag());
    let cfg = run.config().clone();
    let dir = run.dir().to_path_buf();
    if !a.quiet {
        let arithmetic = match cfg.ppo.precision {
            reppo_ppo::Precision::F32 => String::new(),
            reppo_ppo::Precision::Bf16 => format!(", {}", run.learner().arithmetic()),
        };
        eprintln!(
            "training {} on scenario {} ({} rewards) for {} steps, seed {}, {} threads{arithmetic} -> {}",
            cfg.method.label(),
            cfg.sim.scenario,
            cfg.sim.reward.set,
            cfg.planned_steps(),
            cfg.seed,
            run.learner().threads(),
            dir.display()
        );
        eprintln!("this run {}", run.write_plan());
    }
    let steps_total = cfg.planned_steps();
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(steps_total)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30.cyan/blue} {pos:>7}/{len} steps  {per_sec:>12}  ETA {eta:>4}  {msg}",
        )
        .expect("valid template"),
    );
    bar.set_position(run.global_step());
    let mut next_report = 0.1;
    let quiet = a.quiet;
    let end = run.train(|p| {
        let s = &p.metrics;
        bar.set_position(s.global_step);
        bar.set_message(format!(
            "success {:>3.0}%  return {:>6.3}",
            100.0 * p.recent_success,
            p.recent_return
        ));
        let frac = s.update as f64 / p.total_updates as f64;
        if quiet && frac + 1e-9 >= next_report {
            eprintln!(
                "step {:>8}/{}  success(last 100) {:.2}  return {:.3}  SPS {:.0}",
                s.global_step, steps_total, p.recent_success, p.recent_return, s.sps
            );
            next_report += 0.1;
        }
        true
    })?;
    bar.finish_and_clear();
    if end == TrainEnd::Stopped {
        eprintln!(
            "stopped at step {} with a checkpoint; continue with: reppo train --resume {}",
            run.global_step(),
            dir.display()
        );
        std::process::exit(130);
    }
    if let Some(r) = run.finish()? {
        crate::eval_cmd::print_eval(&r);
    }
    if !a.quiet {
        eprintln!("run folder: {}", dir.display());
    }
    Ok(())
}
