//! `STUDY.md`, `study.json` and the study's figures: interquartile means with stratified
//! bootstrap intervals along the ladder, probabilities of improvement for every claim
//! of the paper, performance profiles, sample efficiency, learning curves, a verdict.

use crate::error::LabError;
use crate::grid::{fmt_duration, run_dir, run_seconds, RunSpec};
use crate::rliable::{iqm_interval, poi_interval, profile_intervals, Interval};
use crate::study::{baseline_evals, evals, long_grid, main_grid, Rung, StudyConfig, LONG_METHODS};
use crate::study_sections::{
    against_baselines_section, budget_line, control_section, flown, ij, iv, recipe_section,
    row_budget, seeds_line, spl_section,
};
use crate::RunInfo;
use reppo_ppo::io::write_atomic;
use reppo_ppo::{EvalReport, Method};
use reppo_sim::RewardSet;
use reppo_viz::{CurvePanel, Series};
use serde_json::json;
use std::path::Path;

/// Per-run scores of evaluations: the success rate.
fn scores(ev: &[EvalReport]) -> Vec<f64> {
    ev.iter().map(|e| e.success_rate).collect()
}

/// The area under a run's training success curve: the fraction of successful training
/// episodes in each of `bins` equal spans of the budget, averaged (1 = every episode a
/// success from the first step; the paper's "faster convergence").
fn auc(dir: &Path, steps: u64, bins: usize) -> Result<f64, LabError> {
    let rows = reppo_run::read_episodes(dir)?;
    let mut sum = vec![(0.0, 0usize); bins];
    for e in rows {
        let b = ((e.global_step as f64 / steps as f64 * bins as f64) as usize).min(bins - 1);
        sum[b].0 += f64::from(u8::from(e.outcome == reppo_sim::Outcome::Success));
        sum[b].1 += 1;
    }
    Ok(sum
        .iter()
        .map(|(s, n)| if *n > 0 { s / *n as f64 } else { 0.0 })
        .sum::<f64>()
        / bins as f64)
}

/// The binned training success curve of a run (`bins` points).
fn curve(dir: &Path, steps: u64, bins: usize) -> Result<Vec<f64>, LabError> {
    let rows = reppo_run::read_episodes(dir)?;
    let mut sum = vec![(0.0, 0usize); bins];
    for e in rows {
        let b = ((e.global_step as f64 / steps as f64 * bins as f64) as usize).min(bins - 1);
        sum[b].0 += f64::from(u8::from(e.outcome == reppo_sim::Outcome::Success));
        sum[b].1 += 1;
    }
    Ok(sum
        .iter()
        .map(|(s, n)| if *n > 0 { s / *n as f64 } else { f64::NAN })
        .collect())
}

/// The paper's claims, as (text, X, Y): X should beat Y.
const CLAIMS: [(&str, Method, Method); 4] = [
    ("RE-PPO > OMI-PPO", Method::RE_PPO, Method::OMI_PPO),
    ("RE-PPO > DRPAR-PPO", Method::RE_PPO, Method::DRPAR_PPO),
    ("OMI-PPO > PPO", Method::OMI_PPO, Method::PPO),
    ("DRPAR-PPO > PPO", Method::DRPAR_PPO, Method::PPO),
];

/// A verdict from an interval of `P(X > Y)`.
fn verdict(p: &Interval) -> &'static str {
    if p.lo > 0.5 {
        "holds"
    } else if p.hi < 0.5 {
        "reversed"
    } else {
        "undecided"
    }
}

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
    let all_runs: Vec<_> = main_grid(cfg)
        .into_iter()
        .chain(long_grid(cfg, long))
        .collect();
    let compute: f64 = all_runs
        .iter()
        .filter_map(|r| run_seconds(&run_dir(root, r)))
        .sum();
    let (wall_total, invocations) = add_wall_time(root, info.wall_seconds)?;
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
    let mut out =
        json!({"info": info, "config": cfg, "long_rungs": long, "compute_seconds": compute});
    out["runs"] = per_run_scores(root, &all_runs)?;
    out["rungs"] = json!(rungs.iter().map(|r| r.name).collect::<Vec<_>>());

    // Success along the ladder.
    let mut per_method: Vec<(String, Vec<Interval>, Vec<Interval>)> = Vec::new();
    let mut salt = 1000u64;
    let methods = cfg.methods();
    for &m in &methods {
        let (mut mean_a, mut sampled) = (Vec::new(), Vec::new());
        for r in &rungs {
            let ev = evals(cfg, root, r.name, m, RewardSet::ASN, "eval.json")?;
            let sv = evals(cfg, root, r.name, m, RewardSet::ASN, crate::study::SAMPLED)?;
            salt += 2;
            mean_a.push(iqm_interval(&[scores(&ev)], salt));
            sampled.push(iqm_interval(&[scores(&sv)], salt + 1));
        }
        per_method.push((m.label().to_string(), mean_a, sampled));
    }
    for p in reppo_pilots::PILOTS {
        let mut v = Vec::new();
        for r in &rungs {
            salt += 1;
            v.push(iqm_interval(
                &[scores(&baseline_evals(cfg, root, r, p)?)],
                salt,
            ));
        }
        per_method.push((format!("`{p}`"), v.clone(), v));
    }
    md.push("## Success along the ladder".into());
    md.push(String::new());
    let x: Vec<f64> = (0..rungs.len()).map(|i| i as f64).collect();
    let series = |sampled: bool| -> Vec<Series> {
        per_method
            .iter()
            .map(|(label, a, s)| {
                let v = if sampled { s } else { a };
                Series {
                    label: label.trim_matches('`').to_string(),
                    x: x.clone(),
                    mean: v.iter().map(|i| i.point).collect(),
                    std: None,
                    band: Some((
                        v.iter().map(|i| i.lo).collect(),
                        v.iter().map(|i| i.hi).collect(),
                    )),
                }
            })
            .collect()
    };
    let fig = root.join("study_success.png");
    reppo_viz::plot_curves(
        &[
            CurvePanel {
                title: "Success (IQM, 95% CI), mean action".into(),
                x_label: "rung".into(),
                y_label: "success".into(),
                series: series(false),
            },
            CurvePanel {
                title: "Success (IQM, 95% CI), sampled actions".into(),
                x_label: "rung".into(),
                y_label: "success".into(),
                series: series(true),
            },
        ],
        &fig,
    )
    .map_err(|source| LabError::Picture { path: fig, source })?;
    md.push("![success along the ladder](study_success.png)".into());
    md.push(String::new());
    md.push(format!(
        "Rungs on the x axis: {}.",
        rungs
            .iter()
            .enumerate()
            .map(|(i, r)| format!("{i} `{}`", r.name))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    md.push(String::new());
    for (title, sampled) in [("mean action", false), ("sampled actions", true)] {
        md.push(format!(
            "Success rate, IQM over runs with 95% interval ({title}):"
        ));
        md.push(String::new());
        md.push(format!(
            "| rung | {} |",
            per_method
                .iter()
                .map(|p| p.0.clone())
                .collect::<Vec<_>>()
                .join(" | ")
        ));
        md.push(format!("|---|{}", "---|".repeat(per_method.len())));
        for (ri, r) in rungs.iter().enumerate() {
            let cells: Vec<String> = per_method
                .iter()
                .map(|(_, a, s)| iv(if sampled { &s[ri] } else { &a[ri] }))
                .collect();
            md.push(format!("| `{}` | {} |", r.name, cells.join(" | ")));
        }
        md.push(String::new());
    }
    out["success"] = json!(per_method
        .iter()
        .map(|(l, a, s)| (l.clone(), json!({"mean_action": a.iter().map(ij).collect::<Vec<_>>(), "sampled": s.iter().map(ij).collect::<Vec<_>>()})))
        .collect::<serde_json::Map<_, _>>());

    // Probability of improvement.
    md.push("## Probability of improvement".into());
    md.push(String::new());
    md.push("`P(X > Y)` per rung, with 95% interval (mean action); in bold where the claim holds or is reversed.".into());
    md.push(String::new());
    let mut claim_cols: Vec<(String, Method, Method)> = CLAIMS
        .iter()
        .map(|(t, a, b)| (t.to_string(), *a, *b))
        .collect();
    claim_cols.push(("RE-PPO > PPO".into(), Method::RE_PPO, Method::PPO));
    claim_cols.push((
        "RE-PPO-Attn > RE-PPO".into(),
        Method::RE_PPO_ATTN,
        Method::RE_PPO,
    ));
    claim_cols.retain(|(_, a, b)| methods.contains(a) && methods.contains(b));
    md.push(format!(
        "| rung | {} |",
        claim_cols
            .iter()
            .map(|c| c.0.clone())
            .collect::<Vec<_>>()
            .join(" | ")
    ));
    md.push(format!("|---|{}", "---|".repeat(claim_cols.len())));
    let mut verdicts: Vec<(String, Vec<(String, &'static str)>)> = claim_cols
        .iter()
        .map(|c| (c.0.clone(), Vec::new()))
        .collect();
    let mut poi_json = json!({});
    for r in &rungs {
        let mut cells = Vec::new();
        for (ci, (text, a, b)) in claim_cols.iter().enumerate() {
            let x = scores(&evals(cfg, root, r.name, *a, RewardSet::ASN, "eval.json")?);
            let y = scores(&evals(cfg, root, r.name, *b, RewardSet::ASN, "eval.json")?);
            salt += 1;
            let p = poi_interval(&[x], &[y], salt);
            let v = verdict(&p);
            cells.push(if v == "undecided" {
                iv(&p)
            } else {
                format!("**{}**", iv(&p))
            });
            verdicts[ci].1.push((r.name.to_string(), v));
            poi_json[r.name][text.as_str()] = ij(&p);
        }
        md.push(format!("| `{}` | {} |", r.name, cells.join(" | ")));
    }
    md.push(String::new());
    out["probability_of_improvement"] = poi_json;

    md.extend(against_baselines_section(cfg, root, &rungs, &mut out)?);
    md.extend(spl_section(cfg, root, &rungs, &mut out)?);
    if let Some(c) = control {
        md.extend(control_section(cfg, root, c, &rungs, &mut out)?);
    }

    // Reward study.
    let reward_rungs: Vec<&Rung> = rungs.iter().filter(|r| cfg.is_paper_rung(r)).collect();
    if !reward_rungs.is_empty() {
        md.push("## Reward combinations (RE-PPO, the paper's worlds)".into());
        md.push(String::new());
        md.push(format!(
            "{} seeds each; success IQM with 95% interval and `P(X > Y)`:",
            cfg.paper_seeds
        ));
        md.push(String::new());
        md.push("| world | ASN | AS | AN | SN | P(ASN > AS) | P(AS > AN) | P(AN > SN) |".into());
        md.push("|---|---|---|---|---|---|---|---|".into());
        let sets = [RewardSet::ASN, RewardSet::AS, RewardSet::AN, RewardSet::SN];
        let mut reward_json = json!({});
        for r in reward_rungs {
            let sc: Vec<Vec<f64>> = sets
                .iter()
                .map(|s| {
                    evals(cfg, root, r.name, Method::RE_PPO, *s, "eval.json").map(|e| scores(&e))
                })
                .collect::<Result<_, _>>()?;
            let mut cells = Vec::new();
            for (k, s) in sc.iter().enumerate() {
                salt += 1;
                let i = iqm_interval(std::slice::from_ref(s), salt);
                cells.push(iv(&i));
                reward_json[r.name][sets[k].name()] = ij(&i);
            }
            for (k, text) in [(0usize, "ASN > AS"), (1, "AS > AN"), (2, "AN > SN")] {
                salt += 1;
                let p = poi_interval(&[sc[k].clone()], &[sc[k + 1].clone()], salt);
                cells.push(format!("{} ({})", iv(&p), verdict(&p)));
                reward_json[r.name][format!("P({text})")] = ij(&p);
                if let Some(v) = verdicts.iter_mut().find(|v| v.0 == text) {
                    v.1.push((r.name.to_string(), verdict(&p)));
                } else {
                    verdicts.push((text.to_string(), vec![(r.name.to_string(), verdict(&p))]));
                }
            }
            md.push(format!("| `{}` | {} |", r.name, cells.join(" | ")));
        }
        md.push(String::new());
        out["reward_study"] = reward_json;
    }

    // Performance profiles, pooled over rungs (each rung a task).
    let taus: Vec<f64> = (0..=20).map(|i| i as f64 / 20.0).collect();
    let mut prof_series = Vec::new();
    let mut prof_json = json!({});
    for &m in &methods {
        let data: Vec<Vec<f64>> = rungs
            .iter()
            .map(|r| evals(cfg, root, r.name, m, RewardSet::ASN, "eval.json").map(|e| scores(&e)))
            .collect::<Result<_, _>>()?;
        salt += 100;
        let prof = profile_intervals(&data, &taus, salt);
        prof_json[m.label()] = json!(prof.iter().map(ij).collect::<Vec<_>>());
        prof_series.push(Series {
            label: m.label().into(),
            x: taus.clone(),
            mean: prof.iter().map(|i| i.point).collect(),
            std: None,
            band: Some((
                prof.iter().map(|i| i.lo).collect(),
                prof.iter().map(|i| i.hi).collect(),
            )),
        });
    }
    let fig = root.join("study_profiles.png");
    reppo_viz::plot_curves(
        &[CurvePanel {
            title: "Performance profile over all rungs".into(),
            x_label: "success rate tau".into(),
            y_label: "fraction of runs above tau".into(),
            series: prof_series,
        }],
        &fig,
    )
    .map_err(|source| LabError::Picture { path: fig, source })?;
    md.push("## Performance profiles".into());
    md.push(String::new());
    md.push("The fraction of runs whose success rate exceeds `tau`, averaged over the rungs (each rung weighs the same), with 95% stratified-bootstrap bands. A curve above another everywhere is better on every threshold.".into());
    md.push(String::new());
    md.push("![performance profiles](study_profiles.png)".into());
    md.push(String::new());
    out["performance_profiles"] = json!({"tau": taus, "methods": prof_json});

    // Sample efficiency.
    md.push("## Sample efficiency (area under the training success curve)".into());
    md.push(String::new());
    md.push("AUC: the success fraction of the training episodes in each twentieth of the budget, averaged (IQM over runs, 95% interval), and `P(RE-PPO > X)` on it (the paper's \"faster convergence\").".into());
    md.push(String::new());
    md.push(format!(
        "| rung | {} | P(RE-PPO > PPO) | P(RE-PPO > DRPAR-PPO) |",
        methods
            .iter()
            .map(|m| m.label())
            .collect::<Vec<_>>()
            .join(" | ")
    ));
    md.push(format!("|---|{}---|---|", "---|".repeat(methods.len())));
    let mut auc_json = json!({});
    for r in &rungs {
        let runs: Vec<_> = main_grid(cfg)
            .into_iter()
            .filter(|x| x.world == r.name && x.rewards == RewardSet::ASN)
            .collect();
        let mut by_method = Vec::new();
        for &m in &methods {
            let v: Vec<f64> = runs
                .iter()
                .filter(|x| x.method == m)
                .map(|x| auc(&run_dir(root, x), x.steps, 20))
                .collect::<Result<_, _>>()?;
            by_method.push(v);
        }
        let mut cells = Vec::new();
        for (k, v) in by_method.iter().enumerate() {
            salt += 1;
            let i = iqm_interval(std::slice::from_ref(v), salt);
            cells.push(iv(&i));
            auc_json[r.name][methods[k].name()] = ij(&i);
        }
        let of = |m: Method| {
            methods
                .iter()
                .position(|x| *x == m)
                .map(|k| by_method[k].clone())
        };
        for (text, other) in [
            ("RE-PPO > PPO (AUC)", Method::PPO),
            ("RE-PPO > DRPAR-PPO (AUC)", Method::DRPAR_PPO),
        ] {
            let (Some(re), Some(y)) = (of(Method::RE_PPO), of(other)) else {
                continue;
            };
            salt += 1;
            let p = poi_interval(&[re], &[y], salt);
            cells.push(format!("{} ({})", iv(&p), verdict(&p)));
            auc_json[r.name][text] = ij(&p);
            if let Some(v) = verdicts.iter_mut().find(|v| v.0 == text) {
                v.1.push((r.name.to_string(), verdict(&p)));
            } else {
                verdicts.push((text.to_string(), vec![(r.name.to_string(), verdict(&p))]));
            }
        }
        md.push(format!("| `{}` | {} |", r.name, cells.join(" | ")));
    }
    md.push(String::new());
    out["auc"] = auc_json;

    // Learning curves: the paper's rungs and the long-budget column.
    let bins = 40usize;
    let mut panels = Vec::new();
    let mut cells: Vec<(String, String, Vec<Method>)> = rungs
        .iter()
        .filter(|r| cfg.is_paper_rung(r) || cfg.recipe.is_some())
        .map(|r| (r.name.to_string(), r.name.to_string(), methods.clone()))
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
    if cfg.long_factor > 0.0 {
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
                salt += 3;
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
            salt += 1;
            let p = poi_interval(&[re], &[dr], salt);
            md.push(format!(
                "| `{l}` | P(RE-PPO > DRPAR-PPO) at the long budget | | | {} ({}) |",
                iv(&p),
                verdict(&p)
            ));
            long_json[*l]["P(RE-PPO > DRPAR-PPO)"] = ij(&p);
        }
        md.push(String::new());
        out["long_budget"] = long_json;
    }

    // The verdict.
    md.push("## Verdict".into());
    md.push(String::new());
    md.push("| claim | holds on | reversed on | undecided on |".into());
    md.push("|---|---|---|---|".into());
    let mut verdict_json = json!({});
    for (claim, vs) in &verdicts {
        let pick = |k: &str| {
            let v: Vec<String> = vs
                .iter()
                .filter(|x| x.1 == k)
                .map(|x| format!("`{}`", x.0))
                .collect();
            if v.is_empty() {
                "-".to_string()
            } else {
                v.join(", ")
            }
        };
        md.push(format!(
            "| {claim} | {} | {} | {} |",
            pick("holds"),
            pick("reversed"),
            pick("undecided")
        ));
        verdict_json[claim.as_str()] = json!({"holds": pick("holds"), "reversed": pick("reversed"), "undecided": pick("undecided")});
    }
    md.push(String::new());
    out["verdict"] = verdict_json;

    // Flown episodes (pictures for the reading).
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
    let notes = root.join("study_notes.md");
    if let Ok(text) = std::fs::read_to_string(&notes) {
        md.push("## Reading".into());
        md.push(String::new());
        md.push(text.trim_end().to_string());
        md.push(String::new());
    }
    write_atomic(
        &root.join("study.json"),
        serde_json::to_string_pretty(&out)
            .expect("serialises")
            .as_bytes(),
    )?;
    write_atomic(&root.join("STUDY.md"), (md.join("\n") + "\n").as_bytes())?;
    Ok(())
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
