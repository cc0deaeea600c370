//! The end of a run: `curves.png` from `episodes.csv`, and `report.md`.

use crate::error::RunError;
use crate::logs::read_episodes;
use reppo_ppo::{EvalReport, TrainConfig};
use reppo_viz::{CurvePanel, Series};
use std::path::Path;

/// Draws `curves.png` in `dir`: episode return, length and success rate against steps
/// (moving average of 50 episodes). Nothing is drawn before the first episode ends.
pub fn plot_run_curves(dir: &Path, cfg: &TrainConfig) -> Result<(), RunError> {
    let rows = read_episodes(dir)?;
    if rows.is_empty() {
        return Ok(());
    }
    let x: Vec<f64> = rows.iter().map(|r| r.global_step as f64).collect();
    let ret: Vec<f64> = rows.iter().map(|r| r.ret).collect();
    let len: Vec<f64> = rows.iter().map(|r| r.length as f64).collect();
    let succ: Vec<f64> = rows
        .iter()
        .map(|r| f64::from(u8::from(r.outcome == reppo_sim::Outcome::Success)))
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
            band: None,
        }],
    };
    let panels = [
        panel("Per-episode cumulative reward", "return", &ret),
        panel("Per-episode step length", "steps", &len),
        panel("Success rate (last 50 episodes)", "success", &succ),
    ];
    let path = dir.join(crate::CURVES_FILE);
    reppo_viz::plot_curves(&panels, &path).map_err(|source| RunError::Picture { path, source })
}

/// The text of `report.md`.
pub fn report_text(cfg: &TrainConfig, eval: Option<&EvalReport>) -> String {
    let net = cfg.net_spec();
    let world = match &cfg.worlds {
        Some(mix) => format!("the mixture `{}` of {} worlds", mix.name, mix.entries.len()),
        None => format!("scenario {}", cfg.sim.scenario),
    };
    let mut lines = vec![
        format!(
            "# {} on {world} ({} rewards), seed {}",
            cfg.method.label(),
            cfg.sim.reward.set,
            cfg.seed
        ),
        String::new(),
        format!(
            "Trained for {} environment steps ({} updates of {} steps; {} requested). Network: `{}` body, {} state. Files: `config.toml`, `metrics.csv`, `episodes.csv`, `curves.png`, `checkpoints/latest.safetensors`.",
            cfg.planned_steps(),
            cfg.total_updates(),
            cfg.steps_per_update(),
            cfg.total_steps,
            net.body.kind,
            match net.obs_mode {
                reppo_sim::ObsMode::Relative => "start-relative (DRPAR)",
                reppo_sim::ObsMode::Absolute => "absolute",
            }
        ),
        String::new(),
    ];
    if cfg.ppo.precision == reppo_ppo::Precision::Bf16 {
        // What this machine gave when the report was written (a resumed run records the
        // machine that finished it).
        lines.push(format!(
            "Precision: `bf16` requested; the epochs' products ran in {}.",
            reppo_nn::bf16::describe()
        ));
        lines.push(String::new());
    }
    if let Some(r) = eval {
        lines.push(format!(
            "Evaluation (`eval.json`): {} held-out episodes (seed {}), {} action.",
            r.episodes,
            r.seed,
            if r.stochastic { "sampled" } else { "mean" }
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
        if !r.worlds.is_empty() {
            lines.push(String::new());
            lines.push("Per world (each episode flies the world its seed picks; `metrics.csv` has each world's training success as `worlds/<name>/success_rate`):".into());
            lines.push(String::new());
            lines.push(
                "| world | scenario | episodes | success | collision | timeout | SPL |".into(),
            );
            lines.push("|---|---|---|---|---|---|---|".into());
            for w in &r.worlds {
                lines.push(format!(
                    "| {} | {} | {} | {:.0}% | {:.0}% | {:.0}% | {:.2} |",
                    w.name,
                    w.scenario,
                    w.episodes,
                    100.0 * w.success_rate,
                    100.0 * w.collision_rate,
                    100.0 * w.timeout_rate,
                    w.spl
                ));
            }
        }
    }
    lines.join("\n") + "\n"
}
