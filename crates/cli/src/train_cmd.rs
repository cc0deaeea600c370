//! `reppo train`, `reppo eval` and `reppo render`: the learner from the command line.

use crate::util::{check_range, stop_flag};
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use reppo_ppo::checkpoint::{self, Checkpoint};
use reppo_ppo::io::write_atomic;
use reppo_ppo::{evaluate_pilot, evaluate_pilot_mixed, EvalReport, NetPilot, TrainConfig};
use reppo_run::{check_output_path, run_name, write_json, Run, TrainEnd, TrainOptions};
use reppo_sim::{SimConfig, WorldMix};
use std::path::{Path, PathBuf};

/// A config error in terms of the `reppo train` flag that set its field, if one did.
fn train_flag_error(e: reppo_sim::ConfigError) -> anyhow::Error {
    let option = reppo_run::option_of(&e.field);
    crate::util::option_flag_error(e, option)
}

/// Options of `reppo train`.
#[derive(Args)]
pub struct TrainArgs {
    /// A training config TOML (see `reppo train --print-config`); flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Scenario: a, b, city, b3d or city3d, any case (sets its defaults and the paper's
    /// budget; default b, or `scene` when --scene is given).
    #[arg(long)]
    scenario: Option<String>,
    /// A scene file (TOML or JSON, docs/SCENES.md): train in that world (scenario
    /// `scene`; its content is copied into the run's config.toml).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// A mixture file (docs/WORLDS.md): train in its weighted list of worlds, each
    /// episode in one drawn by its seed (not with --scenario or --scene).
    #[arg(long, conflicts_with_all = ["scenario", "scene"])]
    worlds: Option<PathBuf>,
    /// Method: re-ppo, omi-ppo, drpar-ppo or ppo (sets its network, dropping a [net]
    /// table of --config).
    #[arg(long)]
    method: Option<String>,
    /// Reward combination: ASN, AS, AN or SN.
    #[arg(long)]
    rewards: Option<String>,
    /// A recipe of learner settings laid over --config or the scenario's defaults (its
    /// settings replace the file's; flags override it): `paper` (the defaults), `sb3`
    /// (Stable-Baselines3's common PPO settings and network, the parity check), or a
    /// recipe file (.toml; `recipes/` in the repository).
    #[arg(long)]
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
    /// Run folder (default runs/<method>-<scenario>-<rewards>-s<seed>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue the run in this folder from its last checkpoint, with its own config.
    /// (--threads may be given: it changes no result.)
    #[arg(long, conflicts_with_all = ["config", "scenario", "scene", "worlds", "method", "rewards", "recipe", "steps", "seed", "eval_seed", "eval_episodes", "out", "print_config"])]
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
    };
    // A flag is named only when the user gave it; a value from the file names the file.
    options
        .resolve(base)
        .map_err(|e| match (options.given_option(&e.field), &a.config) {
            _ if a.worlds.is_some() && crate::util::is_mixture_field(&e.field) => {
                crate::util::worlds_flag_error(e)
            }
            (Some(flag), _) => crate::util::option_flag_error(e, Some(flag)),
            (None, Some(p)) => anyhow::Error::new(e).context(format!("in {}", p.display())),
            (None, None) => anyhow::Error::new(e),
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
            let cfg = resolve(&a)?;
            if a.print_config {
                print!("{}", cfg.to_toml());
                return Ok(());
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
        eprintln!(
            "training {} on scenario {} ({} rewards) for {} steps, seed {}, {} threads -> {}",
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
        print_eval(&r);
    }
    if !a.quiet {
        eprintln!("run folder: {}", dir.display());
    }
    Ok(())
}

fn print_eval(r: &EvalReport) {
    let space = reppo_sim::ScenarioKind::parse(&r.scenario).is_ok_and(|k| k.is_space());
    let spl = if space {
        "SPL n/a (no 3D planner)".to_string()
    } else {
        format!("SPL {:.3}", r.spl)
    };
    println!(
        "{} episodes in scenario {}: success {:.1}%  timeout {:.1}%  collision {:.1}%  {spl}  mean return {:.3}  mean length {:.1}{}",
        r.episodes,
        r.scenario,
        100.0 * r.success_rate,
        100.0 * r.timeout_rate,
        100.0 * r.collision_rate,
        r.mean_return,
        r.mean_length,
        if r.unreachable > 0 && !space {
            format!("  ({} unreachable targets)", r.unreachable)
        } else {
            String::new()
        }
    );
}

/// Options of `reppo eval`.
#[derive(Args)]
pub struct EvalArgs {
    /// Run folder of a trained policy.
    #[arg(long, required_unless_present = "policy", conflicts_with = "policy")]
    run: Option<PathBuf>,
    /// A hand-written pilot instead of a run: astar-oracle (knows the map: the ceiling)
    /// or reactive (the observation only, no learning: the floor).
    #[arg(long)]
    policy: Option<String>,
    /// With --policy: a simulator config TOML (see `reppo env config`).
    #[arg(long, requires = "policy")]
    config: Option<PathBuf>,
    /// Checkpoint (default: the run's checkpoints/latest.safetensors).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Scenario to evaluate in (default: the run's, its other settings kept; with
    /// --policy: a, b, city, ..., default b; with --scene only `scene`).
    #[arg(long)]
    scenario: Option<String>,
    /// A scene file to evaluate in (zero-shot for a run trained elsewhere; the run's
    /// sensor, UAV and reward settings are kept).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// A mixture file (docs/WORLDS.md) to evaluate in: each episode in the world its
    /// seed picks, each world's share reported (default for a run trained on a
    /// mixture, unless --scenario or --scene is given).
    #[arg(long, conflicts_with_all = ["scenario", "scene", "config"])]
    worlds: Option<PathBuf>,
    /// Episodes (1 to 100000).
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Evaluation seed (episode seeds never used in training are derived from it).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Sample actions instead of taking the mean.
    #[arg(long)]
    stochastic: bool,
    /// Fly the episodes under noise and wind (a robustness test), e.g.
    /// `distance_sd=0.2,dropout=0.1,action_sd=0.1,wind=0.5`: observed ray distance noise
    /// (m), ray dropout (probability), actuation noise (action units), largest steady
    /// wind (m/s); see docs/ENVIRONMENT.md, section 13. Replaces the config's `[noise]`.
    #[arg(long, value_name = "KEY=VALUE,...")]
    noise: Option<String>,
    /// Output JSON (default: <run>/eval/<scenario>-s<seed>-n<episodes>[-sampled][-noise-...].json,
    /// never the run's own eval.json, a checkpoint or a log; with --policy:
    /// eval-<policy>-<scenario>-s<seed>.json here).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// A hand-written pilot by name, or an error listing them.
/// A hand-written pilot by name for `sim`, or an error listing them or saying why it
/// cannot fly that world (`Pilot::check_world`).
fn pilot(name: &str, sim: &SimConfig) -> Result<Box<dyn reppo_ppo::Pilot>> {
    let p = reppo_pilots::pilot_by_name(name).ok_or_else(|| {
        anyhow::anyhow!(
            "unknown --policy `{name}`: expected one of {}",
            reppo_pilots::PILOTS.join(", ")
        )
    })?;
    p.check_world(sim)
        .map_err(|e| anyhow::anyhow!("--policy: {e}"))?;
    Ok(p)
}

fn load_run_checkpoint(run: &Path, ck: Option<&Path>) -> Result<Checkpoint> {
    if !run.is_dir() {
        bail!("run folder {} does not exist", run.display());
    }
    let path = ck
        .map(Path::to_path_buf)
        .unwrap_or_else(|| reppo_run::latest_checkpoint(run));
    Ok(checkpoint::load(&path)?)
}

/// The run's simulator config flying in `scenario` or in the `scene` file (its other
/// settings kept), by the rule of every front end ([`reppo_run::world`]).
fn scenario_config(
    base: &SimConfig,
    scenario: Option<&str>,
    scene: Option<&Path>,
) -> Result<SimConfig> {
    reppo_run::world::requested_scenario(scenario, scene.is_some()).map_err(train_flag_error)?;
    let scene = scene
        .map(reppo_sim::Scene::load)
        .transpose()
        .map_err(crate::util::scene_flag_error)?;
    let sim =
        reppo_run::resolve_world(Some(base.clone()), scenario, scene).map_err(train_flag_error)?;
    sim.check_feasible()?;
    Ok(sim)
}

/// The `[noise]` of `--noise KEY=VALUE,...` (every other option off), or the error
/// naming the key.
fn noise_flag(spec: &str) -> Result<reppo_sim::noise::NoiseConfig> {
    let mut noise = reppo_sim::noise::NoiseConfig::default();
    for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let Some((key, value)) = item.split_once('=') else {
            bail!(
                "--noise: `{item}` is not KEY=VALUE (keys: {})",
                reppo_sim::noise::NOISE_FIELDS.join(", ")
            );
        };
        let v: f32 = value
            .trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("--noise: `{key}` takes a number, got `{value}`"))?;
        noise
            .set(key.trim(), v)
            .map_err(|e| anyhow::anyhow!("--noise: {e}"))?;
    }
    Ok(noise)
}

/// The file-name suffix of an evaluation under `noise` (`-noise-dropout0.1`), empty when off.
fn noise_suffix(noise: &reppo_sim::noise::NoiseConfig) -> String {
    let parts: Vec<String> = [
        ("distance_sd", noise.distance_sd),
        ("dropout", noise.dropout),
        ("action_sd", noise.action_sd),
        ("wind", noise.wind),
    ]
    .iter()
    .filter(|(_, v)| *v > 0.0)
    .map(|(k, v)| format!("{k}{v}"))
    .collect();
    if parts.is_empty() {
        String::new()
    } else {
        format!("-noise-{}", parts.join("-"))
    }
}

/// The mixture `reppo eval` flies: `--worlds`, else a mixture run's own (unless a
/// scenario or a scene is asked for); noise laid over every world.
fn eval_mixture(
    a: &EvalArgs,
    run_worlds: Option<&WorldMix>,
    noise: Option<&reppo_sim::noise::NoiseConfig>,
) -> Result<Option<WorldMix>> {
    let mut mix = match (&a.worlds, run_worlds) {
        (Some(path), _) => {
            let m = reppo_run::mixture_file::load_mixture_option(path)
                .map_err(crate::util::worlds_flag_error)?;
            m.check_feasible().map_err(crate::util::worlds_flag_error)?;
            Some(m)
        }
        (None, Some(m)) if a.scenario.is_none() && a.scene.is_none() => Some(m.clone()),
        _ => None,
    };
    if let (Some(m), Some(n)) = (&mut mix, noise) {
        m.entries.iter_mut().for_each(|e| e.sim.noise = n.clone());
    }
    Ok(mix)
}

/// The default file name of an evaluation in world `label` (`-sampled`, noise suffix).
fn eval_file_name(label: &str, a: &EvalArgs, noise: &reppo_sim::noise::NoiseConfig) -> String {
    format!(
        "{label}-s{}-n{}{}{}.json",
        a.seed,
        a.episodes,
        if a.stochastic { "-sampled" } else { "" },
        noise_suffix(noise)
    )
}

/// Runs `reppo eval`.
pub fn eval(a: EvalArgs) -> Result<()> {
    check_range("--episodes", a.episodes, 1, 100_000)?;
    let noise = a.noise.as_deref().map(noise_flag).transpose()?;
    let (r, out) = match (&a.run, &a.policy) {
        (Some(run), _) => {
            let ck = load_run_checkpoint(run, a.checkpoint.as_deref())?;
            let net = ck.config.net_spec();
            let mix = eval_mixture(&a, ck.config.worlds.as_ref(), noise.as_ref())?;
            let sim = match &mix {
                Some(m) => m.first().clone(),
                None => {
                    let mut sim =
                        scenario_config(&ck.config.sim, a.scenario.as_deref(), a.scene.as_deref())?;
                    if let Some(n) = &noise {
                        sim.noise = n.clone();
                    }
                    sim
                }
            };
            if let Some(m) = &mix {
                ck.config
                    .env_spec()
                    .check_widths(&m.spec(net.obs_mode), "the --worlds mixture")
                    .map_err(|e| {
                        anyhow::anyhow!("--worlds: the run's network cannot fly it: {e}")
                    })?;
            }
            let out = match &a.out {
                Some(o) => o.clone(),
                None => {
                    let d = run.join("eval");
                    std::fs::create_dir_all(&d)
                        .with_context(|| format!("cannot create {}", d.display()))?;
                    let label = mix
                        .as_ref()
                        .map_or_else(|| sim.world_label(), |m| m.name.clone());
                    d.join(eval_file_name(&label, &a, &sim.noise))
                }
            };
            check_output_path(&out)?;
            let mut pilot = if a.stochastic {
                NetPilot::sampled(
                    &ck.model,
                    ck.method.name(),
                    net.obs_mode,
                    reppo_sim::derive_seed(a.seed, 0xac7),
                )
            } else {
                NetPilot::mean(&ck.model, ck.method.name(), net.obs_mode)
            };
            let r = match &mix {
                Some(m) => evaluate_pilot_mixed(&mut pilot, m, a.episodes, a.seed, a.stochastic),
                None => evaluate_pilot(&mut pilot, &sim, a.episodes, a.seed, a.stochastic),
            };
            (r, out)
        }
        (None, Some(name)) => {
            if a.stochastic {
                bail!("--stochastic applies to trained policies; {name} is deterministic");
            }
            let mix = eval_mixture(&a, None, noise.as_ref())?;
            let sim = match &mix {
                Some(m) => m.first().clone(),
                None => {
                    let mut sim = crate::util::load_sim_config(
                        a.config.as_deref(),
                        a.scenario.as_deref(),
                        a.scene.as_deref(),
                    )?;
                    if let Some(n) = &noise {
                        sim.noise = n.clone();
                    }
                    sim
                }
            };
            let mut p = pilot(name, &sim)?;
            let label = mix
                .as_ref()
                .map_or_else(|| sim.world_label(), |m| m.name.clone());
            let out = a.out.clone().unwrap_or_else(|| {
                PathBuf::from(format!(
                    "eval-{name}-{label}-s{}{}.json",
                    a.seed,
                    noise_suffix(&sim.noise)
                ))
            });
            check_output_path(&out)?;
            let r = match &mix {
                Some(m) => {
                    for e in &m.entries {
                        p.check_world(&e.sim).map_err(|err| {
                            anyhow::anyhow!("--policy in world `{}`: {err}", e.name)
                        })?;
                    }
                    evaluate_pilot_mixed(p.as_mut(), m, a.episodes, a.seed, false)
                }
                None => evaluate_pilot(p.as_mut(), &sim, a.episodes, a.seed, false),
            };
            (r, out)
        }
        (None, None) => bail!("give --run DIR or --policy NAME"),
    };
    print_eval(&r);
    write_json(&out, &r)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// Which policy flies which episodes: shared by `reppo render` and `reppo view`.
#[derive(Args)]
pub struct FlyArgs {
    /// Run folder of a trained policy (flies its mean action).
    #[arg(long, conflicts_with = "policy")]
    run: Option<PathBuf>,
    /// A hand-written pilot instead: astar-oracle or reactive.
    #[arg(long)]
    policy: Option<String>,
    /// Checkpoint of --run (default: the run's latest).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Scenario to fly in (default: the run's; with --policy default b; with --scene
    /// only `scene`).
    #[arg(long)]
    scenario: Option<String>,
    /// A scene file to fly in (docs/SCENES.md).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Seed of the episodes (episode k uses the k-th held-out seed).
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

impl FlyArgs {
    /// Whether a policy was named at all.
    pub fn given(&self) -> bool {
        self.run.is_some() || self.policy.is_some()
    }
}

/// Options of `reppo render`.
#[derive(Args)]
pub struct RenderArgs {
    #[command(flatten)]
    fly: FlyArgs,
    /// Episodes to draw (1 to 100).
    #[arg(long, default_value_t = 2)]
    episodes: usize,
    /// Output folder (created).
    #[arg(long)]
    out: PathBuf,
}

/// Flies `episodes` episodes (the k-th uses the k-th held-out seed from `--seed`) with a
/// trained run's mean action or with the named hand-written pilot, recording each.
pub fn fly_traces(a: &FlyArgs, episodes: usize) -> Result<Vec<reppo_sim::Trace>> {
    Ok(match (&a.run, &a.policy) {
        (Some(run), _) => {
            let ck = load_run_checkpoint(run, a.checkpoint.as_deref())?;
            let sim = scenario_config(&ck.config.sim, a.scenario.as_deref(), a.scene.as_deref())?;
            let net = ck.config.net_spec();
            let mut p = NetPilot::mean(&ck.model, ck.method.name(), net.obs_mode);
            reppo_ppo::eval::fly(&mut p, &sim, a.seed, episodes)
        }
        (None, Some(name)) => {
            let sim =
                crate::util::load_sim_config(None, a.scenario.as_deref(), a.scene.as_deref())?;
            let mut p = pilot(name, &sim)?;
            reppo_ppo::eval::fly(p.as_mut(), &sim, a.seed, episodes)
        }
        (None, None) => bail!("give --run DIR or --policy NAME"),
    })
}

/// Runs `reppo render`.
pub fn render(a: RenderArgs) -> Result<()> {
    check_range("--episodes", a.episodes, 1, 100)?;
    if !a.fly.given() {
        bail!("give --run DIR or --policy NAME");
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let traces = fly_traces(&a.fly, a.episodes)?;
    for (k, t) in traces.iter().enumerate() {
        reppo_viz::render_episode_frames(
            t,
            reppo_viz::DEFAULT_FRAMES,
            &a.out.join(format!("episode_{k}.png")),
        )?;
        reppo_viz::render_episode_gif(t, &a.out.join(format!("episode_{k}.gif")), 120, 150)?;
        if t.scene.space.is_some() {
            // Free altitude: the top view above is the footprint; this adds the height.
            reppo_viz::render_side_view(t, 900, 480, &a.out.join(format!("side_{k}.png")))?;
        }
        write_atomic(
            &a.out.join(format!("trace_{k}.json")),
            &serde_json::to_vec(t)?,
        )?;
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
    write_atomic(
        &a.out.join("viewer.html"),
        reppo_viz::viewer_html(&traces)?.as_bytes(),
    )?;
    eprintln!(
        "wrote {} (open viewer.html in a browser to replay the episodes)",
        a.out.display()
    );
    Ok(())
}
