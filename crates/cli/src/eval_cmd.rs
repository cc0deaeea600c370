//! `reppo eval`: a trained run, a pretrained model or a hand-written pilot flown on
//! held-out episodes of a world, a scene or a mixture, with or without noise.

use crate::util::check_range;
use anyhow::{bail, Context, Result};
use clap::Args;
use reppo_ppo::checkpoint::{self, Checkpoint};
use reppo_ppo::{evaluate_pilot, evaluate_pilot_mixed, EvalReport, NetPilot};
use reppo_run::{check_output_path, write_json};
use reppo_sim::{SimConfig, WorldMix};
use std::path::{Path, PathBuf};

/// A config error in terms of the `reppo train` flag that set its field, if one did.
fn train_flag_error(e: reppo_sim::ConfigError) -> anyhow::Error {
    let option = reppo_run::option_of(&e.field);
    crate::util::option_flag_error(e, option)
}

/// Prints an evaluation's summary line.
pub fn print_eval(r: &EvalReport) {
    let spl = format!("SPL {:.3}", r.spl);
    println!(
        "{} episodes in scenario {}: success {:.1}%  timeout {:.1}%  collision {:.1}%  {spl}  mean return {:.3}  mean length {:.1}{}",
        r.episodes,
        r.scenario,
        100.0 * r.success_rate,
        100.0 * r.timeout_rate,
        100.0 * r.collision_rate,
        r.mean_return,
        r.mean_length,
        if r.unreachable > 0 {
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
    #[arg(long, required_unless_present_any = ["policy", "model"], conflicts_with_all = ["policy", "model"])]
    run: Option<PathBuf>,
    /// A pretrained model by name (`models/<name>/`, `reppo models`): `generalist`, `guided`, or
    /// the specialists `a`, `b`, `city`.
    #[arg(long, conflicts_with_all = ["policy", "checkpoint"])]
    model: Option<String>,
    // A hand-written pilot; the help lists `reppo_pilots::PILOTS`.
    #[arg(long, help = crate::help::policy())]
    policy: Option<String>,
    /// With --policy: a simulator config TOML (see `reppo env config`).
    #[arg(long, requires = "policy")]
    config: Option<PathBuf>,
    /// Checkpoint (default: the run's checkpoints/latest.safetensors).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    // The world's name; the help lists the registry.
    #[arg(long, help = format!(
        "Scenario to evaluate in (default: the run's, its other settings kept; with --policy: \
         {}, default b; with --scene only `scene`)",
        crate::help::scenarios()
    ))]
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
pub(crate) fn pilot(name: &str, sim: &SimConfig) -> Result<Box<dyn reppo_ppo::Pilot>> {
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

/// The checkpoint of pretrained model `name` (`reppo_run::models`).
pub(crate) fn load_model(name: &str) -> Result<Checkpoint> {
    let dir = reppo_run::models::model_dir(name).map_err(|e| anyhow::anyhow!("--model: {e}"))?;
    Ok(checkpoint::load(&dir.join(reppo_run::models::MODEL_FILE))?)
}

pub(crate) fn load_run_checkpoint(run: &Path, ck: Option<&Path>) -> Result<Checkpoint> {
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
pub(crate) fn scenario_config(
    base: &SimConfig,
    scenario: Option<&str>,
    scene: Option<&Path>,
) -> Result<SimConfig> {
    let kind = reppo_run::world::requested_scenario(scenario, scene.is_some())
        .map_err(train_flag_error)?;
    let scene = scene
        .map(reppo_sim::Scene::load)
        .transpose()
        .map_err(crate::util::scene_flag_error)?;
    let sim = reppo_run::resolve_world_kind(Some(base.clone()), kind, scene);
    sim.check_feasible()?;
    Ok(sim)
}

/// The `[noise]` of `--noise KEY=VALUE,...` (every other option off), or the error
/// naming the key.
fn noise_flag(spec: &str) -> Result<reppo_sim::noise::NoiseConfig> {
    let mut noise = reppo_sim::noise::NoiseConfig::default();
    let mut seen: Vec<&str> = Vec::new();
    for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let Some((key, value)) = item.split_once('=') else {
            bail!(
                "--noise: `{item}` is not KEY=VALUE (keys: {})",
                reppo_sim::noise::NOISE_FIELDS.join(", ")
            );
        };
        // A key given twice is refused rather than one value silently winning (issue 41).
        let key_name = key.trim();
        if seen.contains(&key_name) {
            bail!("--noise: `{key_name}` is given twice (in `{spec}`); give each key once");
        }
        seen.push(key_name);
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
    let source = match (&a.run, &a.model) {
        (Some(run), _) => Some((
            load_run_checkpoint(run, a.checkpoint.as_deref())?,
            Some(run),
        )),
        (None, Some(name)) => Some((load_model(name)?, None)),
        (None, None) => None,
    };
    let (r, out) = match (source, &a.policy) {
        (Some((ck, run)), _) => {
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
            let label = mix
                .as_ref()
                .map_or_else(|| sim.world_label(), |m| m.name.clone());
            let out = match (&a.out, run) {
                (Some(o), _) => o.clone(),
                (None, Some(run)) => {
                    let d = run.join("eval");
                    std::fs::create_dir_all(&d)
                        .with_context(|| format!("cannot create {}", d.display()))?;
                    d.join(eval_file_name(&label, &a, &sim.noise))
                }
                // A model's folder is the repository's: the file goes here.
                (None, None) => PathBuf::from(format!(
                    "eval-{}-{}",
                    a.model.as_deref().unwrap_or("model"),
                    eval_file_name(&label, &a, &sim.noise)
                )),
            };
            check_output_path(&out)?;
            let mut pilot = NetPilot::for_eval(
                &ck.model,
                ck.method.name(),
                net.obs_mode,
                a.seed,
                a.stochastic,
            );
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
        (None, None) => bail!("give --run DIR, --model NAME or --policy NAME"),
    };
    print_eval(&r);
    write_json(&out, &r)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
