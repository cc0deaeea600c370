//! The study: where does representation enhancement matter? A difficulty ladder from
//! the paper's worlds towards harder partial observation, every method on every rung
//! with enough seeds, and the statistics of Agarwal et al. 2021 ([`crate::rliable`]).
//!
//! The ladder, its budgets, seeds, methods, metrics and the rule that picks the
//! long-budget rungs are fixed here, before any result is seen (the committed
//! `docs/results/study.toml` records them for the committed report). Each rung changes
//! one thing of Scenario B (or is one of the paper's worlds):
//!
//! | rung | what changes | why |
//! |---|---|---|
//! | `a` | the paper's Scenario A | the paper's easy world |
//! | `b` | the paper's Scenario B | the paper's main world |
//! | `b-sensor-8` | rays 8 m instead of 13 m | less of the world in view |
//! | `b-sensor-5` | rays 5 m | the target is seen only close by: memory must carry the search |
//! | `b-arena-80` | an 80 m arena with 4x the pillars (same density) | more to explore beyond the sensor |
//! | `b-far` | start and target at least 25 m apart | the target starts out of view |
//! | `b-dense` | 16 to 24 pillars | more occlusion and more to avoid |
//! | `city` | the City | streets, buildings and trees |
//!
//! **Under a recipe** (`reppo study --recipe strong`, [`StudyRecipe`]) the same ladder
//! asks the paper's question again where learning works: the paper's four methods, each
//! with the recipe's network and PPO settings (the recurrent RE-PPO and OMI-PPO take the
//! recipe itself, the memoryless DRPAR-PPO and PPO its `-ppo` variant where one is built
//! in; each keeps its own observation mode, which is what DRPAR means), the recipe's
//! budget on every rung, every rung but `a` (which the paper's settings already
//! saturate), the same seeds on `b` as on the other rungs (3 by default), and neither
//! the reward study nor the long-budget column (the paper's settings answered those).

use crate::error::LabError;
use crate::grid::{run_all, run_dir, LearnerSettings, ReproduceConfig, RunSpec, SAMPLED_EVAL_FILE};
use reppo_ppo::{EvalReport, Method, NetSpec, PpoConfig, TrainConfig};
use reppo_run::recipe::Recipe;
use reppo_sim::{ConfigError, RewardSet, ScenarioKind, SimConfig};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One rung of the ladder.
#[derive(Clone, Debug)]
pub struct Rung {
    /// Its name (a folder under `runs/`).
    pub name: &'static str,
    /// What it changes.
    pub change: &'static str,
    /// Why it is on the ladder.
    pub why: &'static str,
    /// The world.
    pub sim: SimConfig,
    /// The paper's budget for a world of its kind, env steps (A 200k, the others 300k).
    pub budget: u64,
    /// One of the paper's own worlds (10 seeds and the reward study).
    pub paper: bool,
}

fn b_with(f: impl FnOnce(&mut SimConfig)) -> SimConfig {
    let mut s = SimConfig::for_scenario(ScenarioKind::B);
    f(&mut s);
    s
}

/// The ladder (see the module docs). Committed before its results were seen.
pub fn ladder() -> Vec<Rung> {
    vec![
        Rung {
            name: "a",
            change: "the paper's Scenario A",
            why: "the paper's easy world",
            sim: SimConfig::for_scenario(ScenarioKind::A),
            budget: 200_000,
            paper: true,
        },
        Rung {
            name: "b",
            change: "the paper's Scenario B",
            why: "the paper's main world",
            sim: SimConfig::for_scenario(ScenarioKind::B),
            budget: 300_000,
            paper: true,
        },
        Rung {
            name: "b-sensor-8",
            change: "rays 8 m long instead of 13 m",
            why: "less of the world in view",
            sim: b_with(|s| s.sensor.length = 8.0),
            budget: 300_000,
            paper: false,
        },
        Rung {
            name: "b-sensor-5",
            change: "rays 5 m long",
            why: "the target is seen only close by: memory must carry the search",
            sim: b_with(|s| s.sensor.length = 5.0),
            budget: 300_000,
            paper: false,
        },
        Rung {
            name: "b-arena-80",
            change: "an 80 m arena with 16 to 32 pillars (B's density)",
            why: "more to explore beyond the sensor's reach",
            sim: b_with(|s| {
                s.arena.size = 80.0;
                s.pillars.min_count = 16;
                s.pillars.max_count = 32;
            }),
            budget: 300_000,
            paper: false,
        },
        Rung {
            name: "b-far",
            change: "start and target at least 25 m apart",
            why: "the target starts out of view",
            sim: b_with(|s| s.spawn.min_distance = 25.0),
            budget: 300_000,
            paper: false,
        },
        Rung {
            name: "b-dense",
            change: "16 to 24 pillars",
            why: "more occlusion and more to avoid",
            sim: b_with(|s| {
                s.pillars.min_count = 16;
                s.pillars.max_count = 24;
            }),
            budget: 300_000,
            paper: false,
        },
        Rung {
            name: "city",
            change: "the City",
            why: "streets, buildings and trees (the paper's section 4.4)",
            sim: SimConfig::for_scenario(ScenarioKind::City),
            budget: 300_000,
            paper: false,
        },
    ]
}

/// The learned methods of the study.
pub const STUDY_METHODS: [Method; 5] = [
    Method::RE_PPO,
    Method::OMI_PPO,
    Method::DRPAR_PPO,
    Method::PPO,
    Method::RE_PPO_ATTN,
];

/// The methods of the long-budget column: memory against none, both with DRPAR.
pub const LONG_METHODS: [Method; 2] = [Method::RE_PPO, Method::DRPAR_PPO];

/// The learned methods of a study under a recipe: the paper's four. RE-PPO-Attn is left
/// out: its fusion is not part of the paper's question and no recipe was searched for it.
pub const RECIPE_METHODS: [Method; 4] = Method::ALL;

/// The default seeds per rung of a study under a recipe (its runs cost 5x to 50x the
/// paper's: 3 seeds fit the compute, 5 are a `--seeds 5` away).
pub const RECIPE_SEEDS: usize = 3;

/// A study's recipe: the network and PPO settings each method trains with, resolved from
/// the named recipe when the study is made (and pinned in the output's `study.toml`, so a
/// rebuilt recipe cannot change a half-done study).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyRecipe {
    /// The recipe given (`--recipe`): a built-in name or a `.toml` file.
    pub name: String,
    /// Each method's settings, in the study's method order.
    pub methods: Vec<MethodRecipe>,
}

/// One method's settings under a study's recipe.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodRecipe {
    /// The method.
    pub method: Method,
    /// The recipe its settings come from.
    pub recipe: String,
    /// That recipe's budget, env steps (before the study's `scale`).
    pub total_steps: u64,
    /// The network: the recipe's body and heads in the method's observation mode.
    pub net: NetSpec,
    /// PPO's settings.
    pub ppo: PpoConfig,
}

impl StudyRecipe {
    /// Resolves recipe `name` for `methods`: a method with a memoryless (`mlp`) body takes
    /// the built-in recipe `<name>-ppo` where there is one, every other method `name`
    /// itself; the recipe's body must be the method's kind of body (a recurrent recipe
    /// cannot stand for PPO), and the method keeps its own observation mode.
    pub fn resolve(name: &str, methods: &[Method]) -> Result<Self, ConfigError> {
        let mut out = Vec::new();
        for &m in methods {
            // The one rule of a recipe for a method (`reppo_run::recipe`), as `reppo train
            // --recipe R --method M` resolves it.
            let recipe = Recipe::for_method(name, m)?;
            let tc = recipe.apply_for_method(
                &TrainConfig {
                    method: m,
                    ..TrainConfig::default()
                },
                m,
            )?;
            out.push(MethodRecipe {
                method: m,
                recipe: recipe.name.clone(),
                total_steps: tc.total_steps,
                net: tc.net.clone().unwrap_or_else(|| m.net()),
                ppo: tc.ppo,
            });
        }
        Ok(StudyRecipe {
            name: name.to_string(),
            methods: out,
        })
    }

    /// The settings of method `m`, if the recipe has it.
    pub fn of(&self, m: Method) -> Option<&MethodRecipe> {
        self.methods.iter().find(|x| x.method == m)
    }
}

/// The least success (mean over runs of the best method) for a rung to count as one
/// where "some method learns at all" (the long-budget rule).
pub const LEARNS_AT_ALL: f64 = 0.1;

/// What `reppo study` runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StudyConfig {
    /// Seeds on the paper's worlds (`a`, `b`) and for their reward study.
    pub paper_seeds: usize,
    /// Seeds on the other rungs.
    pub seeds: usize,
    /// Parallel workers (not part of the results).
    pub jobs: usize,
    /// Fraction of every budget (1.0: the paper's; `--quick` 0.1).
    pub scale: f64,
    /// Evaluation episodes per model.
    pub eval_episodes: usize,
    /// The long-budget column's factor of the budget (0 = no column).
    pub long_factor: f64,
    /// Its seeds.
    pub long_seeds: usize,
    /// The small ladder of `--quick` (a, b, b-sensor-5, city).
    pub quick: bool,
    /// Only these rungs (`--rungs`; empty: every rung of the study). A study run in
    /// chunks runs a few rungs at a time into the same folder.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rungs: Vec<String>,
    /// Only these learned methods (`--methods`; empty: every method of the study), e.g.
    /// one method under a learning aid's recipe for its ablation.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub only_methods: Vec<Method>,
    /// PPO settings of every run (of a study without a recipe).
    pub ppo: PpoConfig,
    /// The recipe the learned methods train with (`--recipe`; none: the paper's
    /// settings). See the module docs for what changes under a recipe.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recipe: Option<StudyRecipe>,
}

impl Default for StudyConfig {
    fn default() -> Self {
        Self {
            paper_seeds: 10,
            seeds: 5,
            jobs: 2,
            scale: 1.0,
            eval_episodes: 100,
            long_factor: 5.0,
            long_seeds: 3,
            quick: false,
            rungs: Vec::new(),
            only_methods: Vec::new(),
            ppo: PpoConfig::default(),
            recipe: None,
        }
    }
}

impl StudyConfig {
    /// The `--quick` study: the small ladder, 3 seeds, a tenth of the budgets, 50
    /// evaluation episodes, a long column of 3x with 2 seeds.
    pub fn quick() -> Self {
        Self {
            paper_seeds: 3,
            seeds: 3,
            scale: 0.1,
            eval_episodes: 50,
            long_factor: 3.0,
            long_seeds: 2,
            quick: true,
            ..Self::default()
        }
    }

    /// The rungs this study can run: the ladder (the small one of `--quick`), without
    /// `a` under a recipe.
    pub fn ladder(&self) -> Vec<Rung> {
        ladder()
            .into_iter()
            .filter(|r| !self.quick || ["a", "b", "b-sensor-5", "city"].contains(&r.name))
            .filter(|r| self.recipe.is_none() || r.name != "a")
            .collect()
    }

    /// The rungs this study runs: [`Self::ladder`], or the ones `rungs` names.
    pub fn rungs(&self) -> Vec<Rung> {
        self.ladder()
            .into_iter()
            .filter(|r| self.rungs.is_empty() || self.rungs.iter().any(|n| n == r.name))
            .collect()
    }

    /// The learned methods: the paper's four under a recipe, else [`STUDY_METHODS`].
    pub fn methods(&self) -> Vec<Method> {
        let all = match &self.recipe {
            Some(r) => r.methods.iter().map(|m| m.method).collect(),
            None => STUDY_METHODS.to_vec(),
        };
        all.into_iter()
            .filter(|m| self.only_methods.is_empty() || self.only_methods.contains(m))
            .collect()
    }

    /// Whether `rung` is one of the paper's worlds in this study (more seeds, the reward
    /// study); under a recipe no rung is.
    pub fn is_paper_rung(&self, rung: &Rung) -> bool {
        rung.paper && self.recipe.is_none()
    }

    /// The seeds of `rung`'s cells (and of its baselines).
    pub fn seeds_of(&self, rung: &Rung) -> usize {
        if self.is_paper_rung(rung) {
            self.paper_seeds
        } else {
            self.seeds
        }
    }

    /// The settings of the grid runner (jobs, evaluation episodes, PPO).
    pub fn runner(&self) -> ReproduceConfig {
        ReproduceConfig {
            seeds: self.paper_seeds,
            jobs: self.jobs,
            scale: self.scale,
            eval_episodes: self.eval_episodes,
            ppo: self.ppo.clone(),
        }
    }

    /// Checks the settings, naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (f, v) in [
            ("paper_seeds", self.paper_seeds),
            ("seeds", self.seeds),
            ("long_seeds", self.long_seeds),
        ] {
            if !(1..=100).contains(&v) {
                return Err(ConfigError::new(f, v, "must be in 1..=100"));
            }
        }
        if !(self.long_factor == 0.0 || (1.0..=20.0).contains(&self.long_factor)) {
            return Err(ConfigError::new(
                "long_factor",
                self.long_factor,
                "must be 0 or in [1, 20]",
            ));
        }
        let names: Vec<&str> = self.ladder().iter().map(|r| r.name).collect();
        if let Some(bad) = self.rungs.iter().find(|n| !names.contains(&n.as_str())) {
            return Err(ConfigError::new(
                "rungs",
                bad,
                format!("expected rungs among {}", names.join(", ")),
            ));
        }
        if self.methods().is_empty() {
            return Err(ConfigError::new(
                "methods",
                format!("{:?}", self.only_methods),
                "none of them is a method of this study",
            ));
        }
        if !self.only_methods.is_empty() && self.recipe.is_none() {
            return Err(ConfigError::new(
                "methods",
                format!("{:?}", self.only_methods),
                "a study at the paper's settings runs every method (its reward study and long column need them); give --methods with --recipe",
            ));
        }
        if self.recipe.is_some() && self.long_factor != 0.0 {
            return Err(ConfigError::new(
                "long_factor",
                self.long_factor,
                "a study under a recipe has no long-budget column (give 0 or leave it out)",
            ));
        }
        self.runner().validate()?;
        for r in main_grid(self) {
            crate::grid::train_config(&self.runner(), &r, 1).validate()?;
        }
        Ok(())
    }
}

/// The budget of method `m` on rung `r`: the rung's (the paper's), or the recipe's.
pub fn budget(cfg: &StudyConfig, r: &Rung, m: Method, factor: f64) -> u64 {
    let base = cfg
        .recipe
        .as_ref()
        .and_then(|x| x.of(m))
        .map_or(r.budget, |x| x.total_steps);
    ((base as f64 * cfg.scale * factor).round() as u64).max(1)
}

fn study_spec(
    cfg: &StudyConfig,
    cell: &str,
    rung: &Rung,
    method: Method,
    rewards: RewardSet,
    seed: u64,
    steps: u64,
) -> RunSpec {
    let mut r = RunSpec {
        name: String::new(),
        method,
        scenario: rung.sim.scenario,
        world: rung.name.into(),
        sim: rung.sim.clone(),
        rewards,
        seed,
        steps,
        snapshot_every: 0,
        zero_shot_city: false,
        learner: cfg
            .recipe
            .as_ref()
            .and_then(|x| x.of(method))
            .map(|x| LearnerSettings {
                net: x.net.clone(),
                ppo: x.ppo.clone(),
            }),
    };
    let tc = crate::grid::train_config(&cfg.runner(), &r, 1);
    r.name = format!("{cell}/{}", reppo_run::run_name(&tc));
    r
}

/// The main column and the reward study: every method on every rung; RE-PPO with AS,
/// AN and SN on the paper's worlds.
pub fn main_grid(cfg: &StudyConfig) -> Vec<RunSpec> {
    let mut runs = Vec::new();
    for rung in cfg.rungs() {
        for seed in 1..=cfg.seeds_of(&rung) as u64 {
            for m in cfg.methods() {
                runs.push(study_spec(
                    cfg,
                    rung.name,
                    &rung,
                    m,
                    RewardSet::ASN,
                    seed,
                    budget(cfg, &rung, m, 1.0),
                ));
            }
            if cfg.is_paper_rung(&rung) {
                for rw in [RewardSet::AS, RewardSet::AN, RewardSet::SN] {
                    runs.push(study_spec(
                        cfg,
                        rung.name,
                        &rung,
                        Method::RE_PPO,
                        rw,
                        seed,
                        budget(cfg, &rung, Method::RE_PPO, 1.0),
                    ));
                }
            }
        }
    }
    runs.sort_by_key(|r| std::cmp::Reverse(crate::grid::cost(r)));
    runs
}

/// The rungs of the long-budget column, by the rule fixed in advance: the paper's B,
/// and the two hardest rungs (lowest success of their best method) where that best
/// method's mean success is at least [`LEARNS_AT_ALL`]. None under a recipe.
pub fn long_rungs(cfg: &StudyConfig, root: &Path) -> Result<Vec<&'static str>, LabError> {
    if cfg.recipe.is_some() {
        return Ok(Vec::new());
    }
    let mut candidates = Vec::new();
    for rung in cfg.rungs() {
        if rung.paper {
            continue;
        }
        let mut best = f64::NEG_INFINITY;
        for m in STUDY_METHODS {
            let ev = evals(cfg, root, rung.name, m, RewardSet::ASN, "eval.json")?;
            let sr: Vec<f64> = ev.iter().map(|e| e.success_rate).collect();
            best = best.max(crate::rliable::mean(&sr));
        }
        if best >= LEARNS_AT_ALL {
            candidates.push((best, rung.name));
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec!["b"];
    out.extend(candidates.iter().take(2).map(|c| c.1));
    Ok(out)
}

/// The long-budget column on `rungs`.
pub fn long_grid(cfg: &StudyConfig, rungs: &[&str]) -> Vec<RunSpec> {
    let mut runs = Vec::new();
    if cfg.long_factor == 0.0 {
        return runs;
    }
    for rung in cfg.rungs().iter().filter(|r| rungs.contains(&r.name)) {
        for seed in 1..=cfg.long_seeds as u64 {
            for m in LONG_METHODS {
                let cell = format!("{}-long", rung.name);
                runs.push(study_spec(
                    cfg,
                    &cell,
                    rung,
                    m,
                    RewardSet::ASN,
                    seed,
                    budget(cfg, rung, m, cfg.long_factor),
                ));
            }
        }
    }
    runs
}

/// The per-seed evaluations of a cell (`runs/<cell>/<method>-...-s<seed>/<file>`).
pub fn evals(
    cfg: &StudyConfig,
    root: &Path,
    cell: &str,
    m: Method,
    rewards: RewardSet,
    file: &str,
) -> Result<Vec<EvalReport>, LabError> {
    let rung = cfg
        .rungs()
        .into_iter()
        .find(|r| cell.trim_end_matches("-long") == r.name)
        .expect("a rung of the study");
    let seeds = if cell.ends_with("-long") {
        cfg.long_seeds
    } else {
        cfg.seeds_of(&rung)
    };
    (1..=seeds as u64)
        .map(|seed| {
            let r = study_spec(cfg, cell, &rung, m, rewards, seed, 1);
            let path = run_dir(root, &r).join(file);
            let bytes = std::fs::read(&path).map_err(LabError::io("cannot read", &path))?;
            serde_json::from_slice(&bytes).map_err(|source| LabError::BadResult { path, source })
        })
        .collect()
}

/// The oracle's and the reactive rule's evaluations of every rung (the episodes of each
/// seed), under `baselines/<rung>/`.
pub fn run_study_baselines(cfg: &StudyConfig, root: &Path) -> Result<(), LabError> {
    for rung in cfg.rungs() {
        let dir = root.join("baselines").join(rung.name);
        crate::grid::write_baselines(
            &rung.sim,
            cfg.seeds_of(&rung),
            cfg.eval_episodes,
            |pilot, seed| dir.join(format!("{pilot}-s{seed}.json")),
        )?;
    }
    Ok(())
}

/// The baseline evaluations of a rung.
pub fn baseline_evals(
    cfg: &StudyConfig,
    root: &Path,
    rung: &Rung,
    pilot: &str,
) -> Result<Vec<EvalReport>, LabError> {
    (1..=cfg.seeds_of(rung) as u64)
        .map(|seed| {
            let path = root
                .join("baselines")
                .join(rung.name)
                .join(format!("{pilot}-s{seed}.json"));
            let bytes = std::fs::read(&path).map_err(LabError::io("cannot read", &path))?;
            serde_json::from_slice(&bytes).map_err(|source| LabError::BadResult { path, source })
        })
        .collect()
}

/// Runs the whole study: the main column and the reward study, the baselines, then the
/// long-budget column on the rungs the rule picks; resumable like `reppo reproduce`.
pub fn run_study(
    cfg: &StudyConfig,
    root: &Path,
    mut progress: impl FnMut(&str) + Send,
) -> Result<Vec<&'static str>, LabError> {
    let runner = cfg.runner();
    let main = main_grid(cfg);
    progress(&if cfg.recipe.is_some() {
        format!("the learned methods under the recipe: {} runs", main.len())
    } else {
        format!("main column and reward study: {} runs", main.len())
    });
    run_all(&runner, &main, root, &mut progress)?;
    progress("evaluating the oracle and reactive baselines on every rung");
    run_study_baselines(cfg, root)?;
    let rungs = long_rungs(cfg, root)?;
    let long = long_grid(cfg, &rungs);
    if !long.is_empty() {
        progress(&format!(
            "long-budget column ({}x, {} seeds) on {}: {} runs",
            cfg.long_factor,
            cfg.long_seeds,
            rungs.join(", "),
            long.len()
        ));
        run_all(&runner, &long, root, &mut progress)?;
    }
    Ok(rungs)
}

/// The file of a run's sampled-action evaluation.
pub const SAMPLED: &str = SAMPLED_EVAL_FILE;

#[cfg(test)]
mod tests {
    use super::*;

    /// `reppo study --recipe strong-novelty` gives the memoryless methods the bonus too
    /// (`strong-novelty-ppo`, kept by its own ablation), each in its observation mode.
    #[test]
    fn the_novelty_recipe_resolves_to_its_memoryless_twin_for_ppo_and_drpar_ppo() {
        let methods = [
            Method::parse("re-ppo").unwrap(),
            Method::parse("drpar-ppo").unwrap(),
            Method::parse("ppo").unwrap(),
        ];
        let r = StudyRecipe::resolve("strong-novelty", &methods).unwrap();
        for m in methods {
            let x = r.of(m).unwrap();
            assert_eq!(x.ppo.novelty_coef, 0.01, "{}", m.name());
            assert_eq!(x.net.obs_mode, m.obs_mode());
            let memoryless = m.body().kind == "mlp";
            assert_eq!(x.net.body.kind == "mlp", memoryless);
            let want = if memoryless {
                "strong-novelty-ppo"
            } else {
                "strong-novelty"
            };
            assert_eq!(x.recipe, want);
        }
    }
}
