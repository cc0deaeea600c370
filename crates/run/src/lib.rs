//! The run lifecycle, one implementation for the CLI, the experiment grids and Python.
//!
//! A run folder holds:
//!
//! | file | what |
//! |---|---|
//! | `config.toml` | the fully resolved [`TrainConfig`]; written last when a run is created, so its presence means "this folder holds a run" |
//! | `metrics.csv` | one row per update ([`UpdateMetrics`], CleanRL's names) |
//! | `episodes.csv` | every finished training episode ([`EpisodeRecord`]) |
//! | `checkpoints/latest.safetensors` | weights, optimiser and learner state; written at step 0, every `checkpoint_every` updates, on a stop and at the end |
//! | `checkpoints/step_<N>.safetensors` | weights-only snapshots when `snapshot_every_steps > 0` |
//! | `eval.json`, `curves.png`, `report.md` | written by [`Run::finish`] |
//! | `tb/events.out.tfevents.0.reppo` | TensorBoard: every `metrics.csv` scalar at step = env steps, and the final evaluation (`tensorboard --logdir runs`) |
//! | `.reppo.lock` | the advisory lock held while a process works on the folder |
//!
//! [`Run::resume`] continues from `latest.safetensors`, dropping log rows written after
//! it, so an interrupted run (`kill -9` included) ends identical to an uninterrupted one.
//! Two processes can never work on one folder at once: the second gets
//! [`RunError::Locked`].
#![warn(missing_docs)]

mod error;
mod fork;
pub mod logs;
pub mod mixture_file;
pub mod models;
pub mod overrides;
pub mod recipe;
pub mod report;
pub mod tensorboard;
pub mod world;

pub use error::RunError;
pub use fork::{fixed_field_changed, FORKABLE};
pub use logs::{read_episodes, read_metrics};
pub use mixture_file::{parse_mixture, read_mixture, MixtureFileError};
pub use overrides::{option_of, TrainOptions, TRAIN_OPTIONS};
pub use recipe::{Recipe, BUILTIN_RECIPES};
pub use world::{
    resolve_world, resolve_world_kind, ConfigFileError, DEFAULT_SCENARIO, SCENE_CONFLICT,
};

use reppo_ppo::checkpoint::{self, Checkpoint};
use reppo_ppo::io::write_atomic;
use reppo_ppo::{
    evaluate, evaluate_pilot_mixed, EpisodeRecord, EvalReport, Learner, NetPilot, TrainConfig,
    UpdateMetrics,
};
use reppo_sim::{Outcome, SimConfig, WorldMix};
use std::collections::VecDeque;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The run's resolved config.
pub const CONFIG_FILE: &str = "config.toml";
/// One row per update.
pub const METRICS_FILE: &str = "metrics.csv";
/// One row per finished training episode.
pub const EPISODES_FILE: &str = "episodes.csv";
/// The checkpoints folder.
pub const CHECKPOINTS_DIR: &str = "checkpoints";
/// The resumable checkpoint, inside [`CHECKPOINTS_DIR`].
pub const LATEST_FILE: &str = "latest.safetensors";
/// The resumable checkpoint of the run in `dir` (`dir/checkpoints/latest.safetensors`):
/// the one place that spells the path, for every reader of run folders.
pub fn latest_checkpoint(dir: &Path) -> std::path::PathBuf {
    dir.join(CHECKPOINTS_DIR).join(LATEST_FILE)
}
/// The final evaluation.
pub const EVAL_FILE: &str = "eval.json";
/// The learning curves.
pub const CURVES_FILE: &str = "curves.png";
/// The summary.
pub const REPORT_FILE: &str = "report.md";
/// The advisory lock.
pub const LOCK_FILE: &str = ".reppo.lock";

/// TensorBoard tags of the reward terms' mean episode sums over each update's finished
/// episodes, in the order of [`reppo_sim::REWARD_TERMS`].
pub const REWARD_TERM_TAGS: [&str; 4] = [
    "rewards/avoidance",
    "rewards/step",
    "rewards/navigation",
    "rewards/progress",
];

/// Episodes the progress figures average over.
const RECENT: usize = 100;

/// Whether `name` is a temporary file that [`write_atomic`] makes for one of a run's
/// own files (`.<file>.<random>.tmp`, e.g. `.latest.safetensors.x7Yq2b.tmp`).
fn is_run_temp_file(name: &str) -> bool {
    let Some(inner) = name.strip_prefix('.').and_then(|n| n.strip_suffix(".tmp")) else {
        return false;
    };
    let Some((file, random)) = inner.rsplit_once('.') else {
        return false;
    };
    let snapshot = file
        .strip_prefix("step_")
        .and_then(|f| f.strip_suffix(".safetensors"))
        .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
    !random.is_empty()
        && random.bytes().all(|b| b.is_ascii_alphanumeric())
        && (snapshot
            || [
                CONFIG_FILE,
                METRICS_FILE,
                EPISODES_FILE,
                LATEST_FILE,
                EVAL_FILE,
                CURVES_FILE,
                REPORT_FILE,
                tensorboard::EVENT_FILE,
            ]
            .contains(&file))
}

/// Removes the temporary files a killed process left in the run folder `dir` (its own
/// files' temporaries only, in the folder, `checkpoints/` and `tb/`); called only while
/// holding the folder's lock, so no live writer's file is touched. Returns how many.
fn remove_stale_temp_files(dir: &Path) -> Result<usize, RunError> {
    let mut removed = 0;
    for sub in [
        dir.to_path_buf(),
        dir.join(CHECKPOINTS_DIR),
        dir.join(tensorboard::TB_DIR),
    ] {
        let Ok(entries) = std::fs::read_dir(&sub) else {
            continue;
        };
        for entry in entries.flatten() {
            let name = entry.file_name();
            let is_file = entry.file_type().is_ok_and(|t| t.is_file());
            if is_file && name.to_str().is_some_and(is_run_temp_file) {
                let path = entry.path();
                std::fs::remove_file(&path).map_err(RunError::io("cannot remove", &path))?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}

/// The folder name of a run: `<method>-<scenario>-<rewards>-s<seed>` (the CLI's default
/// under `runs/`, and every grid's under its `runs/`, with the grid's cell prefix).
pub fn run_name(cfg: &TrainConfig) -> String {
    format!(
        "{}-{}-{}-s{}",
        cfg.method,
        cfg.world_label(),
        cfg.sim.reward.set,
        cfg.seed
    )
}

/// The `metrics.csv` header of a run: the fixed columns, and for a mixture of worlds a
/// pair of columns per world ([`UpdateMetrics::csv_header_for`]).
pub fn metrics_header(cfg: &TrainConfig) -> String {
    UpdateMetrics::csv_header_for(&world_names(cfg), has_curriculum(cfg))
}

/// Whether a run's mixture has a curriculum (its weights are logged per world).
fn has_curriculum(cfg: &TrainConfig) -> bool {
    cfg.worlds.as_ref().is_some_and(|m| m.curriculum.is_some())
}

/// The names of a run's worlds (its mixture's, or none for one world).
fn world_names(cfg: &TrainConfig) -> Vec<String> {
    cfg.worlds
        .as_ref()
        .map(|m| m.entries.iter().map(|e| e.name.clone()).collect())
        .unwrap_or_default()
}

/// What a run will write, announced before it writes it (a config can ask for a lot).
#[derive(Clone, Debug, PartialEq)]
pub struct WritePlan {
    /// Bytes of `latest.safetensors` (rewritten in place).
    pub checkpoint_bytes: u64,
    /// Times it is written.
    pub checkpoint_writes: u64,
    /// Weights-only snapshots.
    pub snapshots: u64,
    /// Bytes of one snapshot.
    pub snapshot_bytes: u64,
    /// Bytes of `metrics.csv` (about).
    pub metrics_bytes: u64,
    /// Most bytes `episodes.csv` can reach (one-step episodes; usually far less).
    pub episodes_max_bytes: u64,
    /// Bytes of the TensorBoard event file (about: one event of the metrics per update).
    pub tensorboard_bytes: u64,
}

impl WritePlan {
    /// Most bytes the folder will hold.
    pub fn total_max_bytes(&self) -> u64 {
        self.checkpoint_bytes
            + self.snapshots * self.snapshot_bytes
            + self.metrics_bytes
            + self.episodes_max_bytes
            + self.tensorboard_bytes
            + 400_000 // eval.json, curves.png, report.md
    }
}

impl std::fmt::Display for WritePlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mb = |b: u64| b as f64 / 1e6;
        write!(
            f,
            "writes at most {:.1} MB: checkpoints/latest.safetensors {:.1} MB (rewritten {} times)",
            mb(self.total_max_bytes()),
            mb(self.checkpoint_bytes),
            self.checkpoint_writes
        )?;
        if self.snapshots > 0 {
            write!(
                f,
                ", {} snapshots of {:.1} MB",
                self.snapshots,
                mb(self.snapshot_bytes)
            )?;
        }
        write!(
            f,
            ", metrics.csv {:.2} MB, tb/ {:.2} MB, episodes.csv at most {:.1} MB",
            mb(self.metrics_bytes),
            mb(self.tensorboard_bytes),
            mb(self.episodes_max_bytes)
        )
    }
}

/// How [`Run::train`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrainEnd {
    /// Every update is done.
    Finished,
    /// Stopped early (the stop flag or the callback); a checkpoint was written first.
    Stopped,
}

/// What one update of a run reported.
#[derive(Clone, Debug)]
pub struct Progress {
    /// The `metrics.csv` row.
    pub metrics: UpdateMetrics,
    /// Updates of the whole run.
    pub total_updates: u64,
    /// Env steps of the whole run.
    pub planned_steps: u64,
    /// Success fraction over the last 100 training episodes.
    pub recent_success: f64,
    /// Mean return over the last 100 training episodes.
    pub recent_return: f64,
    /// The episodes that finished in this update.
    pub episodes: Vec<EpisodeRecord>,
}

/// A training run with its folder, locked for the run's life.
pub struct Run {
    dir: PathBuf,
    learner: Learner,
    metrics: File,
    episodes: File,
    events: tensorboard::EventWriter,
    recent: VecDeque<(bool, f64)>,
    stop: Arc<AtomicBool>,
    _lock: File,
}

/// Takes the folder's advisory lock (created if missing).
fn lock(dir: &Path) -> Result<File, RunError> {
    let path = dir.join(LOCK_FILE);
    let f = File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(RunError::io("cannot create", &path))?;
    match f.try_lock() {
        Ok(()) => Ok(f),
        Err(std::fs::TryLockError::WouldBlock) => Err(RunError::Locked {
            dir: dir.to_path_buf(),
        }),
        Err(std::fs::TryLockError::Error(e)) => Err(RunError::io("cannot lock", &path)(e)),
    }
}

/// The network `cfg.init_from` names (a run folder's latest checkpoint, or a checkpoint
/// file), checked to be the network `cfg` describes.
fn init_weights(cfg: &TrainConfig, path: &Path) -> Result<reppo_nn::ActorCritic<f32>, RunError> {
    let bad = |reason: String| RunError::InitFrom {
        path: path.to_path_buf(),
        reason,
    };
    let file = if path.is_dir() {
        latest_checkpoint(path)
    } else {
        path.to_path_buf()
    };
    if !file.exists() {
        return Err(bad(if path.is_dir() {
            format!(
                "the folder holds no run checkpoint ({} is missing)",
                file.display()
            )
        } else {
            "no such run folder or checkpoint file".into()
        }));
    }
    let model = checkpoint::load(&file)?.model;
    let (have, want) = (model.config(), cfg.net_config());
    if have != &want {
        let reason = if (have.ray_dim, have.state_dim, have.action_dim)
            != (want.ray_dim, want.state_dim, want.action_dim)
        {
            format!(
                "its widths (rays {}, state {}, actions {}) are not this world's ({}, {}, {})",
                have.ray_dim,
                have.state_dim,
                have.action_dim,
                want.ray_dim,
                want.state_dim,
                want.action_dim
            )
        } else if have.init_log_std != want.init_log_std {
            format!(
                "its ppo.init_log_std ({}) is not this run's ({}); give the same",
                have.init_log_std, want.init_log_std
            )
        } else {
            "its network (body, heads or critic) is not this run's method's; give the same method and [net]".into()
        };
        return Err(bad(reason));
    }
    Ok(model)
}

impl Run {
    /// Starts a new run in `dir` (created if missing). Refused if `dir` holds a run, or
    /// any file other than the lock (nothing of a user's is ever overwritten).
    pub fn create(cfg: TrainConfig, dir: &Path) -> Result<Run, RunError> {
        cfg.validate()
            .and_then(|()| match &cfg.worlds {
                Some(mix) => mix.check_feasible(),
                None => cfg.sim.check_feasible().map_err(|e| e.within("sim")),
            })
            .map_err(|source| RunError::Config {
                path: dir.join(CONFIG_FILE),
                source,
            })?;
        // Read before anything is written, so a bad `init_from` leaves no folder behind.
        let weights = cfg
            .init_from
            .as_deref()
            .map(|p| init_weights(&cfg, Path::new(p)))
            .transpose()?;
        std::fs::create_dir_all(dir).map_err(RunError::io("cannot create", dir))?;
        let lock = lock(dir)?;
        if dir.join(CONFIG_FILE).exists() {
            return Err(RunError::Exists {
                dir: dir.to_path_buf(),
            });
        }
        let mut found: Vec<String> = std::fs::read_dir(dir)
            .map_err(RunError::io("cannot read", dir))?
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n != LOCK_FILE)
            .collect();
        if !found.is_empty() {
            found.sort();
            found.truncate(5);
            return Err(RunError::NotEmpty {
                dir: dir.to_path_buf(),
                files: found,
            });
        }
        let header = metrics_header(&cfg);
        let learner = match weights {
            Some(model) => Learner::with_weights(cfg, model),
            None => Learner::new(cfg),
        }
        .map_err(|source| RunError::Learner {
            source,
            latest: None,
        })?;
        let ckdir = dir.join(CHECKPOINTS_DIR);
        std::fs::create_dir_all(&ckdir).map_err(RunError::io("cannot create", &ckdir))?;
        let metrics = logs::create_csv(&dir.join(METRICS_FILE), &header)?;
        let episodes = logs::create_csv(&dir.join(EPISODES_FILE), EpisodeRecord::CSV_HEADER)?;
        let events = tensorboard::EventWriter::open(dir, None)?;
        let run = Run {
            dir: dir.to_path_buf(),
            learner,
            metrics,
            episodes,
            events,
            recent: VecDeque::new(),
            stop: Arc::new(AtomicBool::new(false)),
            _lock: lock,
        };
        // A checkpoint at step 0, so that a run killed at any moment resumes, then the
        // config: its presence marks a complete run folder.
        run.save_checkpoint()?;
        write_atomic(&dir.join(CONFIG_FILE), run.config().to_toml().as_bytes())?;
        Ok(run)
    }

    /// Continues the run in `dir` from `checkpoints/latest.safetensors`. Rows of the
    /// logs written after that checkpoint are dropped, so the finished run is identical
    /// to one never interrupted. A missing or foreign checkpoint is an error (nothing is
    /// deleted).
    pub fn resume(dir: &Path) -> Result<Run, RunError> {
        Self::resume_with_threads(dir, None)
    }

    /// [`Run::resume`] on `threads` threads (default: the config's default; the thread
    /// count is not saved since it changes no result).
    pub fn resume_with_threads(dir: &Path, threads: Option<usize>) -> Result<Run, RunError> {
        if !dir.is_dir() {
            return Err(RunError::NotARun {
                dir: dir.to_path_buf(),
                missing: dir.to_path_buf(),
            });
        }
        let lock = lock(dir)?;
        let cfg_path = dir.join(CONFIG_FILE);
        if !cfg_path.exists() {
            return Err(RunError::NotARun {
                dir: dir.to_path_buf(),
                missing: cfg_path,
            });
        }
        let text =
            std::fs::read_to_string(&cfg_path).map_err(RunError::io("cannot read", &cfg_path))?;
        let mut cfg = TrainConfig::from_toml(&text).map_err(|source| RunError::Config {
            path: cfg_path.clone(),
            source,
        })?;
        if let Some(t) = threads {
            cfg.threads = t;
            cfg.validate().map_err(|source| RunError::Config {
                path: cfg_path.clone(),
                source,
            })?;
        }
        let ck_path = latest_checkpoint(dir);
        if !ck_path.exists() {
            return Err(RunError::NotARun {
                dir: dir.to_path_buf(),
                missing: ck_path,
            });
        }
        // A `kill -9` during an atomic write leaves its temporary file behind.
        remove_stale_temp_files(dir)?;
        let ck = checkpoint::load(&ck_path)?;
        let mismatch = |reason: &str| RunError::Mismatch {
            checkpoint: ck_path.clone(),
            config: cfg_path.clone(),
            reason: reason.into(),
        };
        if ck.config.to_toml() != cfg.to_toml() {
            return Err(mismatch("their configs differ"));
        }
        let Checkpoint {
            model,
            adam,
            learner: state,
            hidden,
            ..
        } = ck;
        let state =
            state.ok_or_else(|| mismatch("it has no learner state (a weights-only snapshot?)"))?;
        let adam = adam.ok_or_else(|| mismatch("it has no optimiser state"))?;
        let step = state.global_step;
        let header = metrics_header(&cfg);
        let learner = Learner::restore(cfg, model, adam, state, hidden).map_err(|source| {
            RunError::Learner {
                source,
                latest: Some(ck_path.clone()),
            }
        })?;
        let kept = logs::truncate_episodes(&dir.join(EPISODES_FILE), step)?;
        logs::truncate_csv(&dir.join(METRICS_FILE), &header, step)?;
        let mut recent = VecDeque::new();
        for line in kept.iter().rev().take(RECENT).rev() {
            if let Some(e) = EpisodeRecord::parse_csv(line) {
                recent.push_back((e.outcome == Outcome::Success, e.ret));
            }
        }
        Ok(Run {
            metrics: logs::append_csv(&dir.join(METRICS_FILE))?,
            episodes: logs::append_csv(&dir.join(EPISODES_FILE))?,
            events: tensorboard::EventWriter::open(dir, Some(step))?,
            dir: dir.to_path_buf(),
            learner,
            recent,
            stop: Arc::new(AtomicBool::new(false)),
            _lock: lock,
        })
    }

    /// Resumes the run in `dir` if it holds one with exactly `cfg`, else creates it
    /// (what a grid runner does for each of its runs).
    pub fn open(cfg: TrainConfig, dir: &Path) -> Result<Run, RunError> {
        if dir.join(CONFIG_FILE).exists() {
            let run = Run::resume_with_threads(dir, Some(cfg.threads))?;
            if run.config().to_toml() != cfg.to_toml() {
                return Err(RunError::Mismatch {
                    checkpoint: latest_checkpoint(dir),
                    config: dir.join(CONFIG_FILE),
                    reason: "the folder holds a run of another config".into(),
                });
            }
            Ok(run)
        } else {
            Run::create(cfg, dir)
        }
    }

    /// The run folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
    /// The configuration.
    pub fn config(&self) -> &TrainConfig {
        self.learner.config()
    }
    /// The learner.
    pub fn learner(&self) -> &Learner {
        &self.learner
    }
    /// Env steps so far.
    pub fn global_step(&self) -> u64 {
        self.learner.global_step()
    }
    /// Whether every update is done.
    pub fn finished(&self) -> bool {
        self.learner.finished()
    }

    /// Whether the run is complete: every update done and [`Run::finish`] through
    /// (`report.md`, its last file, written). A complete run has nothing left to do, and
    /// front ends leave its folder byte for byte as it is.
    pub fn complete(&self) -> bool {
        self.finished() && self.dir.join(REPORT_FILE).is_file()
    }
    /// A flag that, once set (from a signal handler or another thread), makes
    /// [`Run::train`] checkpoint and return [`TrainEnd::Stopped`] after the current update.
    pub fn stop_handle(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.stop)
    }

    /// Uses `flag` as the stop flag (e.g. one a signal handler sets).
    pub fn with_stop_flag(mut self, flag: Arc<AtomicBool>) -> Self {
        self.stop = flag;
        self
    }

    /// What this run will write.
    pub fn write_plan(&self) -> WritePlan {
        let cfg = self.config();
        let latest = self.latest_path();
        let checkpoint_bytes = std::fs::metadata(&latest).map_or(0, |m| m.len());
        let params = self.learner.model().num_params() as u64;
        let snapshots = match cfg.snapshot_every_steps {
            0 => 0,
            every => cfg.planned_steps() / every,
        };
        let updates = cfg.total_updates();
        WritePlan {
            checkpoint_bytes,
            checkpoint_writes: updates / cfg.checkpoint_every as u64 + 2,
            snapshots,
            snapshot_bytes: 4 * params + 8192,
            metrics_bytes: updates * 320,
            episodes_max_bytes: cfg.planned_steps() * 64,
            // An event of ~16 tagged floats is ~600 bytes with its framing; plus the
            // version event and the evaluation summary.
            tensorboard_bytes: updates * 700 + 4096,
        }
    }

    fn latest_path(&self) -> PathBuf {
        latest_checkpoint(&self.dir)
    }

    /// Writes `checkpoints/latest.safetensors` now.
    pub fn save_checkpoint(&self) -> Result<(), RunError> {
        let l = &self.learner;
        let state = l.state();
        checkpoint::save(
            &self.latest_path(),
            l.config(),
            l.model(),
            Some(l.adam()),
            Some((&state, l.hidden())),
        )?;
        Ok(())
    }

    /// One update: the learner's, then its rows in the logs, the checkpoint when due
    /// and the snapshots whose step it crossed.
    pub fn step(&mut self) -> Result<Progress, RunError> {
        let start_step = self.learner.global_step();
        let update = self.learner.update().map_err(|source| RunError::Learner {
            source,
            latest: Some(self.latest_path()),
        })?;
        let metrics_path = self.dir.join(METRICS_FILE);
        let episodes_path = self.dir.join(EPISODES_FILE);
        for e in &update.episodes {
            writeln!(self.episodes, "{}", e.csv_row())
                .map_err(RunError::io("cannot write", &episodes_path))?;
            self.recent
                .push_back((e.outcome == Outcome::Success, e.ret));
            if self.recent.len() > RECENT {
                self.recent.pop_front();
            }
        }
        writeln!(self.metrics, "{}", update.metrics.csv_row())
            .map_err(RunError::io("cannot write", &metrics_path))?;
        self.metrics
            .flush()
            .map_err(RunError::io("cannot write", &metrics_path))?;
        self.episodes
            .flush()
            .map_err(RunError::io("cannot write", &episodes_path))?;
        let cols = update.metrics.columns();
        let world_tags = match world_names(self.learner.config()) {
            w if w.len() > 1 => {
                UpdateMetrics::world_column_names(&w, has_curriculum(self.learner.config()))
            }
            _ => Vec::new(),
        };
        let mut scalars: Vec<(&str, f64)> = cols
            .iter()
            .filter(|(n, _)| *n != "global_step")
            .map(|(n, v)| (*n, v.as_f64()))
            .chain(
                world_tags
                    .iter()
                    .map(String::as_str)
                    .zip(update.metrics.world_columns().iter().map(|v| v.as_f64())),
            )
            .collect();
        // Each reward term's mean sum over the episodes this update finished (none when
        // no episode finished), beside the metrics.csv scalars.
        if !update.episodes.is_empty() {
            let n = update.episodes.len() as f64;
            for (k, name) in REWARD_TERM_TAGS.iter().enumerate() {
                let sum: f64 = update.episodes.iter().map(|e| e.components[k]).sum();
                scalars.push((name, sum / n));
            }
        }
        self.events.scalars(update.metrics.global_step, &scalars)?;
        let cfg = self.learner.config().clone();
        let done = self.learner.updates_done();
        if done.is_multiple_of(cfg.checkpoint_every as u64) || self.learner.finished() {
            self.save_checkpoint()?;
        }
        // A snapshot for every multiple of `snapshot_every_steps` this update crossed,
        // named by that multiple (the model is the first one at or past it).
        let every = cfg.snapshot_every_steps;
        let now = self.learner.global_step();
        if let (Some(first), Some(last)) = (start_step.checked_div(every), now.checked_div(every)) {
            for k in first + 1..=last {
                let path = self.snapshot_path(k * every);
                checkpoint::save(&path, &cfg, self.learner.model(), None, None)?;
            }
        }
        let k = self.recent.len().max(1) as f64;
        Ok(Progress {
            recent_success: self.recent.iter().filter(|r| r.0).count() as f64 / k,
            recent_return: self.recent.iter().map(|r| r.1).sum::<f64>() / k,
            total_updates: cfg.total_updates(),
            planned_steps: cfg.planned_steps(),
            metrics: update.metrics,
            episodes: update.episodes,
        })
    }

    /// The path of the snapshot taken at `step`.
    pub fn snapshot_path(&self, step: u64) -> PathBuf {
        self.dir
            .join(CHECKPOINTS_DIR)
            .join(format!("step_{step:09}.safetensors"))
    }

    /// Trains until every update is done, calling `on_update` after each; stops early,
    /// with a checkpoint, when `on_update` returns `false` or the stop flag is set.
    pub fn train(
        &mut self,
        mut on_update: impl FnMut(&Progress) -> bool,
    ) -> Result<TrainEnd, RunError> {
        while !self.finished() {
            if self.stop.load(Ordering::SeqCst) {
                self.save_checkpoint()?;
                return Ok(TrainEnd::Stopped);
            }
            let p = self.step()?;
            if !on_update(&p) && !self.finished() {
                self.save_checkpoint()?;
                return Ok(TrainEnd::Stopped);
            }
        }
        Ok(TrainEnd::Finished)
    }

    /// Flies `episodes` held-out episodes of `sim` with the run's network.
    pub fn evaluate(
        &self,
        sim: &SimConfig,
        episodes: usize,
        seed: u64,
        stochastic: bool,
    ) -> EvalReport {
        let cfg = self.config();
        evaluate(
            self.learner.model(),
            cfg.method.name(),
            cfg.net_spec().obs_mode,
            sim,
            episodes,
            seed,
            stochastic,
        )
    }

    /// The final model's mean action over `episodes` held-out episodes of the mixture
    /// `mix` (each world's share reported in `worlds`).
    pub fn evaluate_mixed(&self, mix: &WorldMix, episodes: usize, seed: u64) -> EvalReport {
        let cfg = self.config();
        let mut pilot = NetPilot::mean(
            self.learner.model(),
            cfg.method.name(),
            cfg.net_spec().obs_mode,
        );
        evaluate_pilot_mixed(&mut pilot, mix, episodes, seed, false)
    }

    /// The end of a finished run: `curves.png`, the evaluation `eval.json` (when
    /// `eval_episodes > 0`) and `report.md`. Returns the evaluation.
    /// A [complete](Run::complete) run is left byte for byte alone: its `eval.json` is
    /// read back, nothing is written (regression: resuming a finished run rewrote its
    /// TensorBoard events).
    pub fn finish(&mut self) -> Result<Option<EvalReport>, RunError> {
        let cfg = self.config().clone();
        let cfg = &cfg;
        if self.complete() {
            if cfg.eval_episodes == 0 {
                return Ok(None);
            }
            let path = self.dir.join(EVAL_FILE);
            let text =
                std::fs::read_to_string(&path).map_err(RunError::io("cannot read", &path))?;
            let report = serde_json::from_str(&text).map_err(|e| RunError::BadLog {
                path: path.clone(),
                reason: format!("not an evaluation report: {e}"),
            })?;
            return Ok(Some(report));
        }
        report::plot_run_curves(&self.dir, cfg)?;
        let eval = (cfg.eval_episodes > 0).then(|| match &cfg.worlds {
            Some(mix) => self.evaluate_mixed(mix, cfg.eval_episodes, cfg.eval_seed),
            None => self.evaluate(&cfg.sim, cfg.eval_episodes, cfg.eval_seed, false),
        });
        if let Some(r) = &eval {
            write_json(&self.dir.join(EVAL_FILE), r)?;
            self.events.scalars(
                self.learner.global_step(),
                &[
                    ("eval/success_rate", r.success_rate),
                    ("eval/timeout_rate", r.timeout_rate),
                    ("eval/collision_rate", r.collision_rate),
                    ("eval/spl", r.spl),
                    ("eval/mean_return", r.mean_return),
                    ("eval/mean_length", r.mean_length),
                ],
            )?;
        }
        write_atomic(
            &self.dir.join(REPORT_FILE),
            report::report_text(cfg, eval.as_ref()).as_bytes(),
        )?;
        Ok(eval)
    }
}

/// Writes `value` as pretty JSON, atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), RunError> {
    let bytes = serde_json::to_vec_pretty(value).expect("results serialise");
    write_atomic(path, &bytes)?;
    Ok(())
}

/// Checks that writing a result to `path` replaces nothing a run needs: not a checkpoint,
/// not a run's config or logs, not a folder.
pub fn check_output_path(path: &Path) -> Result<(), RunError> {
    let protected = |reason: &str| RunError::Protected {
        path: path.to_path_buf(),
        reason: reason.into(),
    };
    if path.is_dir() {
        return Err(protected("it is a folder"));
    }
    if path.extension().is_some_and(|e| e == "safetensors") {
        return Err(protected("it would replace a checkpoint (.safetensors)"));
    }
    if let (Some(name), Some(dir)) = (path.file_name(), path.parent()) {
        let is_run = dir.join(CONFIG_FILE).exists();
        let name = name.to_string_lossy();
        if is_run && [CONFIG_FILE, METRICS_FILE, EPISODES_FILE, LOCK_FILE].contains(&name.as_ref())
        {
            return Err(protected("it is a file of the run in that folder"));
        }
    }
    if let Some(parent) = path.parent() {
        if !parent.as_os_str().is_empty() && !parent.is_dir() {
            return Err(RunError::Io {
                what: "cannot write into",
                path: parent.to_path_buf(),
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such folder"),
            });
        }
    }
    Ok(())
}
