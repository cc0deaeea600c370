//! `STUDY.md`, `study.json` and the study's figures: interquartile means with stratified
//! bootstrap intervals along the ladder, probabilities of improvement for every claim
//! of the paper, performance profiles, sample efficiency, learning curves, a verdict.

use crate::error::LabError;
use crate::grid::{fmt_duration, run_dir, run_seconds, RunSpec};
use crate::rliable::{iqm_interval, poi_interval};
use crate::study::{evals, long_grid, main_grid, Rung, StudyConfig, LONG_METHODS};
use crate::study_ladder::{curve, scores, verdict, Ladder, Salts, Verdicts};
use crate::study_sections::{
    against_baselines_section, budget_line, control_section, flown, ij, iv, recipe_section,
    row_budget, seeds_line, spl_section,
};
use crate::RunInfo;
use reppo_ppo::io::write_atomic;
use reppo_ppo::{EvalReport, Method};
use reppo_sim::RewardSet;
use reppo_viz::{CurvePanel, Series};
use serde_json::{json, Value};
use std::path::Path;

/// The file summing the wall time of every invocation that worked on a study folder.
pub const WALL_FILE: &str = "wall.json";

/// Adds `seconds` to the folder's wall-time record; returns the total and the number of
/// invocations (a rerun that only rewrites the report adds its few seconds and counts).
pub(crate) fn add_wall_time(root: &Path, seconds: f64) -> Result<(f64, u64), LabError> {
    let path = root.join(WALL_FILE);
    let (before, k) = match std::fs::read_to_string(&path) {
        Ok(text) => {
            let v: serde_json::Value =
                serde_json::from_str(&text).map_err(|source| LabError::BadResult {
                    path: path.clone(),
                    source,
                })?;
            (
                v["seconds"].as_f64().unwrap_or(0.0),
                v["invocations"].as_u64().unwrap_or(0),
            )
        }
        Err(_) => (0.0, 0),
    };
    let total = before + seconds;
    let v = serde_json::json!({"seconds": total, "invocations": k + 1});
    write_atomic(&path, v.to_string().as_bytes())?;
    Ok((total, k + 1))
}

/// Writes `STUDY.md`, `study.json` and the figures into `root`; `long` are the rungs of
/// the long-budget column.
pub fn write_study_report(
    root: &Path,
    cfg: &StudyConfig,
    long: &[&str],
    info: &RunInfo,
) -> Result<(), LabError> {
    write_study_report_with(root, cfg, long, info, None)
}

/// [`write_study_report`], with a section holding every learned cell against the same
/// cell of the study in `control` (same rungs, methods' names, seeds and held-out
/// episodes: a learning aid's ablation arm against the recipe study it adds to).
pub fn write_study_report_with(
    root: &Path,
    cfg: &StudyConfig,
    long: &[&str],
    info: &RunInfo,
    control: Option<&Path>,
) -> Result<(), LabError> {
    let rungs = cfg.rungs();
    let methods = cfg.methods();
    let all_runs: Vec<_> = main_grid(cfg)
        .into_iter()
        .chain(long_grid(cfg, long))
        .collect();
    let compute: f64 = all_runs
        .iter()
        .filter_map(|r| run_seconds(&run_dir(root, r)))
        .sum();
    let (wall_total, invocations) = add_wall_time(root, info.wall_seconds)?;
    let mut md = header_section(cfg, long, info, compute, (wall_total, invocations), &rungs);
    let mut out =
        json!({"info": info, "config": cfg, "long_rungs": long, "compute_seconds": compute});
    out["runs"] = per_run_scores(root, &all_runs)?;
    out["rungs"] = json!(rungs.iter().map(|r| r.name).collect::<Vec<_>>());

    let ladder = Ladder {
        cfg,
        root,
        rungs: &rungs,
        methods: &methods,
    };
    let mut salts = Salts::new();
    let mut verdicts = Verdicts::default();
    md.extend(ladder.success_section(&mut salts, &mut out)?);
    md.extend(ladder.improvement_section(&mut salts, &mut verdicts, &mut out)?);
    md.extend(against_baselines_section(cfg, root, &rungs, &mut out)?);
    md.extend(spl_section(cfg, root, &rungs, &mut out)?);
    if let Some(c) = control {
        md.extend(control_section(cfg, root, c, &rungs, &mut out)?);
    }
    md.extend(ladder.reward_section(&mut salts, &mut verdicts, &mut out)?);
    md.extend(ladder.profiles_section(&mut salts, &mut out)?);
    md.extend(ladder.auc_section(&mut salts, &mut verdicts, &mut out)?);
    md.extend(curves_section(&ladder, long)?);
    md.extend(long_budget_section(&ladder, long, &mut salts, &mut out)?);
    md.extend(verdicts.section(&mut out));
    md.extend(flown_section(&ladder)?);
    md.extend(reading_section(root));
    write_atomic(
        &root.join("study.json"),
        serde_json::to_string_pretty(&out)
            .expect("serialises")
            .as_bytes(),
    )?;
    write_atomic(&root.join("STUDY.md"), (md.join("\n") + "\n").as_bytes())?;
    Ok(())
}

/// The report's head: title, command, machine and compute, seeds, budgets, statistics
/// and provenance lines, the ladder's table and (under a recipe) the recipe's section.
/// `wall` is the folder's summed wall time and its number of invocations.
fn header_section(
    cfg: &StudyConfig,
    long: &[&str],
    info: &RunInfo,
    compute: f64,
    wall: (f64, u64),
    rungs: &[Rung],
) -> Vec<String> {
    let (wall_total, invocations) = wall;
    let mut md = vec![
        match &cfg.recipe {
            Some(r) => format!(
                "# Where does representation enhancement matter? Under the recipe `{}`",
                r.name
            ),
            None => "# Where does representation enhancement matter?".to_string(),
        },
        String::new(),
        format!("- Command: `{}`", info.command),
        format!(
            "- Machine: {} CPU cores{}; compute time of the runs {} (summed over runs, {} at a time); wall time {} summed over the {} invocations that wrote this report (`{}`; this one {})",
            info.cores,
            cpu_model().map(|m| format!(" ({m})")).unwrap_or_default(),
            fmt_duration(compute),
            cfg.jobs.max(1),
            fmt_duration(wall_total),
            invocations,
            WALL_FILE,
            fmt_duration(info.wall_seconds)
        ),
        seeds_line(cfg),
        budget_line(cfg, long),
        "- Statistics (Agarwal et al., NeurIPS 2021; checked against `rliable` in `crates/python/tests/test_rliable.py`): the score of a run is its success rate on the held-out episodes; per rung the interquartile mean (IQM) of the runs with a 95% stratified-bootstrap interval (10,000 resamples); `P(X > Y)`, the probability that a run of X beats a run of Y, with its interval; performance profiles; and sample efficiency as the area under the training success curve (AUC). A claim **holds** on a rung when the interval of `P(X > Y)` lies above 0.5, is **reversed** when it lies below, and is **undecided** otherwise.".into(),
        if cfg.recipe.is_some() {
            "- The ladder, the recipe's resolution per method, budgets, seeds, methods and metrics were fixed in `crates/lab/src/study.rs` (`StudyRecipe`) and committed before any result was seen. Generated by `reppo study --recipe`; do not edit by hand.".into()
        } else {
            "- The ladder, budgets, seeds, methods, metrics and the rule picking the long-budget rungs were fixed in `crates/lab/src/study.rs` and committed before any result was seen. Generated by `reppo study`; do not edit by hand.".into()
        },
        String::new(),
        "## The ladder".into(),
        String::new(),
        "| # | rung | what changes | why | budget | seeds |".into(),
        "|---|---|---|---|---|---|".into(),
    ];
    for (i, r) in rungs.iter().enumerate() {
        md.push(format!(
            "| {i} | `{}` | {} | {} | {} | {} |",
            r.name,
            r.change,
            r.why,
            row_budget(cfg, r),
            cfg.seeds_of(r)
        ));
    }
    md.push(String::new());
    if let Some(recipe) = &cfg.recipe {
        md.extend(recipe_section(recipe));
    }
    md
}
/// `## Learning curves`: training success binned over the budget (mean +- std over
/// seeds) per method, on the paper's rungs (every rung under a recipe) and the
/// long-budget column, as `study_curves.png`.
fn curves_section(ladder: &Ladder<'_>, long: &[&str]) -> Result<Vec<String>, LabError> {
    let (cfg, root, rungs, methods) = (ladder.cfg, ladder.root, ladder.rungs, ladder.methods);
    let mut md = Vec::new();
    let bins = 40usize;
    let mut panels = Vec::new();
    let mut cells: Vec<(String, String, Vec<Method>)> = rungs
        .iter()
        .filter(|r| cfg.is_paper_rung(r) || cfg.recipe.is_some())
        .map(|r| (r.name.to_string(), r.name.to_string(), methods.to_vec()))
        .collect();
    for l in long {
        cells.push((format!("{l}-long"), l.to_string(), LONG_METHODS.to_vec()));
    }
    let everything: Vec<_> = main_grid(cfg)
        .into_iter()
        .chain(long_grid(cfg, long))
        .collect();
    for (cell, rung, methods) in &cells {
        let mut series = Vec::new();
        for m in methods {
            let runs: Vec<_> = everything
                .iter()
                .filter(|x| {
                    x.name.starts_with(&format!("{cell}/"))
                        && x.method == *m
                        && x.rewards == RewardSet::ASN
                })
                .collect();
            if runs.is_empty() {
                continue;
            }
            let steps = runs[0].steps;
            let curves: Vec<Vec<f64>> = runs
                .iter()
                .map(|x| curve(&run_dir(root, x), steps, bins))
                .collect::<Result<_, _>>()?;
            let (mut mean, mut sd) = (Vec::new(), Vec::new());
            for b in 0..bins {
                let v: Vec<f64> = curves
                    .iter()
                    .map(|c| c[b])
                    .filter(|x| x.is_finite())
                    .collect();
                let (mu, s) = if v.is_empty() {
                    (f64::NAN, f64::NAN)
                } else {
                    crate::stats::mean_std(&v)
                };
                mean.push(mu);
                sd.push(s);
            }
            series.push(Series {
                label: m.label().into(),
                x: (0..bins)
                    .map(|b| (b as f64 + 0.5) * steps as f64 / bins as f64)
                    .collect(),
                mean,
                std: Some(sd),
                band: None,
            });
        }
        panels.push(CurvePanel {
            title: format!(
                "`{rung}`{}: training success",
                if cell.ends_with("-long") {
                    ", long budget"
                } else {
                    ""
                }
            ),
            x_label: "training step".into(),
            y_label: "success (mean +- std over seeds)".into(),
            series,
        });
    }
    let fig = root.join("study_curves.png");
    reppo_viz::plot_curves(&panels, &fig)
        .map_err(|source| LabError::Picture { path: fig, source })?;
    md.push("## Learning curves".into());
    md.push(String::new());
    md.push(if cfg.recipe.is_some() {
        "Training success (sampled actions, binned over the budget, mean +- std over seeds) on every rung.".to_string()
    } else {
        format!(
        "Training success (binned over the budget, mean +- std over seeds) on the paper's worlds and, with {}x the budget, on {}: does a gap at the paper's budget close, widen or reverse?",
        cfg.long_factor,
        long.join(", ")
    )});
    md.push(String::new());
    md.push("![learning curves](study_curves.png)".into());
    md.push(String::new());
    Ok(md)
}

/// The held-out success at the long budget against the paper's budget (none when the
/// study has no long-budget column); sets `out["long_budget"]`.
fn long_budget_section(
    ladder: &Ladder<'_>,
    long: &[&str],
    salts: &mut Salts,
    out: &mut Value,
) -> Result<Vec<String>, LabError> {
    let (cfg, root) = (ladder.cfg, ladder.root);
    let mut md = Vec::new();
    if cfg.long_factor <= 0.0 {
        return Ok(md);
    }
    md.push(
        "Held-out success at the long budget (IQM, 95% interval) against the paper's budget:"
            .into(),
    );
    md.push(String::new());
    md.push("| rung | method | paper's budget | long budget | P(long > paper's) |".into());
    md.push("|---|---|---|---|---|".into());
    let mut long_json = json!({});
    for l in long {
        for m in LONG_METHODS {
            let short = scores(&evals(cfg, root, l, m, RewardSet::ASN, "eval.json")?);
            let lng = scores(&evals(
                cfg,
                root,
                &format!("{l}-long"),
                m,
                RewardSet::ASN,
                "eval.json",
            )?);
            let salt = salts.take(3);
            let (a, b) = (
                iqm_interval(std::slice::from_ref(&short), salt),
                iqm_interval(std::slice::from_ref(&lng), salt + 1),
            );
            let p = poi_interval(&[lng], &[short], salt + 2);
            md.push(format!(
                "| `{l}` | {} | {} | {} | {} |",
                m.label(),
                iv(&a),
                iv(&b),
                iv(&p)
            ));
            long_json[*l][m.name()] =
                json!({"paper_budget": ij(&a), "long_budget": ij(&b), "p_long_better": ij(&p)});
        }
        let re = scores(&evals(
            cfg,
            root,
            &format!("{l}-long"),
            Method::RE_PPO,
            RewardSet::ASN,
            "eval.json",
        )?);
        let dr = scores(&evals(
            cfg,
            root,
            &format!("{l}-long"),
            Method::DRPAR_PPO,
            RewardSet::ASN,
            "eval.json",
        )?);
        let p = poi_interval(&[re], &[dr], salts.take(1));
        md.push(format!(
            "| `{l}` | P(RE-PPO > DRPAR-PPO) at the long budget | | | {} ({}) |",
            iv(&p),
            verdict(&p)
        ));
        long_json[*l]["P(RE-PPO > DRPAR-PPO)"] = ij(&p);
    }
    md.push(String::new());
    out["long_budget"] = long_json;

    Ok(md)
}

/// `## What the policies do`: two held-out episodes flown by seed 1 of each method
/// [`flown`] names, drawn.
fn flown_section(ladder: &Ladder<'_>) -> Result<Vec<String>, LabError> {
    let (cfg, root, rungs) = (ladder.cfg, ladder.root, ladder.rungs);
    let mut md = Vec::new();
    md.push("## What the policies do".into());
    md.push(String::new());
    for &(rung_name, m) in flown(cfg) {
        let Some(rung) = rungs.iter().find(|r| r.name == rung_name) else {
            continue;
        };
        let Some(r) = main_grid(cfg).into_iter().find(|x| {
            x.world == rung_name && x.method == m && x.seed == 1 && x.rewards == RewardSet::ASN
        }) else {
            continue;
        };
        let ck = reppo_ppo::checkpoint::load(&reppo_run::latest_checkpoint(&run_dir(root, &r)))?;
        let mut pilot =
            reppo_ppo::NetPilot::mean(&ck.model, m.name(), ck.config.net_spec().obs_mode);
        let traces = reppo_ppo::eval::fly(&mut pilot, &rung.sim, 1001, 2);
        let name = format!("study_fly_{}_{}.png", rung_name, m.name());
        let path = root.join(&name);
        reppo_viz::render_episodes_figure(&traces, 4, &path)
            .map_err(|source| LabError::Picture { path, source })?;
        md.push(format!(
            "{} (seed 1) in `{rung_name}`, two held-out episodes ({}): ",
            m.label(),
            traces
                .iter()
                .map(|t| format!("{} in {} steps", t.summary.outcome.name(), t.summary.length))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        md.push(String::new());
        md.push(format!("![{} in {rung_name}]({name})", m.label()));
        md.push(String::new());
    }
    Ok(md)
}

/// `## Reading`: the hand-written `study_notes.md` of the folder, when there is one.
fn reading_section(root: &Path) -> Vec<String> {
    match std::fs::read_to_string(root.join("study_notes.md")) {
        Ok(text) => vec![
            "## Reading".into(),
            String::new(),
            text.trim_end().to_string(),
            String::new(),
        ],
        Err(_) => Vec::new(),
    }
}

/// Every run's own scores (so anyone can recompute the statistics): its cell, method,
/// rewards, seed, budget and held-out outcome rates with the mean and the sampled
/// action, in grid order.
fn per_run_scores(root: &Path, runs: &[RunSpec]) -> Result<serde_json::Value, LabError> {
    let read = |path: std::path::PathBuf| -> Result<EvalReport, LabError> {
        let bytes = std::fs::read(&path).map_err(LabError::io("cannot read", &path))?;
        serde_json::from_slice(&bytes).map_err(|source| LabError::BadResult { path, source })
    };
    let rates = |e: &EvalReport| {
        json!({
            "episodes": e.episodes,
            "success_rate": e.success_rate,
            "collision_rate": e.collision_rate,
            "timeout_rate": e.timeout_rate,
            "mean_length": e.mean_length,
            "spl": e.spl,
        })
    };
    let mut out = Vec::with_capacity(runs.len());
    for r in runs {
        let dir = run_dir(root, r);
        let mean = read(dir.join("eval.json"))?;
        let sampled = read(dir.join(crate::study::SAMPLED))?;
        out.push(json!({
            "run": r.name,
            "cell": r.name.split('/').next().unwrap_or(&r.world),
            "world": r.world,
            "method": r.method.label(),
            "rewards": r.rewards.name(),
            "seed": r.seed,
            "steps": r.steps,
            "mean_action": rates(&mean),
            "sampled": rates(&sampled),
        }));
    }
    Ok(serde_json::Value::Array(out))
}

/// The CPU model from `/proc/cpuinfo`, if readable.
fn cpu_model() -> Option<String> {
    let text = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    text.lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .map(|s| s.trim().to_string())
}
