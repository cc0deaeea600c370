//! `reppo env ...`: the simulator on its own.

use crate::util::{check_range, load_sim_config};
use anyhow::{bail, Context, Result};
use clap::Subcommand;
use rand::{Rng, SeedableRng};
use reppo_ppo::io::write_atomic;
use reppo_run::check_output_path;
use reppo_sim::{ObsMode, SceneDesc, SimRng, Trace, UavEnv};
use std::path::PathBuf;

/// Simulator subcommands.
#[derive(Subcommand)]
pub enum EnvCommand {
    /// Print the complete default config of a scenario as TOML (to edit and pass back
    /// with --config).
    Config {
        // The world's name; the help lists the registry.
        #[arg(long, help = crate::help::env_scenario("default b, as everywhere"))]
        scenario: Option<String>,
    },
    /// List the worlds a config's `scenario` can name, with one line on each.
    Worlds,
    /// Render a top-down picture of one episode's start: layout, target, UAV, ray fan.
    Render {
        // The world's name; the help lists the registry.
        #[arg(long, help = crate::help::env_scenario("default b; or `--scene FILE`"))]
        scenario: Option<String>,
        /// A config TOML (see `reppo env config`); --scenario overrides its scenario.
        #[arg(long)]
        config: Option<PathBuf>,
        /// A scene file (docs/SCENES.md) to draw.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Episode seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output PNG.
        #[arg(long, default_value = "scene.png")]
        out: PathBuf,
    },
    /// Fly one episode and write the scene and every step as JSON (schema in the
    /// `reppo_sim::trace` docs and docs/TRACE.md).
    Trace {
        // The world's name; the help lists the registry.
        #[arg(long, help = crate::help::env_scenario("default b; or `--scene FILE`"))]
        scenario: Option<String>,
        /// A config TOML; --scenario overrides its scenario.
        #[arg(long)]
        config: Option<PathBuf>,
        /// A scene file (docs/SCENES.md) to fly in.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Episode seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Policy flying the UAV: `random` (uniform actions in [-1, 1] per action
        /// component, seeded by --seed).
        #[arg(long, default_value = "random")]
        policy: String,
        /// Output JSON.
        #[arg(long, default_value = "trace.json")]
        out: PathBuf,
    },
    /// Measure env steps per second with random actions.
    Bench {
        // The world's name; the help lists the registry.
        #[arg(long, help = crate::help::env_scenario("default b"))]
        scenario: Option<String>,
        /// A config TOML (see `reppo env config`; e.g. with a `[map]` section, to measure
        /// the map observation's cost); --scenario overrides its scenario.
        #[arg(long)]
        config: Option<PathBuf>,
        /// A scene file (docs/SCENES.md) to measure instead of --scenario.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Environments stepped together.
        #[arg(long, default_value_t = 64)]
        envs: usize,
        /// Threads.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Seconds to measure.
        #[arg(long, default_value_t = 5.0)]
        seconds: f64,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// The `[world]` table of a generator's own numbers, each at its default with its meaning
/// and range in a comment; empty for a world without any. (`to_toml` writes only the keys
/// a config sets, and a default config sets none, so `reppo env config --scenario maze`
/// showed none of the maze's numbers: issue 41.)
fn world_table(cfg: &reppo_sim::SimConfig) -> String {
    let params = cfg.scenario.world().params();
    if params.is_empty() || !cfg.world.is_empty() {
        return String::new();
    }
    let mut out = String::from("\n[world]\n");
    for p in params {
        out.push_str(&format!(
            "# {}; {:?} to {:?}\n{} = {:?}\n",
            p.doc, p.low, p.high, p.name, p.default
        ));
    }
    out
}

/// Runs an env subcommand.
pub fn run(cmd: EnvCommand) -> Result<()> {
    match cmd {
        EnvCommand::Config { scenario } => {
            let cfg = load_sim_config(None, scenario.as_deref(), None)?;
            print!("# reppo simulator config, scenario {}; every field shown is the default.\n# Edit and pass with --config FILE.toml. `layout_seed = N` fixes one layout.\n{}{}", cfg.scenario, cfg.to_toml(), world_table(&cfg));
        }
        EnvCommand::Worlds => {
            for w in reppo_sim::registered_worlds() {
                println!("{:<8} {}", w.name(), w.summary());
            }
        }
        EnvCommand::Render {
            scenario,
            config,
            scene,
            seed,
            out,
        } => {
            let cfg = load_sim_config(config.as_deref(), scenario.as_deref(), scene.as_deref())?;
            check_output_path(&out)?;
            let env = UavEnv::new(&cfg, seed);
            let scene = SceneDesc::of(&env);
            let title = match &cfg.scene {
                Some(s) if cfg.scenario == reppo_sim::ScenarioKind::Scene => {
                    let name = if s.name.is_empty() {
                        "scene"
                    } else {
                        s.name.as_str()
                    };
                    format!("Scene {name} - seed {seed}")
                }
                _ => format!("Scenario {} - seed {seed}", cfg.scenario),
            };
            let view = reppo_viz::SceneView::at_start(&scene, env.hits().to_vec(), title);
            reppo_viz::render_scene(&scene, &view, &out)?;
            eprintln!("wrote {}", out.display());
            if cfg.scenario.is_space() {
                // The top view is the footprint; the side view adds the heights.
                let stem = out
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let side = out.with_file_name(format!("{stem}-side.png"));
                check_output_path(&side)?;
                reppo_viz::render_side_view(&Trace::at_start(&cfg, seed), 900, 480, &side)?;
                eprintln!("wrote {}", side.display());
            }
        }
        EnvCommand::Trace {
            scenario,
            config,
            scene,
            seed,
            policy,
            out,
        } => {
            let cfg = load_sim_config(config.as_deref(), scenario.as_deref(), scene.as_deref())?;
            check_output_path(&out)?;
            if policy != "random" {
                bail!("unknown --policy `{policy}`: expected `random`");
            }
            // One uniform number per action component: two in the plane, three at free
            // altitude (regression: `env trace --scenario b3d` drew two and panicked).
            let action_dim = cfg.spec(ObsMode::Absolute).action_dim;
            let mut rng = SimRng::seed_from_u64(seed ^ 0x7ace);
            let trace = Trace::record(&cfg, seed, "random", ObsMode::Absolute, |_, _| {
                (0..action_dim)
                    .map(|_| rng.random_range(-1.0..1.0))
                    .collect()
            });
            let json = serde_json::to_vec_pretty(&trace).context("serialising the trace")?;
            write_atomic(&out, &json)?;
            eprintln!(
                "wrote {} ({} steps, {})",
                out.display(),
                trace.summary.length,
                trace.summary.outcome.name()
            );
        }
        EnvCommand::Bench {
            scenario,
            config,
            scene,
            envs,
            threads,
            seconds,
            json,
        } => {
            check_range("--envs", envs, 1, reppo_sim::MAX_ENVS)?;
            check_range("--threads", threads, 1, 1024)?;
            if !(seconds.is_finite() && seconds > 0.0 && seconds <= 3600.0) {
                bail!("invalid --seconds {seconds}: must be in (0, 3600]");
            }
            // The paper's B unless a config, a scenario or a scene says otherwise.
            let scenario = match (&scenario, &config, &scene) {
                (None, None, None) => Some("b".to_string()),
                _ => scenario,
            };
            let cfg = load_sim_config(config.as_deref(), scenario.as_deref(), scene.as_deref())?;
            let r = reppo_sim::bench::bench_env(&cfg, envs, threads, seconds, 0)?;
            let casts = reppo_sim::bench::bench_casts(2_000_000);
            let load = reppo_sim::bench::sensor_load(&cfg, 20_000, 0);
            if json {
                let mut v = serde_json::to_value(&r)?;
                v["cast_ns"] = serde_json::to_value(&casts)?;
                v["sensor_load"] = serde_json::to_value(&load)?;
                println!("{v}");
            } else {
                println!(
                    "primitive casts, 1 thread: culled {:.1} ns, rotated box {:.1} ns, circle {:.1} ns",
                    casts.culled_ns, casts.box_cast_ns, casts.circle_cast_ns
                );
                println!(
                    "sensor load: {:.2} obstacles in reach per step, {:.1} ray-obstacle tests per step ({} rays; plus arena walls and target per ray)",
                    load.shapes_in_reach, load.ray_shape_tests, load.rays
                );
                println!(
                    "scenario {}: {:.0} env steps/s ({} envs, {} threads, {:.1} s, {} episodes, mean length {:.1})",
                    r.scenario, r.steps_per_second, r.envs, r.threads, r.seconds, r.episodes, r.mean_episode_length
                );
            }
        }
    }
    Ok(())
}
