//! Beyond the paper: the Scenario-B models flown zero-shot in the committed example
//! scenes (`examples/scenes/`: a corridor maze, a dense forest, imported building
//! footprints), beside the oracle and the reactive rule on the same episodes.
//!
//! The experiment is fixed here, before its results were seen: the four methods' B
//! models with the ASN rewards (every seed of the grid), their latest checkpoint, the
//! mean action, `eval_episodes` episodes per model and scene from the model's own
//! evaluation seed (`1000 + seed`; the pilots fly the same episodes), the scenes exactly
//! as committed (embedded in the binary, so the report does not depend on the working
//! folder), and the run's own sensor, UAV and reward settings. Rates get the two-level
//! bootstrap of the other tables.

use crate::error::LabError;
use crate::grid::{run_dir, ReproduceConfig, RunSpec, DONE_FILE};
use crate::report::{est_json, indicators, load_eval, pct, RATES};
use crate::stats::bootstrap;
use reppo_ppo::eval::{evaluate, EvalReport};
use reppo_ppo::io::write_atomic;
use reppo_ppo::{checkpoint, Method};
use reppo_sim::{RewardSet, ScenarioKind, Scene, SimConfig};
use serde_json::{json, Value};
use std::path::Path;

/// The committed example scenes, by name.
pub const EXAMPLE_SCENES: [(&str, &str); 3] = [
    ("maze", include_str!("../../../examples/scenes/maze.toml")),
    (
        "forest",
        include_str!("../../../examples/scenes/forest.toml"),
    ),
    (
        "footprints",
        include_str!("../../../examples/scenes/footprints.toml"),
    ),
];

/// The example scene `name` as committed.
pub fn example_scene(name: &str) -> Option<Scene> {
    let (_, text) = EXAMPLE_SCENES.iter().find(|(n, _)| *n == name)?;
    let mut scene = Scene::from_toml(text).expect("a committed scene parses");
    scene.source = Some(format!("examples/scenes/{name}.toml"));
    Some(scene)
}

/// A model's zero-shot evaluation in scene `name`, in its run folder.
pub fn scene_eval_file(name: &str) -> String {
    format!("eval_scene_{name}.json")
}

/// A pilot's evaluation in scene `name` on seed `seed`'s episodes, under `baselines/`.
pub fn baseline_file(pilot: &str, name: &str, seed: u64) -> String {
    format!("{pilot}-scene-{name}-s{seed}.json")
}

/// The models flown: the four methods trained in B with ASN.
pub fn models(runs: &[RunSpec]) -> Vec<&RunSpec> {
    runs.iter()
        .filter(|r| {
            r.scenario == ScenarioKind::B
                && r.world == "b"
                && r.rewards == RewardSet::ASN
                && Method::ALL.contains(&r.method)
        })
        .collect()
}

fn write(path: &Path, r: &EvalReport) -> Result<(), LabError> {
    write_atomic(path, &serde_json::to_vec(r).expect("serialises"))?;
    Ok(())
}

/// Makes every zero-shot evaluation not yet written: each finished model (a run with
/// `DONE`) and each pilot, in each example scene. Returns how many were made.
pub fn run_evals(cfg: &ReproduceConfig, root: &Path, runs: &[RunSpec]) -> Result<usize, LabError> {
    let mut made = 0;
    for r in models(runs) {
        let dir = run_dir(root, r);
        if !dir.join(DONE_FILE).exists() {
            continue;
        }
        let todo: Vec<&str> = EXAMPLE_SCENES
            .iter()
            .map(|(n, _)| *n)
            .filter(|n| !dir.join(scene_eval_file(n)).exists())
            .collect();
        if todo.is_empty() {
            continue;
        }
        let ck = checkpoint::load(&reppo_run::latest_checkpoint(&dir))?;
        for name in todo {
            let mut sim = ck.config.sim.clone();
            sim.set_scene(example_scene(name).expect("a known scene"));
            let rep = evaluate(
                &ck.model,
                ck.method.name(),
                ck.config.net_spec().obs_mode,
                &sim,
                cfg.eval_episodes,
                ck.config.eval_seed,
                false,
            );
            write(&dir.join(scene_eval_file(name)), &rep)?;
            made += 1;
        }
    }
    let base = root.join("baselines");
    for (name, _) in EXAMPLE_SCENES {
        let mut sim = SimConfig::for_scenario(ScenarioKind::B);
        sim.reward.set = RewardSet::ASN;
        sim.set_scene(example_scene(name).expect("a known scene"));
        made += crate::grid::write_baselines(&sim, cfg.seeds, cfg.eval_episodes, |pilot, seed| {
            base.join(baseline_file(pilot, name, seed))
        })?;
    }
    Ok(made)
}

/// The report's section (Markdown lines) and its `results.json` part, from the
/// evaluations [`run_evals`] wrote; `None` when none are there.
pub fn section(
    cfg: &ReproduceConfig,
    root: &Path,
    runs: &[RunSpec],
) -> Result<Option<(Vec<String>, Value)>, LabError> {
    let models = models(runs);
    // (label, key, per-scene evaluations)
    let mut rows: Vec<(String, String, Vec<Vec<EvalReport>>)> = Vec::new();
    for m in Method::ALL {
        let mine: Vec<&&RunSpec> = models.iter().filter(|r| r.method == m).collect();
        let mut per_scene = Vec::new();
        for (name, _) in EXAMPLE_SCENES {
            let files: Vec<_> = mine
                .iter()
                .map(|r| run_dir(root, r).join(scene_eval_file(name)))
                .filter(|p| p.exists())
                .collect();
            per_scene.push(
                files
                    .iter()
                    .map(|p| load_eval(p))
                    .collect::<Result<Vec<_>, _>>()?,
            );
        }
        rows.push((m.label().to_string(), m.name().to_string(), per_scene));
    }
    for pilot in reppo_pilots::GRID_BASELINES {
        let mut per_scene = Vec::new();
        for (name, _) in EXAMPLE_SCENES {
            let files: Vec<_> = (1..=cfg.seeds as u64)
                .map(|s| root.join("baselines").join(baseline_file(pilot, name, s)))
                .filter(|p| p.exists())
                .collect();
            per_scene.push(
                files
                    .iter()
                    .map(|p| load_eval(p))
                    .collect::<Result<Vec<_>, _>>()?,
            );
        }
        rows.push((format!("`{pilot}`"), pilot.to_string(), per_scene));
    }
    if rows.iter().all(|(_, _, s)| s.iter().all(Vec::is_empty)) {
        return Ok(None);
    }
    let mut md = vec![
        "## Zero-shot in user scenes (beyond the paper)".to_string(),
        String::new(),
        format!(
            "The Scenario-B models (ASN rewards, every seed, mean action) flown without retraining in the committed example scenes (`examples/scenes/`, pictures in docs/SCENES.md), {} episodes per model and scene on the model's own evaluation seeds; the pilots fly the same episodes. The design was fixed before the results were seen (`crates/lab/src/zero_shot.rs`). Success / collision rate (timeouts are the rest), 95% bootstrap intervals.",
            cfg.eval_episodes
        ),
        String::new(),
    ];
    let mut header = vec!["policy".to_string()];
    for (name, _) in EXAMPLE_SCENES {
        header.push(format!("{name} SR"));
        header.push(format!("{name} CR"));
    }
    md.push(format!("| {} |", header.join(" | ")));
    md.push(format!("|{}", "---|".repeat(header.len())));
    let mut out = json!({});
    for (ri, (label, key, per_scene)) in rows.iter().enumerate() {
        let mut cells = vec![label.clone()];
        for (si, ((name, _), ev)) in EXAMPLE_SCENES.iter().zip(per_scene).enumerate() {
            if ev.is_empty() {
                cells.extend(["-".to_string(), "-".to_string()]);
                continue;
            }
            let salt = 5000 + 16 * ri as u64 + 256 * si as u64;
            let mut mj = json!({"seeds": ev.len()});
            for (k, o) in RATES.iter().enumerate() {
                let e = bootstrap(&indicators(ev, *o), salt + k as u64);
                mj[["success_rate", "timeout_rate", "collision_rate"][k]] = est_json(&e);
                if k != 1 {
                    cells.push(pct(&e));
                }
            }
            out[name][key] = mj;
        }
        md.push(format!("| {} |", cells.join(" | ")));
    }
    md.push(String::new());
    Ok(Some((md, out)))
}
