//! The reproduction grid (the paper's section 4) as a list of independent runs, and a
//! parallel, resumable runner for them.

use crate::error::LabError;
use reppo_ppo::eval::{evaluate, EvalReport};
use reppo_ppo::io::write_atomic;
use reppo_ppo::{checkpoint, Method, NetSpec, PpoConfig, TrainConfig};
use reppo_run::Run;
use reppo_sim::{ConfigError, RewardSet, ScenarioKind, SimConfig};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// What `reppo reproduce` runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReproduceConfig {
    /// Seeds per cell (the paper: 3).
    pub seeds: usize,
    /// Parallel workers.
    pub jobs: usize,
    /// Fraction of the paper's budgets (1.0: A 200k, B and City 300k steps, reward-study
    /// points every 50k); `--quick` is 0.1.
    pub scale: f64,
    /// Evaluation episodes per model (the paper: 100).
    pub eval_episodes: usize,
    /// PPO settings of every run.
    pub ppo: PpoConfig,
}

impl Default for ReproduceConfig {
    fn default() -> Self {
        Self {
            seeds: 3,
            jobs: 2,
            scale: 1.0,
            eval_episodes: 100,
            ppo: PpoConfig::default(),
        }
    }
}

impl ReproduceConfig {
    /// Training budget of a scenario, env steps.
    pub fn budget(&self, s: ScenarioKind) -> u64 {
        ((reppo_ppo::config::paper_budget(s) as f64 * self.scale).round() as u64).max(1)
    }
    /// Spacing of the reward study's evaluation points (the paper: 50k).
    pub fn study_interval(&self) -> u64 {
        ((50_000.0 * self.scale).round() as u64).max(1)
    }
    /// The reward study's evaluation points of a scenario (Tables 4-5's rows).
    pub fn study_points(&self, s: ScenarioKind) -> Vec<u64> {
        let k = if s == ScenarioKind::A { 4 } else { 6 };
        (1..=k).map(|i| i * self.study_interval()).collect()
    }
    /// Checks the values, naming the setting (`seeds`, `jobs`, `scale`, `eval_episodes`,
    /// `ppo.*`). Every run of the grid is validated again when it is built.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(1..=1000).contains(&self.seeds) {
            return Err(ConfigError::new("seeds", self.seeds, "must be in 1..=1000"));
        }
        if !(1..=1024).contains(&self.jobs) {
            return Err(ConfigError::new("jobs", self.jobs, "must be in 1..=1024"));
        }
        // At least one update per run and at most 100x the paper's budgets: a smaller
        // scale makes the reward study's snapshot spacing collapse (a file per update).
        if !(self.scale.is_finite() && (1e-3..=100.0).contains(&self.scale)) {
            return Err(ConfigError::new(
                "scale",
                self.scale,
                "must be in [0.001, 100]",
            ));
        }
        if !(1..=10_000).contains(&self.eval_episodes) {
            return Err(ConfigError::new(
                "eval_episodes",
                self.eval_episodes,
                "must be in 1..=10000",
            ));
        }
        let probe = TrainConfig {
            ppo: self.ppo.clone(),
            ..TrainConfig::default()
        };
        probe.validate()?;
        for r in grid(self) {
            train_config(self, &r, 1).validate()?;
        }
        Ok(())
    }
}

/// One training run of the grid and the evaluations made of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Folder under `runs/`: the grid cell's prefix (if any) and the run's name
    /// (`reppo_run::run_name`).
    pub name: String,
    /// Method.
    pub method: Method,
    /// Scenario trained in (the kind of `sim`).
    pub scenario: ScenarioKind,
    /// The world: a scenario's defaults, or a rung of the study's ladder.
    pub world: String,
    /// Its simulator config (the reward set is `rewards`).
    pub sim: SimConfig,
    /// Reward combination.
    pub rewards: RewardSet,
    /// Seed.
    pub seed: u64,
    /// Env steps.
    pub steps: u64,
    /// Reward-study snapshot spacing (0 = none).
    pub snapshot_every: u64,
    /// Also evaluate zero-shot in the City (the paper's section 4.4).
    pub zero_shot_city: bool,
    /// The run's own network and PPO settings (a recipe study's); `None`: the method's
    /// network and the grid's PPO settings.
    pub learner: Option<LearnerSettings>,
}

/// A run's network and PPO settings when they are its own rather than the grid's (the
/// settings a recipe gives its method, resolved once when the grid is made).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerSettings {
    /// The network (the method's observation mode, the recipe's body and heads).
    pub net: NetSpec,
    /// PPO's settings.
    pub ppo: PpoConfig,
}

/// Every run of the grid: the four methods x A, B and the City x seeds; the reward study
/// (RE-PPO with AS, AN, SN in A and B; ASN is the RE-PPO run itself); and, beyond the
/// paper, RE-PPO with attention fusion and RE-PPO with the progressive reward (ASNP) in
/// all three worlds, and the four methods at free altitude (`b3d`, `city3d`). Longest
/// first.
pub fn grid(cfg: &ReproduceConfig) -> Vec<RunSpec> {
    let mut runs = Vec::new();
    for scenario in [ScenarioKind::B, ScenarioKind::A, ScenarioKind::City] {
        let paper_world = scenario != ScenarioKind::City;
        for seed in 1..=cfg.seeds as u64 {
            for method in Method::ALL {
                let study = method == Method::RE_PPO && paper_world;
                runs.push(spec(
                    cfg,
                    method,
                    scenario,
                    RewardSet::ASN,
                    seed,
                    study,
                    method == Method::RE_PPO && scenario == ScenarioKind::B,
                ));
            }
            if paper_world {
                for rewards in [RewardSet::AS, RewardSet::AN, RewardSet::SN] {
                    runs.push(spec(
                        cfg,
                        Method::RE_PPO,
                        scenario,
                        rewards,
                        seed,
                        true,
                        false,
                    ));
                }
            }
            runs.push(spec(
                cfg,
                Method::RE_PPO_ATTN,
                scenario,
                RewardSet::ASN,
                seed,
                false,
                false,
            ));
            runs.push(spec(
                cfg,
                Method::RE_PPO,
                scenario,
                RewardSet::ASNP,
                seed,
                false,
                false,
            ));
        }
    }
    // Beyond the paper: free altitude, the four methods in both space worlds.
    for scenario in [ScenarioKind::B3d, ScenarioKind::City3d] {
        for seed in 1..=cfg.seeds as u64 {
            for method in Method::ALL {
                runs.push(spec(
                    cfg,
                    method,
                    scenario,
                    RewardSet::ASN,
                    seed,
                    false,
                    false,
                ));
            }
        }
    }
    // Memory networks cost about three times a memoryless one: start them first.
    runs.sort_by_key(|r| std::cmp::Reverse(cost(r)));
    runs
}

/// A hand-written pilot's evaluation in the grid: the same held-out episodes as the
/// models of seed `seed` (`eval_seed = 1000 + seed`).
#[derive(Clone, Debug, PartialEq)]
pub struct BaselineSpec {
    /// `astar-oracle` or `reactive`.
    pub pilot: &'static str,
    /// World.
    pub scenario: ScenarioKind,
    /// The seed whose evaluation episodes it flies.
    pub seed: u64,
}

impl BaselineSpec {
    /// Its file under `baselines/`.
    pub fn file(&self) -> String {
        format!("{}-{}-s{}.json", self.pilot, self.scenario, self.seed)
    }
}

/// The ceiling and floor of every world: the oracle and the reactive rule on each seed's
/// evaluation episodes.
pub fn baselines(cfg: &ReproduceConfig) -> Vec<BaselineSpec> {
    let mut out = Vec::new();
    for scenario in [ScenarioKind::A, ScenarioKind::B, ScenarioKind::City] {
        for pilot in reppo_pilots::GRID_BASELINES {
            for seed in 1..=cfg.seeds as u64 {
                out.push(BaselineSpec {
                    pilot,
                    scenario,
                    seed,
                });
            }
        }
    }
    out
}

/// The one baseline loop of the grids: flies every hand-written pilot on the held-out
/// episodes of seeds `1..=seeds` in world `sim` (`episodes` each, the learned runs'
/// evaluation seeds), writing each evaluation to `file(pilot, seed)` unless it is
/// already there. Returns how many it wrote.
pub fn write_baselines(
    sim: &SimConfig,
    seeds: usize,
    episodes: usize,
    file: impl Fn(&'static str, u64) -> PathBuf,
) -> Result<usize, LabError> {
    let mut made = 0;
    for pilot in reppo_pilots::GRID_BASELINES {
        for seed in 1..=seeds as u64 {
            let path = file(pilot, seed);
            if path.exists() {
                continue;
            }
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir).map_err(LabError::io("cannot create", dir))?;
            }
            let mut p = reppo_pilots::pilot_by_name(pilot).expect("a known pilot");
            let r = reppo_ppo::evaluate_pilot(
                p.as_mut(),
                sim,
                episodes,
                reppo_ppo::held_out_eval_seed(seed),
                false,
            );
            write_atomic(&path, &serde_json::to_vec(&r).expect("serialises"))?;
            made += 1;
        }
    }
    Ok(made)
}

/// Evaluates every baseline not yet written under `root/baselines/`.
pub fn run_baselines(cfg: &ReproduceConfig, root: &Path) -> Result<(), LabError> {
    let dir = root.join("baselines");
    for scenario in [ScenarioKind::A, ScenarioKind::B, ScenarioKind::City] {
        let mut sim = SimConfig::for_scenario(scenario);
        sim.reward.set = RewardSet::ASN;
        write_baselines(&sim, cfg.seeds, cfg.eval_episodes, |pilot, seed| {
            dir.join(
                BaselineSpec {
                    pilot,
                    scenario,
                    seed,
                }
                .file(),
            )
        })?;
    }
    Ok(())
}

fn spec(
    cfg: &ReproduceConfig,
    method: Method,
    scenario: ScenarioKind,
    rewards: RewardSet,
    seed: u64,
    study: bool,
    zero_shot_city: bool,
) -> RunSpec {
    let mut sim = SimConfig::for_scenario(scenario);
    if scenario.is_space() {
        // The grid's free-altitude rows fly the envelope they were committed with
        // (docs/results/REPORT.md), not the default chosen after them (issue 44).
        sim.space = Some(reppo_sim::config::SpaceConfig::open());
    }
    let mut r = RunSpec {
        name: String::new(),
        world: scenario.name().into(),
        sim,
        method,
        scenario,
        rewards,
        seed,
        steps: cfg.budget(scenario),
        snapshot_every: if study { cfg.study_interval() } else { 0 },
        zero_shot_city,
        learner: None,
    };
    // One rule names run folders, the CLI's.
    r.name = reppo_run::run_name(&train_config(cfg, &r, 1));
    r
}

/// Bytes a grid writes: `(typical, at most)`. A run keeps its resumable checkpoint
/// (weights and two optimiser moments), its weights-only snapshots, its logs and its
/// evaluations; episodes.csv is at most 64 bytes per step (one-step episodes).
pub fn write_estimate(cfg: &ReproduceConfig, runs: &[RunSpec]) -> (u64, u64) {
    let (mut typical, mut most) = (0u64, 0u64);
    for r in runs {
        let tc = train_config(cfg, r, 1);
        let params = reppo_nn::param_count(&tc.net_config()).unwrap_or(0) as u64;
        let snapshots = tc.snapshot_every_steps.max(1);
        let snapshots = if tc.snapshot_every_steps == 0 {
            0
        } else {
            tc.planned_steps() / snapshots
        };
        let fixed = 12 * params + snapshots * 4 * params + 600_000;
        typical += fixed + tc.planned_steps() * 2;
        most += fixed + tc.planned_steps() * 64;
    }
    (typical, most)
}

/// Relative cost of a run, for ordering and the ETA.
pub fn cost(r: &RunSpec) -> u64 {
    // A memory network costs about three times a memoryless one per step.
    let per_step = if r.method.body().kind == "omi" { 3 } else { 1 };
    r.steps * per_step
}

/// The training config of a run.
pub fn train_config(cfg: &ReproduceConfig, r: &RunSpec, threads: usize) -> TrainConfig {
    let mut sim = r.sim.clone();
    sim.reward.set = r.rewards;
    TrainConfig {
        method: r.method,
        net: r.learner.as_ref().map(|l| l.net.clone()),
        total_steps: r.steps,
        seed: r.seed,
        threads,
        checkpoint_every: 10,
        snapshot_every_steps: r.snapshot_every,
        eval_episodes: cfg.eval_episodes,
        eval_seed: reppo_ppo::held_out_eval_seed(r.seed),
        init_from: None,
        ppo: r
            .learner
            .as_ref()
            .map_or_else(|| cfg.ppo.clone(), |l| l.ppo.clone()),
        sim,
        worlds: None,
    }
}

/// File of the final model's evaluation with sampled actions (the default one,
/// `eval.json`, flies the mean action).
pub const SAMPLED_EVAL_FILE: &str = "eval_sampled.json";

/// File of the evaluation at reward-study point `step`.
pub fn study_eval_file(step: u64) -> String {
    format!("eval_step_{step:09}.json")
}

/// Trains (or resumes) one run and makes its evaluations; writes `DONE` at the end.
///
/// `eval.json` (mean action) comes from [`Run::finish`]; this adds the sampled-action
/// evaluation, the City zero-shot one and the reward study's snapshot evaluations.
pub fn run_one(
    cfg: &ReproduceConfig,
    r: &RunSpec,
    dir: &Path,
    threads: usize,
) -> Result<(), LabError> {
    let started = Instant::now();
    let tc = train_config(cfg, r, threads);
    // A folder the grid made but that never got its config (killed while creating it)
    // holds nothing worth keeping: start it again.
    if dir.is_dir() && !dir.join(reppo_run::CONFIG_FILE).exists() {
        std::fs::remove_dir_all(dir).map_err(LabError::io("cannot remove", dir))?;
    }
    let mut run = Run::open(tc.clone(), dir)?;
    run.train(|_| true)?;
    run.finish()?;
    let eval_seed = tc.eval_seed;
    let write = |name: &str, rep: &EvalReport| -> Result<(), LabError> {
        write_atomic(
            &dir.join(name),
            &serde_json::to_vec(rep).expect("serialises"),
        )?;
        Ok(())
    };
    // Sampled actions too: a mean-action policy can loop until the step limit where
    // sampling escapes (docs/LEARNER.md), and the paper does not say which it flew.
    write(
        SAMPLED_EVAL_FILE,
        &run.evaluate(&tc.sim, cfg.eval_episodes, eval_seed, true),
    )?;
    if r.zero_shot_city {
        let mut city = SimConfig::for_scenario(ScenarioKind::City);
        city.reward = tc.sim.reward.clone();
        write(
            "eval_zeroshot_city.json",
            &run.evaluate(&city, cfg.eval_episodes, eval_seed, false),
        )?;
    }
    if r.snapshot_every > 0 {
        for step in cfg.study_points(r.scenario) {
            let ck = checkpoint::load(&run.snapshot_path(step))?;
            write(
                &study_eval_file(step),
                &evaluate(
                    &ck.model,
                    r.method.name(),
                    tc.net_spec().obs_mode,
                    &tc.sim,
                    cfg.eval_episodes,
                    eval_seed,
                    false,
                ),
            )?;
        }
    }
    // What this invocation spent on the run (a resumed run adds to what it had).
    let before = run_seconds(dir).unwrap_or(0.0);
    let timing = serde_json::json!({"seconds": before + started.elapsed().as_secs_f64(), "threads": threads});
    write_atomic(&dir.join(TIMING_FILE), timing.to_string().as_bytes())?;
    write_atomic(&dir.join(DONE_FILE), b"done\n")?;
    Ok(())
}

/// Seconds a run of a grid took to train and evaluate, summed over the invocations that
/// worked on it (`timing.json`), if recorded.
pub fn run_seconds(dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join(TIMING_FILE)).ok()?;
    serde_json::from_str::<serde_json::Value>(&text).ok()?["seconds"].as_f64()
}

/// The file recording a run's compute time.
pub const TIMING_FILE: &str = "timing.json";

/// The marker of a finished run of a grid.
pub const DONE_FILE: &str = "DONE";

/// Runs every run of `runs` not yet `DONE` under `root/runs/` on `cfg.jobs` workers,
/// printing a progress line per finished run. Returns the first error, if any, after
/// the other workers finish their current run.
pub fn run_all(
    cfg: &ReproduceConfig,
    runs: &[RunSpec],
    root: &Path,
    mut progress: impl FnMut(&str) + Send,
) -> Result<(), LabError> {
    let runs_dir = root.join("runs");
    std::fs::create_dir_all(&runs_dir).map_err(LabError::io("cannot create", &runs_dir))?;
    let todo: VecDeque<RunSpec> = runs
        .iter()
        .filter(|r| !runs_dir.join(&r.name).join(DONE_FILE).exists())
        .cloned()
        .collect();
    let total_cost: u64 = todo.iter().map(cost).sum();
    let skipped = runs.len() - todo.len();
    if skipped > 0 {
        progress(&format!(
            "{skipped} of {} runs already done, skipped",
            runs.len()
        ));
    }
    let workers = cfg.jobs.min(todo.len()).max(1);
    let threads = if workers > 1 {
        1
    } else {
        std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(2)
    };
    let queue = Arc::new(Mutex::new(todo));
    let state = Arc::new(Mutex::new((0u64, skipped, None::<LabError>)));
    let t0 = Instant::now();
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    std::thread::scope(|s| {
        for _ in 0..workers {
            let (queue, state, tx) = (queue.clone(), state.clone(), tx.clone());
            let runs_dir = runs_dir.clone();
            s.spawn(move || loop {
                let next = {
                    let mut q = queue.lock().expect("queue");
                    if state.lock().expect("state").2.is_some() {
                        None
                    } else {
                        q.pop_front()
                    }
                };
                let Some(r) = next else { break };
                // Another driver sharing the folder (a second invocation, the Ray sweep)
                // may have finished it since the queue was made.
                if runs_dir.join(&r.name).join(DONE_FILE).exists() {
                    state.lock().expect("state").1 += 1;
                    continue;
                }
                let started = Instant::now();
                let res = run_one(cfg, &r, &runs_dir.join(&r.name), threads);
                let mut st = state.lock().expect("state");
                match res {
                    Ok(()) => {
                        st.0 += cost(&r);
                        st.1 += 1;
                        let frac = st.0 as f64 / total_cost.max(1) as f64;
                        let eta = t0.elapsed().as_secs_f64() * (1.0 - frac) / frac.max(1e-9);
                        let _ = tx.send(format!(
                            "[{}/{}] {} done in {:.0} s; ETA {}",
                            st.1,
                            runs.len(),
                            r.name,
                            started.elapsed().as_secs_f64(),
                            fmt_duration(eta)
                        ));
                    }
                    Err(e) => {
                        let _ = tx.send(format!("run {} failed: {e}", r.name));
                        st.2.get_or_insert(LabError::RunFailed {
                            name: r.name.clone(),
                            source: Box::new(e),
                        });
                    }
                }
            });
        }
        drop(tx);
        for line in rx {
            progress(&line);
        }
    });
    let err = state.lock().expect("state").2.take();
    match err {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// `1 h 02 min`, `12 min`, `40 s`.
pub fn fmt_duration(secs: f64) -> String {
    let s = secs.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{} h {:02} min", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{} min", (s + 30) / 60)
    } else {
        format!("{s} s")
    }
}

/// Folder of a run.
pub fn run_dir(root: &Path, r: &RunSpec) -> PathBuf {
    root.join("runs").join(&r.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_has_every_cell_of_the_paper() {
        let cfg = ReproduceConfig::default();
        let g = grid(&cfg);
        // (4 methods + 3 extra reward sets + attention + ASNP) x 2 scenarios x 3 seeds
        // + (4 methods + attention + ASNP) x 3 City seeds + 4 methods x 2 space worlds x 3.
        assert_eq!(g.len(), 9 * 2 * 3 + 6 * 3 + 4 * 2 * 3);
        assert!(g
            .iter()
            .any(|r| r.name == "omi-ppo-city3d-ASN-s2" && r.steps == 300_000));
        let names: std::collections::HashSet<_> = g.iter().map(|r| r.name.clone()).collect();
        assert_eq!(names.len(), g.len(), "folder names are unique");
        assert!(g.iter().any(|r| r.name == "re-ppo-b-ASN-s1"
            && r.zero_shot_city
            && r.snapshot_every == 50_000));
        assert!(g
            .iter()
            .any(|r| r.name == "re-ppo-a-SN-s3" && r.steps == 200_000));
        assert_eq!(
            cfg.study_points(ScenarioKind::B),
            vec![50_000, 100_000, 150_000, 200_000, 250_000, 300_000]
        );
        assert!(cost(&g[0]) >= cost(g.last().unwrap()));
    }

    /// The grid's free-altitude rows keep the envelope of their committed report when the
    /// default changes (issue 44), so `reppo reproduce` still makes that report.
    #[test]
    fn the_grids_space_runs_fly_the_envelope_they_were_committed_with() {
        let g = grid(&ReproduceConfig::default());
        let space: Vec<_> = g.iter().filter(|r| r.scenario.is_space()).collect();
        assert_eq!(space.len(), 4 * 2 * 3);
        for r in space {
            assert_eq!(
                r.sim.space(),
                &reppo_sim::config::SpaceConfig::open(),
                "{}",
                r.name
            );
        }
    }
}
