//! `reppo render`: episodes flown by a trained run, a pretrained model or a hand-written
//! pilot, drawn as frame strips, GIFs and traces (and the source `reppo view` shares).

use crate::eval_cmd::{load_model, load_run_checkpoint, pilot, scenario_config};
use crate::util::check_range;
use anyhow::{bail, Context, Result};
use clap::Args;
use reppo_ppo::io::write_atomic;
use reppo_ppo::NetPilot;
use std::path::PathBuf;

/// Most episodes `figure.png` shows (one row each; the rest have their own PNGs).
const FIGURE_EPISODES: usize = 16;

/// Which policy flies which episodes: shared by `reppo render` and `reppo view`.
#[derive(Args)]
pub struct FlyArgs {
    /// Run folder of a trained policy (flies its mean action).
    #[arg(long, conflicts_with_all = ["policy", "model"])]
    run: Option<PathBuf>,
    /// A pretrained model by name (`models/<name>/`): `generalist`, `guided`, `a`, `b`, `city`.
    #[arg(long, conflicts_with_all = ["policy", "checkpoint"])]
    model: Option<String>,
    // A hand-written pilot; the help lists `reppo_pilots::PILOTS`.
    #[arg(long, help = crate::help::policy())]
    policy: Option<String>,
    /// Checkpoint of --run (default: the run's latest).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    // The world's name; the help lists the registry.
    #[arg(long, help = format!(
        "Scenario to fly in: {} (default: the run's; with --policy default b; with --scene \
         only `scene`)",
        crate::help::scenarios()
    ))]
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
        self.run.is_some() || self.model.is_some() || self.policy.is_some()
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
    let ck = match (&a.run, &a.model) {
        (Some(run), _) => Some(load_run_checkpoint(run, a.checkpoint.as_deref())?),
        (None, Some(name)) => Some(load_model(name)?),
        (None, None) => None,
    };
    Ok(match (ck, &a.policy) {
        (Some(ck), _) => {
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
        (None, None) => bail!("give --run DIR, --model NAME or --policy NAME"),
    })
}

/// Runs `reppo render`.
pub fn render(a: RenderArgs) -> Result<()> {
    check_range("--episodes", a.episodes, 1, 100)?;
    if !a.fly.given() {
        bail!("give --run DIR, --model NAME or --policy NAME");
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
    // One row per episode: past FIGURE_EPISODES the picture would outgrow what a PNG
    // holds (16384 px a side), so the figure shows the first ones; every episode still
    // has its own episode_<k>.png, GIF and trace.
    let shown = &traces[..traces.len().min(FIGURE_EPISODES)];
    reppo_viz::render_episodes_figure(shown, reppo_viz::DEFAULT_FRAMES, &a.out.join("figure.png"))?;
    if shown.len() < traces.len() {
        eprintln!(
            "figure.png shows the first {} of {} episodes (each has its own episode_<k>.png)",
            shown.len(),
            traces.len()
        );
    }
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
