//! Sections of the study's report that differ between the study at the paper's settings
//! and the study under a recipe, and the ones both share beyond the paper's statistics
//! (against the hand-written rule, path efficiency). Each returns its Markdown lines and
//! writes its numbers into the report's JSON.
//!
//! The bootstrap of each section draws from its own salt range, so adding a section never
//! moves the intervals of another.

use crate::error::LabError;
use crate::rliable::{iqm_interval, poi_interval, Interval};
use crate::study::{baseline_evals, budget, evals, Rung, StudyConfig, StudyRecipe, LONG_METHODS};
use reppo_ppo::{EvalReport, Method};
use reppo_sim::RewardSet;
use serde_json::{json, Value};
use std::path::Path;

/// The hand-written rule every learned method is held against.
pub const RULE: &str = "reactive";

/// An interval as the reports print it (`n/a` for no data).
pub(crate) fn iv(i: &Interval) -> String {
    if i.point.is_nan() {
        return "n/a".into();
    }
    format!("{:.2} [{:.2}, {:.2}]", i.point, i.lo, i.hi)
}

/// An interval as the reports' JSON holds it.
pub(crate) fn ij(i: &Interval) -> Value {
    json!({"point": i.point, "lo": i.lo, "hi": i.hi})
}

fn success(ev: &[EvalReport]) -> Vec<f64> {
    ev.iter().map(|e| e.success_rate).collect()
}

fn spl(ev: &[EvalReport]) -> Vec<f64> {
    ev.iter().map(|e| e.spl).collect()
}

/// The header line on seeds and evaluation episodes.
pub fn seeds_line(cfg: &StudyConfig) -> String {
    if cfg.recipe.is_some() {
        format!(
            "- Seeds per cell: {} on every rung; {} held-out evaluation episodes per model (evaluation seed 1000 + the training seed), mean and sampled actions.",
            cfg.seeds, cfg.eval_episodes
        )
    } else {
        format!(
            "- Seeds per cell: {} on the paper's worlds (`a`, `b`) and in their reward study, {} on the other rungs, {} in the long-budget column; {} held-out evaluation episodes per model, mean and sampled actions.",
            cfg.paper_seeds, cfg.seeds, cfg.long_seeds, cfg.eval_episodes
        )
    }
}

/// The header line on budgets.
pub fn budget_line(cfg: &StudyConfig, long: &[&str]) -> String {
    if let Some(r) = &cfg.recipe {
        let budgets: Vec<String> = r
            .methods
            .iter()
            .map(|m| {
                format!(
                    "{} {}",
                    m.method.label(),
                    (m.total_steps as f64 * cfg.scale).round()
                )
            })
            .collect();
        return format!(
            "- Budgets: the recipe's on every rung{} (env steps: {}); no reward study and no long-budget column.",
            if cfg.scale == 1.0 {
                String::new()
            } else {
                format!(", times {}", cfg.scale)
            },
            budgets.join(", ")
        );
    }
    format!(
        "- Budgets: {} of the paper's (A-like rungs {} steps, B-like and City {}){}.",
        if cfg.scale == 1.0 {
            "all"
        } else {
            "a fraction"
        },
        (200_000.0 * cfg.scale).round(),
        (300_000.0 * cfg.scale).round(),
        if cfg.long_factor > 0.0 {
            format!(
                "; the long-budget column {}x on {} with {}",
                cfg.long_factor,
                long.join(", "),
                LONG_METHODS
                    .iter()
                    .map(|m| m.label())
                    .collect::<Vec<_>>()
                    .join(" and ")
            )
        } else {
            String::new()
        }
    )
}

/// The table of each method's settings under the recipe.
pub fn recipe_section(recipe: &StudyRecipe) -> Vec<String> {
    let mut md = vec![
        format!("## The recipe (`{}`)", recipe.name),
        String::new(),
        "Each method's settings, resolved from the recipe when the study was made (the full settings are in `study.toml` and in every run's `config.toml`):".into(),
        String::new(),
        "| method | recipe | state | body | budget | gamma | GAE lambda | learning rate | clip | epochs | envs x steps | minibatch (steps) | sequence | separate critic |".into(),
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|".into(),
    ];
    for m in &recipe.methods {
        let p = &m.ppo;
        md.push(format!(
            "| {} | `{}` | {} | `{}` | {} | {} | {} | {:.3e}{} | {} | {} | {} x {} | {} | {} | {} |",
            m.method.label(),
            m.recipe,
            m.net.obs_mode.name(),
            m.net.body.kind,
            m.total_steps,
            p.gamma,
            p.gae_lambda,
            p.learning_rate,
            if p.anneal_lr { " annealed" } else { "" },
            p.clip_coef,
            p.update_epochs,
            p.num_envs,
            p.num_steps,
            p.seq_len * p.seqs_per_minibatch,
            p.seq_len,
            if m.net.separate_critic { "yes" } else { "no" },
        ));
    }
    md.push(String::new());
    md
}

/// `P(X > reactive)` for every learned method on every rung: does a learned pilot beat
/// the hand-written rule?
pub fn against_baselines_section(
    cfg: &StudyConfig,
    root: &Path,
    rungs: &[Rung],
    out: &mut Value,
) -> Result<Vec<String>, LabError> {
    let methods = cfg.methods();
    let mut salt = 500_000u64;
    let mut md = vec![
        "## Against the hand-written rule".into(),
        String::new(),
        format!("`P(X > {RULE})` per rung with 95% interval (mean action; a run of the rule is its evaluation on the same held-out episodes as the learned run of the same seed); in bold where the interval lies above or below 0.5. The last column: is the best learned method (highest IQM) decisively better?"),
        String::new(),
        format!(
            "| rung | {} | best learned method |",
            methods.iter().map(|m| m.label()).collect::<Vec<_>>().join(" | ")
        ),
        format!("|---|{}---|", "---|".repeat(methods.len())),
    ];
    let mut js = json!({});
    for r in rungs {
        let rule = success(&baseline_evals(cfg, root, r, RULE)?);
        let mut cells = Vec::new();
        let mut best: Option<(f64, Method, Interval)> = None;
        for &m in &methods {
            let x = success(&evals(cfg, root, r.name, m, RewardSet::ASN, "eval.json")?);
            salt += 2;
            let p = poi_interval(std::slice::from_ref(&x), std::slice::from_ref(&rule), salt);
            let level = iqm_interval(std::slice::from_ref(&x), salt + 1).point;
            cells.push(if p.lo > 0.5 || p.hi < 0.5 {
                format!("**{}**", iv(&p))
            } else {
                iv(&p)
            });
            js[r.name][m.name()] = ij(&p);
            if best.as_ref().is_none_or(|b| level > b.0) {
                best = Some((level, m, p));
            }
        }
        let best_cell = match &best {
            Some((_, m, p)) => {
                let beats = p.lo > 0.5;
                js[r.name]["best"] = json!({"method": m.name(), "beats_rule": beats});
                format!(
                    "{} ({})",
                    m.label(),
                    if beats { "beats it" } else { "does not" }
                )
            }
            None => "-".into(),
        };
        md.push(format!(
            "| `{}` | {} | {best_cell} |",
            r.name,
            cells.join(" | ")
        ));
    }
    md.push(String::new());
    out[format!("p_beats_{RULE}")] = js;
    Ok(md)
}

/// Success weighted by path length (SPL, Anderson et al. 2018: the oracle's planned path
/// over the path flown, on successful episodes) per rung, IQM over runs.
pub fn spl_section(
    cfg: &StudyConfig,
    root: &Path,
    rungs: &[Rung],
    out: &mut Value,
) -> Result<Vec<String>, LabError> {
    let methods = cfg.methods();
    let mut salt = 600_000u64;
    let mut labels: Vec<String> = methods.iter().map(|m| m.label().to_string()).collect();
    labels.extend(
        reppo_pilots::GRID_BASELINES
            .iter()
            .map(|p| format!("`{p}`")),
    );
    let mut md = vec![
        "## Path efficiency (SPL)".into(),
        String::new(),
        "SPL per rung (success weighted by the oracle's path length over the flown one; 1 = every episode a success along the shortest path), IQM over runs with 95% interval, mean action:".into(),
        String::new(),
        format!("| rung | {} |", labels.join(" | ")),
        format!("|---|{}", "---|".repeat(labels.len())),
    ];
    let mut js = json!({});
    for r in rungs {
        let mut cells = Vec::new();
        let mut runs: Vec<(String, Vec<f64>)> = Vec::new();
        for &m in &methods {
            let ev = evals(cfg, root, r.name, m, RewardSet::ASN, "eval.json")?;
            runs.push((m.name().to_string(), spl(&ev)));
        }
        for p in reppo_pilots::GRID_BASELINES {
            runs.push((p.to_string(), spl(&baseline_evals(cfg, root, r, p)?)));
        }
        for (name, v) in runs {
            salt += 1;
            let i = iqm_interval(std::slice::from_ref(&v), salt);
            cells.push(iv(&i));
            js[r.name][name] = ij(&i);
        }
        md.push(format!("| `{}` | {} |", r.name, cells.join(" | ")));
    }
    md.push(String::new());
    out["spl"] = js;
    Ok(md)
}

/// Every learned cell against the same cell of the study in `control`: `P(X > control)`
/// (mean action) per rung and method with the IQM of both, and the verdict.
pub fn control_section(
    cfg: &StudyConfig,
    root: &Path,
    control: &Path,
    rungs: &[Rung],
    out: &mut Value,
) -> Result<Vec<String>, LabError> {
    let mut salt = 700_000u64;
    let mut md = vec![
        "## Against the control study".into(),
        String::new(),
        format!(
            "Each cell against the same cell (method, rung, seeds, held-out episodes) of the study in `{}`: success IQM of both with 95% intervals and `P(this > control)` (mean action); **holds** when its interval lies above 0.5, **reversed** below.",
            control.display()
        ),
        String::new(),
        "| rung | method | this study | control | P(this > control) |".into(),
        "|---|---|---|---|---|".into(),
    ];
    let mut js = json!({"dir": control.display().to_string()});
    for r in rungs {
        for m in cfg.methods() {
            let x = success(&evals(cfg, root, r.name, m, RewardSet::ASN, "eval.json")?);
            let y = success(&evals(
                cfg,
                control,
                r.name,
                m,
                RewardSet::ASN,
                "eval.json",
            )?);
            salt += 3;
            let (a, b) = (
                iqm_interval(std::slice::from_ref(&x), salt),
                iqm_interval(std::slice::from_ref(&y), salt + 1),
            );
            let p = poi_interval(std::slice::from_ref(&x), std::slice::from_ref(&y), salt + 2);
            let verdict = if p.lo > 0.5 {
                "holds"
            } else if p.hi < 0.5 {
                "reversed"
            } else {
                "undecided"
            };
            md.push(format!(
                "| `{}` | {} | {} | {} | {} ({verdict}) |",
                r.name,
                m.label(),
                iv(&a),
                iv(&b),
                iv(&p)
            ));
            js["cells"][r.name][m.name()] =
                json!({"this": ij(&a), "control": ij(&b), "p_better": ij(&p), "verdict": verdict});
        }
    }
    md.push(String::new());
    out["control"] = js;
    Ok(md)
}

/// The flown pictures of the report: (rung, method), seed 1.
pub fn flown(cfg: &StudyConfig) -> &'static [(&'static str, Method)] {
    if cfg.recipe.is_some() {
        &[
            ("b-far", Method::PPO),
            ("b-far", Method::RE_PPO),
            ("b-sensor-5", Method::RE_PPO),
            ("city", Method::PPO),
            ("city", Method::RE_PPO),
        ]
    } else {
        &[
            ("a", Method::PPO),
            ("a", Method::RE_PPO),
            ("b-sensor-5", Method::PPO),
            ("b-sensor-5", Method::RE_PPO),
        ]
    }
}

/// Budget of the ladder table's row (the first method's: every method has the same one
/// in the committed studies).
pub fn row_budget(cfg: &StudyConfig, r: &Rung) -> u64 {
    budget(cfg, r, cfg.methods()[0], 1.0)
}

/// Study folders on fixed inputs, for the report sections' unit tests.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;
    use crate::grid::run_dir;
    use crate::study::{main_grid, StudyRecipe, RECIPE_METHODS};

    pub(crate) fn report(success: f64, spl: f64) -> EvalReport {
        EvalReport {
            episodes: 100,
            success_rate: success,
            timeout_rate: 1.0 - success,
            collision_rate: 0.0,
            mean_return: 0.0,
            mean_length: 100.0,
            spl,
            mean_success_path_length: None,
            unreachable: 0,
            scenario: "b".into(),
            method: "x".into(),
            seed: 1,
            stochastic: false,
            noise: Default::default(),
            worlds: Vec::new(),
            results: Vec::new(),
        }
    }

    pub(crate) fn write(path: &Path, r: &EvalReport) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, serde_json::to_vec(r).unwrap()).unwrap();
    }

    /// A recipe study on `b-far` with 3 seeds whose every learned run scores
    /// `learned(method, seed)` and whose rule scores 0.6, written to `root`.
    pub(crate) fn fixture(root: &Path, learned: impl Fn(Method, u64) -> f64) -> StudyConfig {
        let cfg = StudyConfig {
            seeds: 3,
            long_factor: 0.0,
            rungs: vec!["b-far".into()],
            recipe: Some(StudyRecipe::resolve("strong", &RECIPE_METHODS).unwrap()),
            ..StudyConfig::default()
        };
        for r in main_grid(&cfg) {
            let s = learned(r.method, r.seed);
            write(&run_dir(root, &r).join("eval.json"), &report(s, s / 2.0));
        }
        for seed in 1..=3 {
            let dir = root.join("baselines").join("b-far");
            write(
                &dir.join(format!("reactive-s{seed}.json")),
                &report(0.6, 0.4),
            );
            write(
                &dir.join(format!("astar-oracle-s{seed}.json")),
                &report(1.0, 1.0),
            );
        }
        cfg
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::*;
    use super::*;
    use crate::study::{StudyRecipe, RECIPE_METHODS};

    #[test]
    fn the_best_learned_method_beats_the_rule_only_when_every_run_does() {
        let dir = tempfile::tempdir().unwrap();
        // PPO beats the rule on every seed, RE-PPO on none, the others tie.
        let cfg = fixture(dir.path(), |m, seed| match m {
            Method::PPO => 0.9 + 0.01 * seed as f64,
            Method::RE_PPO => 0.3,
            _ => 0.6,
        });
        let mut out = json!({});
        let md = against_baselines_section(&cfg, dir.path(), &cfg.rungs(), &mut out).unwrap();
        let row = md.iter().find(|l| l.starts_with("| `b-far`")).unwrap();
        assert!(row.ends_with("| PPO (beats it) |"), "{row}");
        assert!(
            row.contains("**0.00 [0.00, 0.00]**"),
            "RE-PPO loses to it: {row}"
        );
        let j = &out["p_beats_reactive"]["b-far"];
        assert_eq!(j["ppo"]["point"], 1.0);
        assert_eq!(j["omi-ppo"]["point"], 0.5);
        assert_eq!(j["best"]["method"], "ppo");
        assert_eq!(j["best"]["beats_rule"], true);
    }

    #[test]
    fn spl_is_the_iqm_of_the_runs_spl_beside_the_baselines() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = fixture(dir.path(), |_, seed| 0.2 * seed as f64);
        let mut out = json!({});
        let md = spl_section(&cfg, dir.path(), &cfg.rungs(), &mut out).unwrap();
        assert!(
            md[4].contains("| RE-PPO | OMI-PPO | DRPAR-PPO | PPO | `astar-oracle` | `reactive` |")
        );
        // Runs' SPL 0.1, 0.2, 0.3: the IQM of three is the middle one.
        let s = &out["spl"]["b-far"];
        assert!((s["re-ppo"]["point"].as_f64().unwrap() - 0.2).abs() < 1e-12);
        assert_eq!(s["astar-oracle"]["point"], 1.0);
        assert!((s["reactive"]["point"].as_f64().unwrap() - 0.4).abs() < 1e-12);
    }

    #[test]
    fn a_cell_is_held_against_the_same_cell_of_the_control_study() {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let cfg = fixture(a.path(), |_, _| 0.9);
        fixture(b.path(), |m, _| if m == Method::RE_PPO { 0.5 } else { 0.9 });
        let mut out = json!({});
        control_section(&cfg, a.path(), b.path(), &cfg.rungs(), &mut out).unwrap();
        let c = &out["control"]["cells"]["b-far"];
        assert_eq!(c["re-ppo"]["verdict"], "holds");
        assert_eq!(c["ppo"]["verdict"], "undecided");
        assert_eq!(c["re-ppo"]["control"]["point"], 0.5);
        // A control without the cell's runs is an error naming the file.
        let empty = tempfile::tempdir().unwrap();
        let e = control_section(&cfg, a.path(), empty.path(), &cfg.rungs(), &mut out).unwrap_err();
        assert!(e.to_string().contains("eval.json"), "{e}");
    }

    #[test]
    fn the_headers_say_what_a_recipe_study_is() {
        let cfg = StudyConfig {
            recipe: Some(StudyRecipe::resolve("strong", &RECIPE_METHODS).unwrap()),
            seeds: 3,
            long_factor: 0.0,
            ..StudyConfig::default()
        };
        assert!(seeds_line(&cfg).contains("3 on every rung"));
        let b = budget_line(&cfg, &[]);
        assert!(
            b.contains("RE-PPO 1500000") && b.contains("PPO 1500000"),
            "{b}"
        );
        let table = recipe_section(cfg.recipe.as_ref().unwrap());
        assert!(
            table
                .iter()
                .any(|l| l.starts_with("| DRPAR-PPO | `strong-ppo` | relative | `mlp` |")),
            "{table:?}"
        );
        assert!(seeds_line(&StudyConfig::default()).contains("10 on the paper's worlds"));
    }
}
