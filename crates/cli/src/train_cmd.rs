//! `reppo train`, `reppo eval` and `reppo render`: the learner from the command line.

use crate::util::check_parent;
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use reppo_ppo::checkpoint;
use reppo_ppo::io::write_atomic;
use reppo_ppo::train::read_episodes;
use reppo_ppo::{evaluate, EvalReport, Method, TrainConfig, Trainer};
use reppo_sim::{RewardSet, ScenarioKind, SimConfig};
use reppo_viz::{CurvePanel, Series};
use std::path::{Path, PathBuf};

/// Options of `reppo train`.
#[derive(Args)]
pub struct TrainArgs {
    /// A training config TOML (see `reppo train --print-config`); flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Scenario: a, b or city.
    #[arg(long)]
    scenario: Option<String>,
    /// Method: re-ppo, omi-ppo, drpar-ppo or ppo.
    #[arg(long)]
    method: Option<String>,
    /// Reward combination: ASN, AS, AN or SN.
    #[arg(long)]
    rewards: Option<String>,
    /// Environment steps.
    #[arg(long)]
    steps: Option<u64>,
    /// Seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Threads (results do not depend on it).
    #[arg(long)]
    threads: Option<usize>,
    /// Evaluation episodes at the end (0 = none).
    #[arg(long)]
    eval_episodes: Option<usize>,
    /// Run folder (default runs/<method>-<scenario>-<rewards>-s<seed>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue the run in this folder from its last checkpoint.
    #[arg(long, conflicts_with_all = ["config", "scenario", "method", "rewards", "steps", "seed", "out"])]
    resume: Option<PathBuf>,
    /// Print the resolved config and exit.
    #[arg(long)]
    print_config: bool,
    /// No progress bar (for scripts); a line per 10% instead.
    #[arg(long)]
    quiet: bool,
}

/// Resolves the training config from a file and flags.
fn resolve(a: &TrainArgs) -> Result<TrainConfig> {
    let mut cfg = match &a.config {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read config file {}", p.display()))?;
            toml::from_str::<TrainConfig>(&text)
                .map_err(|e| anyhow::anyhow!("{}: {}", p.display(), e.to_string().trim()))?
        }
        None => TrainConfig::default(),
    };
    if let Some(s) = &a.scenario {
        let kind = ScenarioKind::parse(s)?;
        if a.config.is_none() {
            let set = cfg.sim.reward.set;
            cfg.sim = SimConfig::for_scenario(kind);
            cfg.sim.reward.set = set;
            cfg.total_steps = reppo_ppo::config::paper_budget(kind);
        } else {
            cfg.sim.scenario = kind;
        }
    }
    if let Some(m) = &a.method {
        cfg.method = Method::parse(m).map_err(anyhow::Error::msg)?;
    }
    if let Some(r) = &a.rewards {
        cfg.sim.reward.set = RewardSet::parse(r)?;
    }
    if let Some(s) = a.steps {
        cfg.total_steps = s;
    }
    if let Some(s) = a.seed {
        cfg.seed = s;
        cfg.eval_seed = s;
    }
    if let Some(t) = a.threads {
        cfg.threads = t;
    }
    if let Some(e) = a.eval_episodes {
        cfg.eval_episodes = e;
    }
    let checked = cfg.validate();
    match (&a.config, checked) {
        (_, Ok(())) => Ok(cfg),
        (Some(p), Err(e)) => bail!("{}: {e}", p.display()),
        (None, Err(e)) => bail!("{e}"),
    }
}

/// Runs `reppo train`.
pub fn train(a: TrainArgs) -> Result<()> {
    let mut trainer = match &a.resume {
        Some(dir) => {
            let t = Trainer::resume(dir)?;
            eprintln!("resuming {} at step {}", dir.display(), t.global_step());
            t
        }
        None => {
            let cfg = resolve(&a)?;
            if a.print_config {
                print!("{}", cfg.to_toml());
                return Ok(());
            }
            let dir = a.out.clone().unwrap_or_else(|| {
                PathBuf::from("runs").join(format!(
                    "{}-{}-{}-s{}",
                    cfg.method, cfg.sim.scenario, cfg.sim.reward.set, cfg.seed
                ))
            });
            Trainer::new(cfg, &dir)?
        }
    };
    let cfg = trainer.config().clone();
    let dir = trainer.dir().to_path_buf();
    if !a.quiet {
        eprintln!(
            "training {} on scenario {} ({} rewards) for {} steps, seed {}, {} threads -> {}",
            cfg.method.label(),
            cfg.sim.scenario,
            cfg.sim.reward.set,
            cfg.total_steps,
            cfg.seed,
            cfg.threads,
            dir.display()
        );
    }
    let total = trainer.total_updates();
    let steps_total = total * (cfg.ppo.num_envs * cfg.ppo.num_steps) as u64;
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
    bar.set_position(trainer.global_step());
    let mut next_report = 0.1;
    let quiet = a.quiet;
    trainer.run(|s| {
        bar.set_position(s.global_step);
        bar.set_message(format!(
            "success {:>3.0}%  return {:>6.3}",
            100.0 * s.recent_success,
            s.recent_return
        ));
        let frac = s.update as f64 / s.total_updates as f64;
        if quiet && frac + 1e-9 >= next_report {
            eprintln!(
                "step {:>8}/{}  success(last 100) {:.2}  return {:.3}  SPS {:.0}",
                s.global_step, steps_total, s.recent_success, s.recent_return, s.sps
            );
            next_report += 0.1;
        }
    })?;
    bar.finish_and_clear();
    finish_run(trainer.model(), &cfg, &dir, a.quiet)
}

/// The end of a run: curves, evaluation and report.
fn finish_run(
    model: &reppo_nn::ActorCritic<f32>,
    cfg: &TrainConfig,
    dir: &Path,
    quiet: bool,
) -> Result<()> {
    plot_run_curves(dir, cfg)?;
    let mut lines = vec![
        format!("# {} on scenario {} ({} rewards), seed {}", cfg.method.label(), cfg.sim.scenario, cfg.sim.reward.set, cfg.seed),
        String::new(),
        format!("Trained for {} environment steps. Files: `config.toml`, `metrics.csv`, `episodes.csv`, `curves.png`, `checkpoints/latest.safetensors`.", cfg.total_steps),
        String::new(),
    ];
    if cfg.eval_episodes > 0 {
        let r = evaluate(
            model,
            cfg.method,
            &cfg.sim,
            cfg.eval_episodes,
            cfg.eval_seed,
            false,
        );
        write_eval(&dir.join("eval.json"), &r)?;
        lines.push(format!(
            "Evaluation (`eval.json`): {} held-out episodes, mean action.",
            r.episodes
        ));
        lines.push(String::new());
        lines.push("| success | timeout | collision | mean return | mean length |".into());
        lines.push("|---|---|---|---|---|".into());
        lines.push(format!(
            "| {:.0}% | {:.0}% | {:.0}% | {:.3} | {:.1} |",
            100.0 * r.success_rate,
            100.0 * r.timeout_rate,
            100.0 * r.collision_rate,
            r.mean_return,
            r.mean_length
        ));
        print_eval(&r, quiet);
    }
    write_atomic(&dir.join("report.md"), (lines.join("\n") + "\n").as_bytes())
        .map_err(anyhow::Error::msg)?;
    if !quiet {
        eprintln!("run folder: {}", dir.display());
    }
    Ok(())
}

fn print_eval(r: &EvalReport, _quiet: bool) {
    println!(
        "{} episodes in scenario {}: success {:.1}%  timeout {:.1}%  collision {:.1}%  mean return {:.3}  mean length {:.1}",
        r.episodes,
        r.scenario,
        100.0 * r.success_rate,
        100.0 * r.timeout_rate,
        100.0 * r.collision_rate,
        r.mean_return,
        r.mean_length
    );
}

fn write_eval(path: &Path, r: &EvalReport) -> Result<()> {
    let json = serde_json::to_vec_pretty(r)?;
    write_atomic(path, &json).map_err(anyhow::Error::msg)
}

/// `curves.png`: episode return and length against steps (moving average of 50 episodes).
pub fn plot_run_curves(dir: &Path, cfg: &TrainConfig) -> Result<()> {
    let rows = read_episodes(dir).map_err(anyhow::Error::msg)?;
    let x: Vec<f64> = rows.iter().map(|r| r.global_step as f64).collect();
    let ret: Vec<f64> = rows.iter().map(|r| r.ret).collect();
    let len: Vec<f64> = rows.iter().map(|r| r.length as f64).collect();
    let succ: Vec<f64> = rows
        .iter()
        .map(|r| if r.outcome == "success" { 1.0 } else { 0.0 })
        .collect();
    let w = 50;
    let label = cfg.method.label().to_string();
    let panel = |title: &str, y: &str, v: &[f64]| CurvePanel {
        title: title.into(),
        x_label: "training step".into(),
        y_label: y.into(),
        series: vec![Series {
            label: label.clone(),
            x: x.clone(),
            mean: reppo_viz::smooth(v, w),
            std: None,
        }],
    };
    let panels = [
        panel("Per-episode cumulative reward", "return", &ret),
        panel("Per-episode step length", "steps", &len),
        panel("Success rate (last 50 episodes)", "success", &succ),
    ];
    if rows.is_empty() {
        return Ok(());
    }
    reppo_viz::plot_curves(&panels, &dir.join("curves.png"))?;
    Ok(())
}

/// Options of `reppo eval`.
#[derive(Args)]
pub struct EvalArgs {
    /// Run folder.
    #[arg(long)]
    run: PathBuf,
    /// Checkpoint (default: the run's checkpoints/latest.safetensors).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Scenario to evaluate in (default: the run's; its other settings are kept).
    #[arg(long)]
    scenario: Option<String>,
    /// Episodes.
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Evaluation seed (episode seeds never used in training are derived from it).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Sample actions instead of taking the mean.
    #[arg(long)]
    stochastic: bool,
    /// Output JSON (default: <run>/eval.json).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn load_run_checkpoint(run: &Path, ck: Option<&Path>) -> Result<checkpoint::Checkpoint> {
    if !run.is_dir() {
        bail!("run folder {} does not exist", run.display());
    }
    let path = ck
        .map(Path::to_path_buf)
        .unwrap_or_else(|| run.join("checkpoints").join("latest.safetensors"));
    checkpoint::load(&path).map_err(anyhow::Error::msg)
}

fn scenario_config(base: &SimConfig, scenario: Option<&str>) -> Result<SimConfig> {
    let mut sim = base.clone();
    if let Some(s) = scenario {
        sim.scenario = ScenarioKind::parse(s)?;
        sim.validate()?;
    }
    Ok(sim)
}

/// Runs `reppo eval`.
pub fn eval(a: EvalArgs) -> Result<()> {
    if a.episodes == 0 {
        bail!("--episodes must be >= 1");
    }
    let ck = load_run_checkpoint(&a.run, a.checkpoint.as_deref())?;
    let sim = scenario_config(&ck.config.sim, a.scenario.as_deref())?;
    let out = a.out.unwrap_or_else(|| a.run.join("eval.json"));
    check_parent(&out)?;
    let r = evaluate(&ck.model, ck.method, &sim, a.episodes, a.seed, a.stochastic);
    print_eval(&r, false);
    write_eval(&out, &r)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// Options of `reppo render`.
#[derive(Args)]
pub struct RenderArgs {
    /// Run folder.
    #[arg(long)]
    run: PathBuf,
    /// Checkpoint (default: the run's latest).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Scenario to fly in (default: the run's).
    #[arg(long)]
    scenario: Option<String>,
    /// Seed of the first episode (episode k uses the k-th held-out seed).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Episodes to draw.
    #[arg(long, default_value_t = 2)]
    episodes: usize,
    /// Output folder (created).
    #[arg(long)]
    out: PathBuf,
}

/// Runs `reppo render`.
pub fn render(a: RenderArgs) -> Result<()> {
    let ck = load_run_checkpoint(&a.run, a.checkpoint.as_deref())?;
    let sim = scenario_config(&ck.config.sim, a.scenario.as_deref())?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let traces = reppo_ppo::eval::fly(&ck.model, ck.method, &sim, a.seed, a.episodes.max(1));
    for (k, t) in traces.iter().enumerate() {
        reppo_viz::render_episode_frames(
            t,
            reppo_viz::DEFAULT_FRAMES,
            &a.out.join(format!("episode_{k}.png")),
        )?;
        reppo_viz::render_episode_gif(t, &a.out.join(format!("episode_{k}.gif")), 120, 150)?;
        write_atomic(
            &a.out.join(format!("trace_{k}.json")),
            &serde_json::to_vec(t)?,
        )
        .map_err(anyhow::Error::msg)?;
        eprintln!(
            "episode {k}: {} after {} steps",
            t.summary.outcome.name(),
            t.summary.length
        );
    }
    reppo_viz::render_episodes_figure(
        &traces,
        reppo_viz::DEFAULT_FRAMES,
        &a.out.join("figure.png"),
    )?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}
