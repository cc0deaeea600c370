//! Renders sample pictures of every kind into a directory (default `/tmp/reppo-viz`):
//! `cargo run -p reppo-viz --example samples -- /tmp/out`.

use reppo_sim::{ObsMode, ScenarioKind, SceneDesc, SimConfig, Trace, UavEnv};
use reppo_viz::*;
use std::path::PathBuf;

fn policy(seed: u64) -> impl FnMut(&reppo_sim::UavEnv, &[f32]) -> Vec<f32> {
    let mut s = seed ^ 0x9e37_79b9_7f4a_7c15;
    move |_, _| {
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        };
        vec![next().abs(), 0.4 * next()]
    }
}

fn main() -> Result<(), VizError> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "/tmp/reppo-viz".into()),
    );
    std::fs::create_dir_all(&dir).map_err(|source| VizError::Io {
        path: dir.clone(),
        source,
    })?;
    for kind in [ScenarioKind::A, ScenarioKind::B, ScenarioKind::City] {
        let cfg = SimConfig::for_scenario(kind);
        let env = UavEnv::new(&cfg, 7);
        let scene = SceneDesc::of(&env);
        let view = SceneView::at_start(
            &scene,
            env.hits().to_vec(),
            format!("Scenario {kind:?} · seed 7"),
        );
        render_scene(
            &scene,
            &view,
            &dir.join(format!("scene_{}.png", kind.name())),
        )?;
    }
    let traces: Vec<Trace> = [(ScenarioKind::B, 4u64), (ScenarioKind::City, 9)]
        .iter()
        .map(|&(k, s)| {
            Trace::record(
                &SimConfig::for_scenario(k),
                s,
                "random",
                ObsMode::Absolute,
                policy(s),
            )
        })
        .collect();
    render_episode_frames(&traces[0], DEFAULT_FRAMES, &dir.join("frames.png"))?;
    render_episodes_figure(&traces, DEFAULT_FRAMES, &dir.join("figure.png"))?;
    render_episode_gif(&traces[0], &dir.join("episode.gif"), 150, 40)?;
    let x: Vec<f64> = (0..100).map(|i| i as f64 * 10_000.0).collect();
    let noisy = |k: f64, ph: f64| -> Vec<f64> {
        x.iter()
            .map(|v| k * (1.0 - (-v / 3e5).exp()) + 0.15 * (v / 7e3 + ph).sin())
            .collect()
    };
    let series = |label: &str, k: f64, ph: f64| Series {
        label: label.into(),
        x: x.clone(),
        mean: smooth(&noisy(k, ph), 5),
        std: Some(x.iter().map(|v| 0.05 + 0.1 * (1.0 - v / 1e6)).collect()),
        band: None,
    };
    let len = |label: &str, k: f64| Series {
        label: label.into(),
        x: x.clone(),
        mean: x
            .iter()
            .map(|v| 1000.0 * (-v / (k * 2e5)).exp() + 60.0)
            .collect(),
        std: Some(x.iter().map(|v| 80.0 * (-v / 4e5).exp() + 10.0).collect()),
        band: None,
    };
    plot_curves(
        &[
            CurvePanel {
                title: "Cumulative reward".into(),
                x_label: "environment steps".into(),
                y_label: "return".into(),
                series: vec![series("RE-PPO", 1.0, 0.0), series("PPO", 0.7, 1.0)],
            },
            CurvePanel {
                title: "Episode length".into(),
                x_label: "environment steps".into(),
                y_label: "steps".into(),
                series: vec![len("RE-PPO", 1.0), len("PPO", 2.0)],
            },
        ],
        &dir.join("curves.png"),
    )?;
    for (t, name) in traces.iter().zip(["B", "City"]) {
        println!(
            "{name}: {:?} after {} steps",
            t.summary.outcome, t.summary.length
        );
    }
    println!("wrote {}", dir.display());
    Ok(())
}
