//! The report: Tables 4-7 in the paper's layout with 95% bootstrap intervals beside the
//! paper's numbers, Figures 7-8 (mean +- std over seeds), Figures 9, 10 and 12 (flown
//! episodes), `results.json`, and a reading of which claims reproduced.

use crate::error::LabError;
use crate::grid::{run_dir, study_eval_file, ReproduceConfig, RunSpec, SAMPLED_EVAL_FILE};
use crate::paper;
use crate::stats::{bootstrap, mean_std, Estimate};
use reppo_ppo::eval::EvalReport;
use reppo_ppo::io::write_atomic;
use reppo_ppo::{checkpoint, Method, NetPilot};
use reppo_run::read_episodes;
use reppo_sim::{Outcome, RewardSet, ScenarioKind, SimConfig};
use reppo_viz::{CurvePanel, Series};
use serde::Serialize;
use serde_json::{json, Value};
use std::path::Path;

/// Facts about the invocation printed at the top of the report.
#[derive(Clone, Debug, Serialize)]
pub struct RunInfo {
    /// The exact command line.
    pub command: String,
    /// CPU cores of the machine.
    pub cores: usize,
    /// Wall time of this invocation, seconds.
    pub wall_seconds: f64,
}

pub(crate) const RATES: [Outcome; 3] = [Outcome::Success, Outcome::Timeout, Outcome::Collision];

pub(crate) fn load_eval(path: &Path) -> Result<EvalReport, LabError> {
    let bytes = std::fs::read(path).map_err(LabError::io("cannot read", path))?;
    serde_json::from_slice(&bytes).map_err(|source| LabError::BadResult {
        path: path.to_path_buf(),
        source,
    })
}

/// Per-seed indicator vectors of one outcome over the evaluations `reports`.
pub(crate) fn indicators(reports: &[EvalReport], o: Outcome) -> Vec<Vec<f64>> {
    reports
        .iter()
        .map(|r| {
            r.results
                .iter()
                .map(|e| (e.outcome == o) as u8 as f64)
                .collect()
        })
        .collect()
}

pub(crate) fn pct(e: &Estimate) -> String {
    if e.mean.is_nan() {
        return "n/a".into();
    }
    format!(
        "{:.0}% [{:.0}, {:.0}]",
        100.0 * e.mean,
        100.0 * e.lo,
        100.0 * e.hi
    )
}

pub(crate) fn est_json(e: &Estimate) -> Value {
    json!({"mean": e.mean, "lo": e.lo, "hi": e.hi, "seeds": e.seeds})
}

/// What the report's sections read: the folder, the config, the runs.
pub(crate) struct Ctx<'a> {
    /// The reproduction's folder.
    pub(crate) root: &'a Path,
    /// Its config.
    pub(crate) cfg: &'a ReproduceConfig,
    /// Its runs.
    pub(crate) runs: &'a [RunSpec],
}

impl Ctx<'_> {
    fn find(&self, m: Method, s: ScenarioKind, r: RewardSet) -> Vec<&RunSpec> {
        self.runs
            .iter()
            .filter(|x| x.method == m && x.scenario == s && x.rewards == r)
            .collect()
    }
    fn evals(
        &self,
        m: Method,
        s: ScenarioKind,
        r: RewardSet,
        file: &str,
    ) -> Result<Vec<EvalReport>, LabError> {
        self.find(m, s, r)
            .into_iter()
            .map(|x| load_eval(&run_dir(self.root, x).join(file)))
            .collect()
    }
}

/// Index of SPL in the estimates of a policy (after SR, TR, CR and the two sampled rates).
pub(crate) const SPL: usize = 5;

/// Estimates by (world, policy key, rate index: 0 SR, 1 TR, 2 CR, 3 sampled SR,
/// 4 sampled TR, 5 SPL).
pub(crate) type Sr = std::collections::HashMap<(ScenarioKind, String, usize), Estimate>;

/// A row of the inference tables.
enum PolicyRow {
    /// Models of a method trained in the table's world with a reward set.
    Trained(Method, RewardSet),
    /// RE-PPO trained in B, flown zero-shot in the City.
    ZeroShotFromB,
    /// A hand-written pilot.
    Pilot(&'static str),
}

fn policy_rows(scenario: ScenarioKind) -> Vec<PolicyRow> {
    let mut rows: Vec<PolicyRow> = Method::ALL
        .iter()
        .map(|m| PolicyRow::Trained(*m, RewardSet::ASN))
        .collect();
    rows.push(PolicyRow::Trained(Method::RE_PPO_ATTN, RewardSet::ASN));
    rows.push(PolicyRow::Trained(Method::RE_PPO, RewardSet::ASNP));
    if scenario == ScenarioKind::City {
        rows.push(PolicyRow::ZeroShotFromB);
    }
    rows.extend(
        reppo_pilots::GRID_BASELINES
            .iter()
            .map(|p| PolicyRow::Pilot(p)),
    );
    rows
}

impl PolicyRow {
    fn label(&self) -> String {
        match self {
            PolicyRow::Trained(m, r) if *r == RewardSet::ASN => m.label().to_string(),
            PolicyRow::Trained(m, r) => format!("{} ({r} rewards)", m.label()),
            PolicyRow::ZeroShotFromB => "RE-PPO trained in B, zero-shot".into(),
            PolicyRow::Pilot(p) => format!("`{p}`"),
        }
    }
    /// The key in `results.json` and in the estimates.
    fn key(&self) -> String {
        match self {
            PolicyRow::Trained(m, r) if *r == RewardSet::ASN => m.name().to_string(),
            PolicyRow::Trained(m, r) => format!("{}-{r}", m.name()),
            PolicyRow::ZeroShotFromB => "re-ppo-zero-shot-from-b".into(),
            PolicyRow::Pilot(p) => p.to_string(),
        }
    }
    /// The paper's column of Tables 6-7, if it has one.
    fn paper_column(&self) -> Option<usize> {
        match self {
            PolicyRow::Trained(m, r) if *r == RewardSet::ASN => {
                Method::ALL.iter().position(|x| x == m)
            }
            _ => None,
        }
    }
    /// The per-seed evaluations of this row in `scenario` (`None` when the grid has none,
    /// or for sampled actions of a deterministic pilot).
    fn evals(
        &self,
        ctx: &Ctx<'_>,
        scenario: ScenarioKind,
        sampled: bool,
    ) -> Result<Option<Vec<EvalReport>>, LabError> {
        let file = if sampled {
            SAMPLED_EVAL_FILE
        } else {
            "eval.json"
        };
        let found = match self {
            PolicyRow::Trained(m, r) => ctx.evals(*m, scenario, *r, file)?,
            PolicyRow::ZeroShotFromB if !sampled => ctx.evals(
                Method::RE_PPO,
                ScenarioKind::B,
                RewardSet::ASN,
                "eval_zeroshot_city.json",
            )?,
            PolicyRow::ZeroShotFromB => Vec::new(),
            PolicyRow::Pilot(_) if sampled => Vec::new(),
            PolicyRow::Pilot(p) => crate::grid::baselines(ctx.cfg)
                .into_iter()
                .filter(|b| b.pilot == *p && b.scenario == scenario)
                .map(|b| load_eval(&ctx.root.join("baselines").join(b.file())))
                .collect::<Result<_, _>>()?,
        };
        Ok((!found.is_empty()).then_some(found))
    }
}

/// Per-seed per-episode SPL values (unreachable targets left out).
fn spl_values(reports: &[EvalReport]) -> Vec<Vec<f64>> {
    reports
        .iter()
        .map(|r| r.results.iter().filter_map(|e| e.spl()).collect())
        .collect()
}

/// An estimate of a number in [0, 1] that is not a rate: `0.93 [0.90, 0.95]`.
pub(crate) fn num(e: &Estimate) -> String {
    if e.mean.is_nan() {
        return "n/a".into();
    }
    format!("{:.2} [{:.2}, {:.2}]", e.mean, e.lo, e.hi)
}

/// Writes `REPORT.md`, `results.json` and the figures into `root`: it reads the grid's
/// finished runs and evaluations (`Grid`'s evaluation step wrote them) and evaluates
/// nothing itself.
pub fn write_report(
    root: &Path,
    cfg: &ReproduceConfig,
    runs: &[RunSpec],
    info: &RunInfo,
) -> Result<(), LabError> {
    let ctx = Ctx { root, cfg, runs };
    let mut results = json!({"info": info, "config": cfg});
    let compute: f64 = runs
        .iter()
        .filter_map(|r| crate::grid::run_seconds(&run_dir(root, r)))
        .sum();
    results["info"]["compute_seconds"] = json!(compute);
    let wall = crate::study_report::add_wall_time(root, info.wall_seconds)?;
    let mut md = header_section(cfg, info, compute, wall);
    md.extend(reward_tables_section(&ctx, &mut results)?);
    let mut sr = Sr::default();
    md.extend(policy_tables_section(&ctx, &mut sr, &mut results)?);
    if let Some((lines, part)) = crate::zero_shot::section(cfg, root, runs)? {
        md.extend(lines);
        results["zero_shot_scenes"] = part;
    }
    md.extend(figures_section(&ctx)?);
    let (reading, claims) = crate::report_reading::reading(&ctx, &sr, &results);
    results["claims"] = claims;
    md.push("## Reading: which claims reproduced".into());
    md.push(String::new());
    md.extend(reading);
    md.push(String::new());
    write_atomic(
        &root.join("results.json"),
        serde_json::to_string_pretty(&results)
            .expect("results serialise")
            .as_bytes(),
    )?;
    write_atomic(&root.join("REPORT.md"), (md.join("\n") + "\n").as_bytes())?;
    Ok(())
}

/// The report's head: command, machine and compute (`wall`: the folder's summed wall
/// time and its invocations), budgets, and how to read a cell.
fn header_section(
    cfg: &ReproduceConfig,
    info: &RunInfo,
    compute: f64,
    wall: (f64, u64),
) -> Vec<String> {
    let (wall_total, invocations) = wall;
    let mut md = Vec::new();
    md.push("# Reproduction of the paper's section 4".to_string());
    md.push(String::new());
    md.push(format!("- Command: `{}`", info.command));
    md.push(format!(
        "- Machine: {} CPU cores; compute time of the runs {} (summed over runs, as measured when each ran; they run {} at a time); wall time {} summed over the {} invocations that wrote this report (`{}`; this one {})",
        info.cores,
        crate::grid::fmt_duration(compute),
        cfg.jobs.max(1),
        crate::grid::fmt_duration(wall_total),
        invocations,
        crate::study_report::WALL_FILE,
        crate::grid::fmt_duration(info.wall_seconds)
    ));
    md.push(format!(
        "- Budgets: Scenario A {} steps, B and City {} steps; {} seeds per cell; {} evaluation episodes per model (mean action, held-out seeds).",
        cfg.budget(ScenarioKind::A),
        cfg.budget(ScenarioKind::B),
        cfg.seeds,
        cfg.eval_episodes
    ));
    if cfg.scale != 1.0 {
        md.push(format!("- Scaled run (`scale = {}`): the paper's numbers in parentheses are at its full budgets, so they are not comparable row by row.", cfg.scale));
    }
    md.push("- Each cell: our mean over seeds with a 95% two-level bootstrap interval (seeds, then episodes), and the paper's number in parentheses. Generated by `reppo reproduce`; do not edit by hand.".into());
    md.push(String::new());

    md
}

/// Tables 4 and 5: RE-PPO's success by reward combination at the study points of A and
/// B, beside the paper's; sets `results["table4"]` and `results["table5"]`.
fn reward_tables_section(ctx: &Ctx<'_>, results: &mut Value) -> Result<Vec<String>, LabError> {
    let cfg = ctx.cfg;
    let mut md = Vec::new();
    let sets = [RewardSet::ASN, RewardSet::AS, RewardSet::AN, RewardSet::SN];
    for (label, scenario, paper_rows) in [
        (
            "Table 4: success rate in Scenario A by reward combination",
            ScenarioKind::A,
            &paper::TABLE4[..],
        ),
        (
            "Table 5: success rate in Scenario B by reward combination",
            ScenarioKind::B,
            &paper::TABLE5[..],
        ),
    ] {
        md.push(format!("## {label}"));
        md.push(String::new());
        md.push("| training step | ASN | AS | AN | SN |".into());
        md.push("|---|---|---|---|---|".into());
        let mut rows = Vec::new();
        for (i, step) in cfg.study_points(scenario).into_iter().enumerate() {
            let mut cells = vec![format!("{}k", step as f64 / 1000.0)];
            let mut row = json!({"step": step});
            for (j, set) in sets.iter().enumerate() {
                let ev = ctx.evals(Method::RE_PPO, scenario, *set, &study_eval_file(step))?;
                let e = bootstrap(&indicators(&ev, Outcome::Success), 7 + step + j as u64);
                let paper_val = paper_rows
                    .get(i)
                    .map(|r| format!(" ({:.0}%)", r.1[j]))
                    .unwrap_or_default();
                cells.push(format!("{}{}", pct(&e), paper_val));
                row[set.name()] = est_json(&e);
            }
            md.push(format!("| {} |", cells.join(" | ")));
            rows.push(row);
        }
        results[if scenario == ScenarioKind::A {
            "table4"
        } else {
            "table5"
        }] = Value::Array(rows);
        md.push(String::new());
    }

    Ok(md)
}

/// Tables 6 and 7, the City and the space worlds: every policy's rates, SPL and sampled
/// rates, one row each, beside the paper's where it gives them; every estimate also
/// into `sr` for the reading; sets `results["table6"]` and friends.
fn policy_tables_section(
    ctx: &Ctx<'_>,
    sr: &mut Sr,
    results: &mut Value,
) -> Result<Vec<String>, LabError> {
    let mut md = Vec::new();
    for (label, scenario, paper_t, key) in [
        (
            "Table 6: inference statistics in Scenario A",
            ScenarioKind::A,
            Some(&paper::TABLE6),
            "table6",
        ),
        (
            "Table 7: inference statistics in Scenario B",
            ScenarioKind::B,
            Some(&paper::TABLE7),
            "table7",
        ),
        ("The City (section 4.4)", ScenarioKind::City, None, "city"),
        (
            "Free altitude: Scenario B in 3D (beyond the paper; the paper's first future work)",
            ScenarioKind::B3d,
            None,
            "space_b3d",
        ),
        (
            "Free altitude: the City in 3D (beyond the paper)",
            ScenarioKind::City3d,
            None,
            "space_city3d",
        ),
    ] {
        md.push(format!("## {label}"));
        md.push(String::new());
        md.push(
            "| policy | SR | TR | CR | SPL | SR, sampled actions | TR, sampled actions |".into(),
        );
        md.push("|---|---|---|---|---|---|---|".into());
        let mut table = json!({});
        for (ri, row) in policy_rows(scenario).iter().enumerate() {
            let Some(ev) = row.evals(ctx, scenario, false)? else {
                continue;
            };
            let sampled = row.evals(ctx, scenario, true)?;
            let salt = 11 + 16 * ri as u64 + 256 * scenario.world().stable_id();
            let mut cells = vec![row.label()];
            let mut mj = json!({});
            for (k, o) in RATES.iter().enumerate() {
                let e = bootstrap(&indicators(&ev, *o), salt + k as u64);
                let paper_cell = match (paper_t, row.paper_column()) {
                    (Some(t), Some(mi)) => format!(" ({:.0}%)", t[mi][k]),
                    _ => String::new(),
                };
                cells.push(format!("{}{}", pct(&e), paper_cell));
                mj[["success_rate", "timeout_rate", "collision_rate"][k]] = est_json(&e);
                sr.insert((scenario, row.key(), k), e);
            }
            let spl = bootstrap(&spl_values(&ev), salt + 5);
            cells.push(num(&spl));
            mj["spl"] = est_json(&spl);
            sr.insert((scenario, row.key(), SPL), spl);
            mj["unreachable"] = json!(ev.iter().map(|r| r.unreachable).sum::<usize>());
            match &sampled {
                Some(sv) => {
                    for (k, o) in RATES[..2].iter().enumerate() {
                        let e = bootstrap(&indicators(sv, *o), salt + 8 + k as u64);
                        cells.push(pct(&e));
                        mj[["sampled_success_rate", "sampled_timeout_rate"][k]] = est_json(&e);
                        sr.insert((scenario, row.key(), 3 + k), e);
                    }
                }
                None => cells.extend(["-".to_string(), "-".to_string()]),
            }
            md.push(format!("| {} |", cells.join(" | ")));
            table[row.key()] = mj;
        }
        results[key] = table;
        md.push(String::new());
        md.push(
            "SR/TR/CR fly the mean action (the paper's numbers in parentheses where it gives them); \
             SPL is success weighted by path length (Anderson et al. 2018: per episode \
             success x L* / max(path, L*), L* the exact shortest collision-free path); the \
             sampled columns fly the same models on the same episodes with actions drawn from \
             the policy. `astar-oracle` knows the map and flies the shortest path (the \
             ceiling); `reactive` is a hand-written rule on the same observation, without \
             learning or memory (the floor)."
                .into(),
        );
        if scenario == ScenarioKind::City {
            md.push(String::new());
            md.push("The paper shows two City episodes (Figure 12) and gives no rates.".into());
        }
        if scenario.is_space() {
            md.push(String::new());
            md.push(format!(
                "Free altitude (`docs/ENVIRONMENT.md`, section 12): the same footprints with heights, a ceiling, a climb action and 45 rays (three fans at -30, 0 and +30 degrees); {} steps, the paper's B budget. SPL is not computed (there is no 3D shortest-path planner yet), and there are no pilots in 3D.",
                ctx.cfg.budget(scenario)
            ));
            if scenario == ScenarioKind::City3d {
                md.push(String::new());
                md.push("Training curves in both space worlds: ![free altitude, reward](figure_space_reward.png) ![free altitude, episode length](figure_space_length.png)".into());
            }
        }
        md.push(String::new());
    }

    Ok(md)
}

/// `## Figures`: Figures 7 and 8 (and the space worlds' curves), and Figures 9, 10 and
/// 12 (two episodes flown by RE-PPO's first seed in A, B and the City).
fn figures_section(ctx: &Ctx<'_>) -> Result<Vec<String>, LabError> {
    let root = ctx.root;
    let mut md = Vec::new();
    md.push("## Figures".into());
    md.push(String::new());
    figures_7_8(ctx)?;
    md.push("Figure 7: per-episode cumulative reward during training (mean +- one standard deviation over seeds, episodes binned by training step).".into());
    md.push(String::new());
    md.push("![Figure 7](figure7.png)".into());
    md.push(String::new());
    md.push("Figure 8: per-episode step length during training.".into());
    md.push(String::new());
    md.push("![Figure 8](figure8.png)".into());
    md.push(String::new());
    episode_curves(
        ctx,
        &[ScenarioKind::B3d, ScenarioKind::City3d],
        "figure_space_reward.png",
        "figure_space_length.png",
    )?;
    for (fig, scenario, model_scenario) in [
        ("figure9", ScenarioKind::A, ScenarioKind::A),
        ("figure10", ScenarioKind::B, ScenarioKind::B),
        ("figure12", ScenarioKind::City, ScenarioKind::City),
    ] {
        let Some(r) = ctx
            .find(Method::RE_PPO, model_scenario, RewardSet::ASN)
            .into_iter()
            .min_by_key(|r| r.seed)
        else {
            continue;
        };
        let ck = checkpoint::load(&reppo_run::latest_checkpoint(&run_dir(root, r)))?;
        let sim = SimConfig::for_scenario(scenario);
        let m = Method::RE_PPO;
        let mut pilot = NetPilot::mean(&ck.model, m.name(), m.obs_mode());
        let traces = reppo_ppo::eval::fly(&mut pilot, &sim, 4242, 2);
        let path = root.join(format!("{fig}.png"));
        reppo_viz::render_episodes_figure(&traces, 4, &path)
            .map_err(|source| LabError::Picture { path, source })?;
        md.push(format!(
            "{}: two RE-PPO episodes in {}, four frames each (model {}).",
            fig.replace("figure", "Figure "),
            scenario.title(),
            r.name
        ));
        md.push(String::new());
        md.push(format!("![{fig}]({fig}.png)"));
        md.push(String::new());
    }

    Ok(md)
}

/// Figures 7 and 8: per-method curves over seeds, A and B side by side.
fn figures_7_8(ctx: &Ctx<'_>) -> Result<(), LabError> {
    episode_curves(
        ctx,
        &[ScenarioKind::A, ScenarioKind::B],
        "figure7.png",
        "figure8.png",
    )
}

/// Per-episode reward and length against training step, mean +- std over seeds, one
/// panel per world, into `reward_file` and `length_file` (worlds without runs skipped).
fn episode_curves(
    ctx: &Ctx<'_>,
    worlds: &[ScenarioKind],
    reward_file: &str,
    length_file: &str,
) -> Result<(), LabError> {
    let bins = 40usize;
    let mut ret_panels = Vec::new();
    let mut len_panels = Vec::new();
    for &scenario in worlds {
        if ctx
            .find(Method::RE_PPO, scenario, RewardSet::ASN)
            .is_empty()
        {
            continue;
        }
        let budget = ctx.cfg.budget(scenario) as f64;
        let width = budget / bins as f64;
        let (mut ret_series, mut len_series) = (Vec::new(), Vec::new());
        for m in Method::ALL {
            let mut per_seed_ret: Vec<Vec<f64>> = Vec::new();
            let mut per_seed_len: Vec<Vec<f64>> = Vec::new();
            for r in ctx.find(m, scenario, RewardSet::ASN) {
                let rows = read_episodes(&run_dir(ctx.root, r))?;
                let mut sum = vec![(0.0, 0.0, 0usize); bins];
                for e in rows {
                    let b = ((e.global_step as f64 / width) as usize).min(bins - 1);
                    sum[b].0 += e.ret;
                    sum[b].1 += e.length as f64;
                    sum[b].2 += 1;
                }
                per_seed_ret.push(
                    sum.iter()
                        .map(|s| if s.2 > 0 { s.0 / s.2 as f64 } else { f64::NAN })
                        .collect(),
                );
                per_seed_len.push(
                    sum.iter()
                        .map(|s| if s.2 > 0 { s.1 / s.2 as f64 } else { f64::NAN })
                        .collect(),
                );
            }
            let x: Vec<f64> = (0..bins).map(|b| (b as f64 + 0.5) * width).collect();
            for (series, data) in [
                (&mut ret_series, &per_seed_ret),
                (&mut len_series, &per_seed_len),
            ] {
                let (mut mean, mut std) = (Vec::new(), Vec::new());
                for b in 0..bins {
                    let v: Vec<f64> = data
                        .iter()
                        .map(|s| s[b])
                        .filter(|x| x.is_finite())
                        .collect();
                    let (mu, sd) = if v.is_empty() {
                        (f64::NAN, f64::NAN)
                    } else {
                        mean_std(&v)
                    };
                    mean.push(mu);
                    std.push(sd);
                }
                // Plot only bins with data (early bins of short quick runs may be empty).
                let keep: Vec<usize> = (0..bins).filter(|&b| mean[b].is_finite()).collect();
                series.push(Series {
                    label: m.label().into(),
                    x: keep.iter().map(|&b| x[b]).collect(),
                    mean: keep.iter().map(|&b| mean[b]).collect(),
                    std: Some(keep.iter().map(|&b| std[b]).collect()),
                    band: None,
                });
            }
        }
        ret_panels.push(CurvePanel {
            title: format!("{}: per-episode cumulative reward", scenario.title()),
            x_label: "training step".into(),
            y_label: "reward".into(),
            series: ret_series,
        });
        len_panels.push(CurvePanel {
            title: format!("{}: per-episode step length", scenario.title()),
            x_label: "training step".into(),
            y_label: "steps".into(),
            series: len_series,
        });
    }
    if ret_panels.is_empty() {
        return Ok(());
    }
    for (panels, name) in [(&ret_panels, reward_file), (&len_panels, length_file)] {
        let path = ctx.root.join(name);
        reppo_viz::plot_curves(panels, &path)
            .map_err(|source| LabError::Picture { path, source })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_names_the_command_the_budgets_and_a_scaled_run() {
        let info = RunInfo {
            command: "reppo reproduce --quick".into(),
            cores: 2,
            wall_seconds: 30.0,
        };
        let cfg = ReproduceConfig::default();
        let md = header_section(&cfg, &info, 3600.0, (90.0, 2));
        assert_eq!(md[0], "# Reproduction of the paper's section 4");
        assert_eq!(md[2], "- Command: `reppo reproduce --quick`");
        assert!(
            md[3].contains("compute time of the runs 1 h 00 min"),
            "{}",
            md[3]
        );
        assert!(md[3].contains("over the 2 invocations"), "{}", md[3]);
        assert!(md
            .iter()
            .any(|l| l.starts_with("- Budgets: Scenario A 200000 steps")));
        assert!(!md.iter().any(|l| l.contains("Scaled run")));
        let scaled = ReproduceConfig {
            scale: 0.1,
            ..ReproduceConfig::default()
        };
        let md = header_section(&scaled, &info, 0.0, (0.0, 1));
        assert!(md.iter().any(|l| l.contains("Scaled run (`scale = 0.1`)")));
    }
}
