//! The statistics sections of `STUDY.md` along the ladder: success (IQM with intervals,
//! and its figure), the probability of improvement of every claim, the reward study,
//! performance profiles and sample efficiency. Each section reads the finished runs'
//! files, writes its lines and its `study.json` entry, and records its claims'
//! verdicts; none evaluates or trains.

use crate::error::LabError;
use crate::grid::run_dir;
use crate::rliable::{iqm_interval, poi_interval, profile_intervals, Interval};
use crate::study::{baseline_evals, evals, main_grid, Rung, StudyConfig};
use crate::study_sections::{ij, iv};
use reppo_ppo::{EvalReport, Method};
use reppo_sim::RewardSet;
use reppo_viz::{CurvePanel, Series};
use serde_json::{json, Value};
use std::path::Path;

/// Per-run scores of evaluations: the success rate.
pub(crate) fn scores(ev: &[EvalReport]) -> Vec<f64> {
    ev.iter().map(|e| e.success_rate).collect()
}

/// The fraction of successful training episodes in each of `bins` equal spans of a
/// run's budget (`None` for a span without episodes).
fn binned_success(dir: &Path, steps: u64, bins: usize) -> Result<Vec<Option<f64>>, LabError> {
    let rows = reppo_run::read_episodes(dir)?;
    let mut sum = vec![(0.0, 0usize); bins];
    for e in rows {
        let b = ((e.global_step as f64 / steps as f64 * bins as f64) as usize).min(bins - 1);
        sum[b].0 += f64::from(u8::from(e.outcome == reppo_sim::Outcome::Success));
        sum[b].1 += 1;
    }
    Ok(sum
        .iter()
        .map(|(s, n)| (*n > 0).then(|| s / *n as f64))
        .collect())
}

/// The area under a run's training success curve: the fraction of successful training
/// episodes in each of `bins` equal spans of the budget, averaged (1 = every episode a
/// success from the first step; the paper's "faster convergence"); a span without
/// episodes counts 0.
pub(crate) fn auc(dir: &Path, steps: u64, bins: usize) -> Result<f64, LabError> {
    let b = binned_success(dir, steps, bins)?;
    Ok(b.iter().map(|x| x.unwrap_or(0.0)).sum::<f64>() / bins as f64)
}

/// The binned training success curve of a run (`bins` points, `NaN` where a span has
/// no episodes).
pub(crate) fn curve(dir: &Path, steps: u64, bins: usize) -> Result<Vec<f64>, LabError> {
    let b = binned_success(dir, steps, bins)?;
    Ok(b.iter().map(|x| x.unwrap_or(f64::NAN)).collect())
}

/// The paper's claims, as (text, X, Y): X should beat Y.
pub(crate) const CLAIMS: [(&str, Method, Method); 4] = [
    ("RE-PPO > OMI-PPO", Method::RE_PPO, Method::OMI_PPO),
    ("RE-PPO > DRPAR-PPO", Method::RE_PPO, Method::DRPAR_PPO),
    ("OMI-PPO > PPO", Method::OMI_PPO, Method::PPO),
    ("DRPAR-PPO > PPO", Method::DRPAR_PPO, Method::PPO),
];

/// A verdict from an interval of `P(X > Y)`.
pub(crate) fn verdict(p: &Interval) -> &'static str {
    if p.lo > 0.5 {
        "holds"
    } else if p.hi < 0.5 {
        "reversed"
    } else {
        "undecided"
    }
}

/// The bootstrap salts of the report, one sequence in report order: each interval its
/// own salt, so every number is reproducible and two intervals never share resamples.
#[derive(Debug)]
pub(crate) struct Salts(u64);

impl Salts {
    /// The sequence of a study report.
    pub(crate) fn new() -> Self {
        Salts(1000)
    }

    /// Advances by `n` and returns the new salt (the caller may use it and the `n - 1`
    /// that follow).
    pub(crate) fn take(&mut self, n: u64) -> u64 {
        self.0 += n;
        self.0
    }
}

/// Each claim with the verdict it got on each rung, in the order first seen.
#[derive(Debug, Default)]
pub(crate) struct Verdicts(pub(crate) Vec<(String, Vec<(String, &'static str)>)>);

impl Verdicts {
    /// Records that `claim` got verdict `v` on `rung`.
    pub(crate) fn record(&mut self, claim: &str, rung: &str, v: &'static str) {
        let entry = (rung.to_string(), v);
        match self.0.iter_mut().find(|c| c.0 == claim) {
            Some(c) => c.1.push(entry),
            None => self.0.push((claim.to_string(), vec![entry])),
        }
    }

    /// The `## Verdict` section: for each claim the rungs where it holds, is reversed and
    /// is undecided; sets `out["verdict"]`.
    pub(crate) fn section(&self, out: &mut Value) -> Vec<String> {
        let mut md = vec![
            "## Verdict".into(),
            String::new(),
            "| claim | holds on | reversed on | undecided on |".into(),
            "|---|---|---|---|".into(),
        ];
        let mut verdict_json = json!({});
        for (claim, vs) in &self.0 {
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
        md
    }
}

/// What the ladder's sections read: the study, its folder, its rungs and methods.
pub(crate) struct Ladder<'a> {
    /// The study.
    pub cfg: &'a StudyConfig,
    /// Its folder.
    pub root: &'a Path,
    /// The rungs the report covers.
    pub rungs: &'a [Rung],
    /// The learned methods.
    pub methods: &'a [Method],
}

impl Ladder<'_> {
    /// Success rates of `m`'s runs on `rung` with the paper's rewards (`file`: the mean
    /// action's `eval.json` or the sampled one).
    fn scores(
        &self,
        rung: &str,
        m: Method,
        rewards: RewardSet,
        file: &str,
    ) -> Result<Vec<f64>, LabError> {
        Ok(scores(&evals(self.cfg, self.root, rung, m, rewards, file)?))
    }

    /// `## Success along the ladder`: IQM with intervals per method and pilot and rung,
    /// mean and sampled actions, as tables and `study_success.png`; sets `out["success"]`.
    pub(crate) fn success_section(
        &self,
        salts: &mut Salts,
        out: &mut Value,
    ) -> Result<Vec<String>, LabError> {
        let (cfg, root, rungs) = (self.cfg, self.root, self.rungs);
        let mut per_method: Vec<(String, Vec<Interval>, Vec<Interval>)> = Vec::new();
        for &m in self.methods {
            let (mut mean_a, mut sampled) = (Vec::new(), Vec::new());
            for r in rungs {
                let ev = self.scores(r.name, m, RewardSet::ASN, "eval.json")?;
                let sv = self.scores(r.name, m, RewardSet::ASN, crate::study::SAMPLED)?;
                let salt = salts.take(2);
                mean_a.push(iqm_interval(&[ev], salt));
                sampled.push(iqm_interval(&[sv], salt + 1));
            }
            per_method.push((m.label().to_string(), mean_a, sampled));
        }
        for p in reppo_pilots::GRID_BASELINES {
            let mut v = Vec::new();
            for r in rungs {
                let salt = salts.take(1);
                v.push(iqm_interval(
                    &[scores(&baseline_evals(cfg, root, r, p)?)],
                    salt,
                ));
            }
            per_method.push((format!("`{p}`"), v.clone(), v));
        }
        let mut md = vec!["## Success along the ladder".into(), String::new()];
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
        Ok(md)
    }

    /// `## Probability of improvement`: `P(X > Y)` per rung for the paper's claims and
    /// two more, the verdicts recorded; sets `out["probability_of_improvement"]`.
    pub(crate) fn improvement_section(
        &self,
        salts: &mut Salts,
        verdicts: &mut Verdicts,
        out: &mut Value,
    ) -> Result<Vec<String>, LabError> {
        let mut md = vec![
            "## Probability of improvement".into(),
            String::new(),
            "`P(X > Y)` per rung, with 95% interval (mean action); in bold where the claim holds or is reversed.".into(),
            String::new(),
        ];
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
        claim_cols.retain(|(_, a, b)| self.methods.contains(a) && self.methods.contains(b));
        md.push(format!(
            "| rung | {} |",
            claim_cols
                .iter()
                .map(|c| c.0.clone())
                .collect::<Vec<_>>()
                .join(" | ")
        ));
        md.push(format!("|---|{}", "---|".repeat(claim_cols.len())));
        // Every claim column is in the verdict, in column order, even one without rungs.
        for c in &claim_cols {
            if !verdicts.0.iter().any(|v| v.0 == c.0) {
                verdicts.0.push((c.0.clone(), Vec::new()));
            }
        }
        let mut poi_json = json!({});
        for r in self.rungs {
            let mut cells = Vec::new();
            for (text, a, b) in &claim_cols {
                let x = self.scores(r.name, *a, RewardSet::ASN, "eval.json")?;
                let y = self.scores(r.name, *b, RewardSet::ASN, "eval.json")?;
                let p = poi_interval(&[x], &[y], salts.take(1));
                let v = verdict(&p);
                cells.push(if v == "undecided" {
                    iv(&p)
                } else {
                    format!("**{}**", iv(&p))
                });
                verdicts.record(text, r.name, v);
                poi_json[r.name][text.as_str()] = ij(&p);
            }
            md.push(format!("| `{}` | {} |", r.name, cells.join(" | ")));
        }
        md.push(String::new());
        out["probability_of_improvement"] = poi_json;
        Ok(md)
    }

    /// `## Reward combinations` on the paper's worlds (none when the report has none):
    /// RE-PPO's success per reward set and `P` between neighbours, the verdicts
    /// recorded; sets `out["reward_study"]`.
    pub(crate) fn reward_section(
        &self,
        salts: &mut Salts,
        verdicts: &mut Verdicts,
        out: &mut Value,
    ) -> Result<Vec<String>, LabError> {
        let reward_rungs: Vec<&Rung> = self
            .rungs
            .iter()
            .filter(|r| self.cfg.is_paper_rung(r))
            .collect();
        if reward_rungs.is_empty() {
            return Ok(Vec::new());
        }
        let mut md = vec![
            "## Reward combinations (RE-PPO, the paper's worlds)".into(),
            String::new(),
            format!(
                "{} seeds each; success IQM with 95% interval and `P(X > Y)`:",
                self.cfg.paper_seeds
            ),
            String::new(),
            "| world | ASN | AS | AN | SN | P(ASN > AS) | P(AS > AN) | P(AN > SN) |".into(),
            "|---|---|---|---|---|---|---|---|".into(),
        ];
        let sets = [RewardSet::ASN, RewardSet::AS, RewardSet::AN, RewardSet::SN];
        let mut reward_json = json!({});
        for r in reward_rungs {
            let sc: Vec<Vec<f64>> = sets
                .iter()
                .map(|s| self.scores(r.name, Method::RE_PPO, *s, "eval.json"))
                .collect::<Result<_, _>>()?;
            let mut cells = Vec::new();
            for (k, s) in sc.iter().enumerate() {
                let i = iqm_interval(std::slice::from_ref(s), salts.take(1));
                cells.push(iv(&i));
                reward_json[r.name][sets[k].name()] = ij(&i);
            }
            for (k, text) in [(0usize, "ASN > AS"), (1, "AS > AN"), (2, "AN > SN")] {
                let p = poi_interval(&[sc[k].clone()], &[sc[k + 1].clone()], salts.take(1));
                cells.push(format!("{} ({})", iv(&p), verdict(&p)));
                reward_json[r.name][format!("P({text})")] = ij(&p);
                verdicts.record(text, r.name, verdict(&p));
            }
            md.push(format!("| `{}` | {} |", r.name, cells.join(" | ")));
        }
        md.push(String::new());
        out["reward_study"] = reward_json;
        Ok(md)
    }

    /// `## Performance profiles`, pooled over rungs (each rung a task), and
    /// `study_profiles.png`; sets `out["performance_profiles"]`.
    pub(crate) fn profiles_section(
        &self,
        salts: &mut Salts,
        out: &mut Value,
    ) -> Result<Vec<String>, LabError> {
        let taus: Vec<f64> = (0..=20).map(|i| i as f64 / 20.0).collect();
        let mut prof_series = Vec::new();
        let mut prof_json = json!({});
        for &m in self.methods {
            let data: Vec<Vec<f64>> = self
                .rungs
                .iter()
                .map(|r| self.scores(r.name, m, RewardSet::ASN, "eval.json"))
                .collect::<Result<_, _>>()?;
            let prof = profile_intervals(&data, &taus, salts.take(100));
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
        let fig = self.root.join("study_profiles.png");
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
        out["performance_profiles"] = json!({"tau": taus, "methods": prof_json});
        Ok(vec![
            "## Performance profiles".into(),
            String::new(),
            "The fraction of runs whose success rate exceeds `tau`, averaged over the rungs (each rung weighs the same), with 95% stratified-bootstrap bands. A curve above another everywhere is better on every threshold.".into(),
            String::new(),
            "![performance profiles](study_profiles.png)".into(),
            String::new(),
        ])
    }

    /// `## Sample efficiency`: the AUC of the training success curve per method and rung
    /// and `P(RE-PPO > X)` on it, the verdicts recorded; sets `out["auc"]`.
    pub(crate) fn auc_section(
        &self,
        salts: &mut Salts,
        verdicts: &mut Verdicts,
        out: &mut Value,
    ) -> Result<Vec<String>, LabError> {
        let methods = self.methods;
        let mut md = vec![
            "## Sample efficiency (area under the training success curve)".into(),
            String::new(),
            "AUC: the success fraction of the training episodes in each twentieth of the budget, averaged (IQM over runs, 95% interval), and `P(RE-PPO > X)` on it (the paper's \"faster convergence\").".into(),
            String::new(),
            format!(
                "| rung | {} | P(RE-PPO > PPO) | P(RE-PPO > DRPAR-PPO) |",
                methods
                    .iter()
                    .map(|m| m.label())
                    .collect::<Vec<_>>()
                    .join(" | ")
            ),
            format!("|---|{}---|---|", "---|".repeat(methods.len())),
        ];
        let mut auc_json = json!({});
        for r in self.rungs {
            let runs: Vec<_> = main_grid(self.cfg)
                .into_iter()
                .filter(|x| x.world == r.name && x.rewards == RewardSet::ASN)
                .collect();
            let mut by_method = Vec::new();
            for &m in methods {
                let v: Vec<f64> = runs
                    .iter()
                    .filter(|x| x.method == m)
                    .map(|x| auc(&run_dir(self.root, x), x.steps, 20))
                    .collect::<Result<_, _>>()?;
                by_method.push(v);
            }
            let mut cells = Vec::new();
            for (k, v) in by_method.iter().enumerate() {
                let i = iqm_interval(std::slice::from_ref(v), salts.take(1));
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
                let p = poi_interval(&[re], &[y], salts.take(1));
                cells.push(format!("{} ({})", iv(&p), verdict(&p)));
                auc_json[r.name][text] = ij(&p);
                verdicts.record(text, r.name, verdict(&p));
            }
            md.push(format!("| `{}` | {} |", r.name, cells.join(" | ")));
        }
        md.push(String::new());
        out["auc"] = auc_json;
        Ok(md)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(lo: f64, hi: f64) -> Interval {
        Interval {
            point: 0.5 * (lo + hi),
            lo,
            hi,
        }
    }

    #[test]
    fn a_verdict_needs_the_whole_interval_on_one_side_of_a_half() {
        assert_eq!(verdict(&at(0.51, 0.9)), "holds");
        assert_eq!(verdict(&at(0.1, 0.49)), "reversed");
        assert_eq!(verdict(&at(0.5, 0.9)), "undecided");
        assert_eq!(verdict(&at(0.2, 0.8)), "undecided");
    }

    #[test]
    fn salts_advance_in_report_order_and_never_repeat() {
        let mut s = Salts::new();
        let (a, b, c) = (s.take(2), s.take(1), s.take(100));
        assert_eq!((a, b, c), (1002, 1003, 1103));
    }

    #[test]
    fn a_claim_that_wins_on_every_seed_holds_and_one_that_loses_is_reversed() {
        let dir = tempfile::tempdir().unwrap();
        // RE-PPO beats OMI-PPO on every seed; DRPAR-PPO loses to PPO on every seed.
        let cfg = crate::study_sections::fixtures::fixture(dir.path(), |m, seed| match m {
            Method::RE_PPO => 0.9 + 0.01 * seed as f64,
            Method::PPO => 0.8,
            Method::DRPAR_PPO => 0.2,
            _ => 0.5,
        });
        let (rungs, methods) = (cfg.rungs(), cfg.methods());
        let ladder = Ladder {
            cfg: &cfg,
            root: dir.path(),
            rungs: &rungs,
            methods: &methods,
        };
        let (mut salts, mut verdicts, mut out) = (Salts::new(), Verdicts::default(), json!({}));
        let md = ladder
            .improvement_section(&mut salts, &mut verdicts, &mut out)
            .unwrap();
        let row = md.iter().find(|l| l.starts_with("| `b-far`")).unwrap();
        assert!(row.contains("**1.00 [1.00, 1.00]**"), "{row}");
        let of = |claim: &str| verdicts.0.iter().find(|v| v.0 == claim).unwrap().1.clone();
        assert_eq!(of("RE-PPO > OMI-PPO"), vec![("b-far".to_string(), "holds")]);
        assert_eq!(
            of("DRPAR-PPO > PPO"),
            vec![("b-far".to_string(), "reversed")]
        );
        assert_eq!(
            out["probability_of_improvement"]["b-far"]["RE-PPO > OMI-PPO"]["point"],
            1.0
        );
        // Not a paper world: no reward study, and the salts are untouched by it.
        let before = salts.take(0);
        assert!(ladder
            .reward_section(&mut salts, &mut verdicts, &mut out)
            .unwrap()
            .is_empty());
        assert_eq!(salts.take(0), before);
    }

    #[test]
    fn the_verdict_table_groups_rungs_by_verdict_in_first_seen_order() {
        let mut v = Verdicts::default();
        v.record("A > B", "b", "holds");
        v.record("C > D", "b", "undecided");
        v.record("A > B", "city", "reversed");
        v.record("A > B", "b-far", "holds");
        v.0.push(("E > F".into(), Vec::new()));
        let mut out = json!({});
        let md = v.section(&mut out);
        assert_eq!(md[4], "| A > B | `b`, `b-far` | `city` | - |");
        assert_eq!(md[5], "| C > D | - | - | `b` |");
        assert_eq!(md[6], "| E > F | - | - | - |");
        assert_eq!(out["verdict"]["A > B"]["reversed"], "`city`");
    }
}
