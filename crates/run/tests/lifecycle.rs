//! The run lifecycle: create, interrupt, resume, lock, refuse to overwrite.

use reppo_ppo::TrainConfig;
use reppo_run::{Run, RunError, TrainEnd};
use reppo_sim::{ScenarioKind, SimConfig};
use std::path::Path;
use std::sync::atomic::Ordering;

fn small() -> TrainConfig {
    let mut cfg = TrainConfig {
        total_steps: 4 * 4 * 32,
        seed: 3,
        threads: 1,
        checkpoint_every: 1,
        eval_episodes: 4,
        sim: SimConfig::for_scenario(ScenarioKind::B),
        ..TrainConfig::default()
    };
    cfg.ppo.num_envs = 4;
    cfg.ppo.num_steps = 32;
    cfg.ppo.seqs_per_minibatch = 4;
    cfg.ppo.update_epochs = 1;
    cfg
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for name in [
        "config.toml",
        "episodes.csv",
        "eval.json",
        "checkpoints/latest.safetensors",
    ] {
        out.push((name.to_string(), std::fs::read(dir.join(name)).unwrap()));
    }
    out
}

fn complete(dir: &Path, cfg: TrainConfig) {
    let mut run = Run::create(cfg, dir).unwrap();
    assert_eq!(run.train(|_| true).unwrap(), TrainEnd::Finished);
    run.finish().unwrap();
}

/// A run of `cfg` in `dir` stopped after `updates` updates (as a callback returning
/// false: Python, signals), its process gone.
fn stopped_after(cfg: TrainConfig, dir: &Path, updates: usize) {
    let mut run = Run::create(cfg, dir).unwrap();
    let mut seen = 0;
    assert_eq!(
        run.train(|_| {
            seen += 1;
            seen < updates
        })
        .unwrap(),
        TrainEnd::Stopped
    );
}

/// Resumes the run in `dir` and trains it to the end.
fn resume_to_the_end(dir: &Path) {
    let mut run = Run::resume(dir).unwrap();
    run.stop_handle().store(false, Ordering::SeqCst);
    assert_eq!(run.train(|_| true).unwrap(), TrainEnd::Finished);
    run.finish().unwrap();
}

#[test]
fn a_stopped_and_resumed_run_ends_byte_identical() {
    let a = tempfile::tempdir().unwrap();
    complete(a.path(), small());
    let b = tempfile::tempdir().unwrap();
    let mut run = Run::create(small(), b.path()).unwrap();
    // Stop after the second update, as a callback returning false (Python, signals).
    let mut seen = 0;
    assert_eq!(
        run.train(|_| {
            seen += 1;
            seen < 2
        })
        .unwrap(),
        TrainEnd::Stopped
    );
    drop(run);
    let mut run = Run::resume(b.path()).unwrap();
    assert_eq!(run.global_step(), 2 * 4 * 32);
    run.stop_handle().store(false, Ordering::SeqCst);
    assert_eq!(run.train(|_| true).unwrap(), TrainEnd::Finished);
    run.finish().unwrap();
    assert_eq!(files(a.path()), files(b.path()));
}

/// The progressive term reaches `episodes.csv` (its own column, the sums adding up to
/// the return) and the checkpoint (in-flight sums, so a stopped and resumed ASNP run ends
/// byte-identical); a run folder written before the column (its `episodes.csv` without
/// `progress`, its checkpoint without progress sums) still resumes, its file rewritten
/// with the column.
#[test]
fn reward_terms_reach_episodes_csv_and_an_old_folder_without_progress_resumes() {
    let asnp = || {
        let mut cfg = small();
        cfg.sim.reward.set = reppo_sim::RewardSet::parse("ASNP").unwrap();
        cfg
    };
    let a = tempfile::tempdir().unwrap();
    complete(a.path(), asnp());
    let rows = reppo_run::read_episodes(a.path()).unwrap();
    assert!(
        rows.iter().any(|e| e.components[3] != 0.0),
        "ASNP pays progress"
    );
    let events =
        std::fs::read(a.path().join("tb").join(reppo_run::tensorboard::EVENT_FILE)).unwrap();
    for tag in reppo_run::REWARD_TERM_TAGS {
        let found = events.windows(tag.len()).any(|w| w == tag.as_bytes());
        assert!(found, "TensorBoard has {tag}");
    }
    for e in &rows {
        let sum: f64 = e.components.iter().sum();
        assert!(
            (sum - e.ret).abs() < 1e-3,
            "terms {:?} vs return {}",
            e.components,
            e.ret
        );
    }
    let b = tempfile::tempdir().unwrap();
    stopped_after(asnp(), b.path(), 2);
    resume_to_the_end(b.path());
    assert_eq!(files(a.path()), files(b.path()));

    // An old folder: a paper-reward run stopped after two updates, its episodes.csv
    // rewritten as 0.6 wrote it (no progress column).
    let full = tempfile::tempdir().unwrap();
    complete(full.path(), small());
    let old = tempfile::tempdir().unwrap();
    stopped_after(small(), old.path(), 2);
    let csv = old.path().join("episodes.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let stripped: String = text
        .lines()
        .map(|l| format!("{}\n", l.rsplit_once(',').unwrap().0))
        .collect();
    assert!(stripped.starts_with(reppo_ppo::EpisodeRecord::CSV_HEADER_WITHOUT_PROGRESS));
    std::fs::write(&csv, stripped).unwrap();
    assert_eq!(
        reppo_run::read_episodes(old.path()).unwrap(),
        reppo_run::read_episodes(full.path())
            .unwrap()
            .into_iter()
            .filter(|e| e.global_step <= 2 * 4 * 32)
            .collect::<Vec<_>>(),
        "an old file reads with progress 0"
    );
    resume_to_the_end(old.path());
    assert_eq!(files(full.path()), files(old.path()));
    // A run without `P` writes no progress sums into its checkpoint (its bytes are what
    // they were before the term was logged); an ASNP run does.
    let has_sums = |dir: &Path| {
        let ck = std::fs::read(dir.join("checkpoints/latest.safetensors")).unwrap();
        let text = String::from_utf8_lossy(&ck).replace("\\\"", "\"");
        text.contains("\"progress\":[")
    };
    assert!(!has_sums(full.path()));
    let mid = tempfile::tempdir().unwrap();
    stopped_after(asnp(), mid.path(), 3);
    assert!(
        has_sums(mid.path()),
        "in-flight progress sums are checkpointed"
    );
}

/// A critic with its own copy of the recurrent body (its GRU state carried after the
/// actor's through rollouts, checkpoints and resume) trains, stops and resumes to the
/// same bytes, and its `config.toml` says so.
#[test]
fn a_separate_critic_run_resumes_byte_identical() {
    let sep = || {
        let mut cfg = small();
        let mut net = cfg.net_spec();
        net.separate_critic = true;
        cfg.net = Some(net);
        cfg
    };
    let a = tempfile::tempdir().unwrap();
    complete(a.path(), sep());
    let toml = std::fs::read_to_string(a.path().join("config.toml")).unwrap();
    assert!(toml.contains("separate_critic = true"), "{toml}");
    let b = tempfile::tempdir().unwrap();
    stopped_after(sep(), b.path(), 2);
    resume_to_the_end(b.path());
    assert_eq!(files(a.path()), files(b.path()));
    // And it is not the shared-body run.
    let c = tempfile::tempdir().unwrap();
    complete(c.path(), small());
    assert_ne!(files(a.path())[3], files(c.path())[3]);
}

/// The episodic novelty bonus (issue 21.2): its counts travel in the checkpoint, so a
/// run stopped mid-episode resumes to the same bytes; it changes what is learned but not
/// the env's rewards, so the first rollout's episodes (the same actions before any
/// update) have the same returns with and without it.
#[test]
fn a_novelty_bonus_run_resumes_byte_identical_and_leaves_the_envs_returns_alone() {
    let nov = || {
        let mut cfg = small();
        cfg.ppo.novelty_coef = 0.05;
        cfg
    };
    let a = tempfile::tempdir().unwrap();
    complete(a.path(), nov());
    let toml = std::fs::read_to_string(a.path().join("config.toml")).unwrap();
    assert!(toml.contains("novelty_coef = 0.05"), "{toml}");
    assert!(
        !toml.contains("novelty_cell"),
        "the default cell is not written: {toml}"
    );
    let b = tempfile::tempdir().unwrap();
    stopped_after(nov(), b.path(), 2);
    resume_to_the_end(b.path());
    assert_eq!(files(a.path()), files(b.path()));
    let c = tempfile::tempdir().unwrap();
    complete(c.path(), small());
    assert!(!std::fs::read_to_string(c.path().join("config.toml"))
        .unwrap()
        .contains("novelty"));
    assert_ne!(
        files(a.path())[3],
        files(c.path())[3],
        "it changes learning"
    );
    let first_rollout = |dir: &Path| -> Vec<(u64, String)> {
        reppo_run::read_episodes(dir)
            .unwrap()
            .into_iter()
            .filter(|e| e.global_step <= 4 * 32)
            .map(|e| (e.global_step, format!("{:?} {}", e.outcome, e.ret)))
            .collect()
    };
    let (with, without) = (first_rollout(a.path()), first_rollout(c.path()));
    assert!(!with.is_empty());
    assert_eq!(with, without);
}

/// A schedule that takes the novelty bonus to 0 keeps counting (the counts still travel
/// in the checkpoint), so a run stopped after the bonus's coefficient moved resumes to
/// the same bytes, and `config.toml` records the schedule.
#[test]
fn a_novelty_schedule_run_resumes_byte_identical() {
    let sched = || {
        let mut cfg = small();
        cfg.ppo.novelty_coef = 0.05;
        cfg.ppo.novelty_coef_final = Some(0.0);
        cfg
    };
    let a = tempfile::tempdir().unwrap();
    complete(a.path(), sched());
    let toml = std::fs::read_to_string(a.path().join("config.toml")).unwrap();
    assert!(toml.contains("novelty_coef_final = 0.0"), "{toml}");
    let b = tempfile::tempdir().unwrap();
    stopped_after(sched(), b.path(), 2);
    resume_to_the_end(b.path());
    assert_eq!(files(a.path()), files(b.path()));
}

/// The novelty bonus over 3D cells (issue 44, `ppo.novelty_cell_height`): the banded
/// counts travel in the checkpoint in their own format, so a free-altitude run stopped
/// mid-episode resumes to the same bytes; `config.toml` names the bands, and counting
/// bands is not counting columns.
#[test]
fn a_banded_novelty_run_resumes_byte_identical_and_differs_from_columns() {
    let b3d = |height: f64| {
        let mut cfg = small();
        cfg.sim = SimConfig::for_scenario(ScenarioKind::B3d);
        cfg.ppo.novelty_coef = 0.05;
        cfg.ppo.novelty_cell_height = height;
        cfg
    };
    let a = tempfile::tempdir().unwrap();
    complete(a.path(), b3d(1.0));
    let toml = std::fs::read_to_string(a.path().join("config.toml")).unwrap();
    assert!(toml.contains("novelty_cell_height = 1.0"), "{toml}");
    let b = tempfile::tempdir().unwrap();
    stopped_after(b3d(1.0), b.path(), 2);
    let ck = std::fs::read(b.path().join("checkpoints/latest.safetensors")).unwrap();
    let text = String::from_utf8_lossy(&ck).replace("\\\"", "\"");
    assert!(
        text.contains("\"novelty3\":[["),
        "banded counts are checkpointed"
    );
    assert!(
        !text.contains("\"novelty\":[["),
        "and only in their own format"
    );
    resume_to_the_end(b.path());
    assert_eq!(files(a.path()), files(b.path()));
    let c = tempfile::tempdir().unwrap();
    complete(c.path(), b3d(0.0));
    assert!(!std::fs::read_to_string(c.path().join("config.toml"))
        .unwrap()
        .contains("novelty_cell_height"));
    assert_ne!(
        files(a.path())[3],
        files(c.path())[3],
        "bands are not columns"
    );
}

#[test]
fn two_runs_with_one_seed_write_identical_checkpoints() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    complete(a.path(), small());
    complete(b.path(), small());
    assert_eq!(files(a.path()), files(b.path()));
}

/// Issue 9, item 4: two runs into one folder raced and mixed their files.
#[test]
fn regression_a_second_process_on_one_folder_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let run = Run::create(small(), d.path()).unwrap();
    assert!(matches!(
        Run::resume(d.path()),
        Err(RunError::Locked { .. })
    ));
    assert!(matches!(
        Run::create(small(), d.path()),
        Err(RunError::Locked { .. })
    ));
    drop(run);
    assert!(matches!(
        Run::create(small(), d.path()),
        Err(RunError::Exists { .. })
    ));
    assert!(Run::resume(d.path()).is_ok());
}

/// Issue 9, item 5: a folder with a user's own files was overwritten by a new run.
#[test]
fn regression_a_folder_with_other_files_is_not_overwritten() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("metrics.csv"), b"mine").unwrap();
    let err = Run::create(small(), d.path()).err().unwrap();
    assert!(matches!(err, RunError::NotEmpty { .. }), "{err}");
    assert!(err.to_string().contains("metrics.csv"), "{err}");
    assert_eq!(
        std::fs::read(d.path().join("metrics.csv")).unwrap(),
        b"mine"
    );
}

/// Issue 9, item 5: resuming without a checkpoint deleted the run and retrained.
#[test]
fn regression_resume_without_a_checkpoint_is_an_error_that_deletes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let mut run = Run::create(small(), d.path()).unwrap();
    run.step().unwrap();
    drop(run);
    let ck = d.path().join("checkpoints/latest.safetensors");
    std::fs::remove_file(&ck).unwrap();
    let before = std::fs::read(d.path().join("metrics.csv")).unwrap();
    let err = Run::resume(d.path()).err().unwrap();
    assert!(err.to_string().contains("latest.safetensors"), "{err}");
    assert_eq!(std::fs::read(d.path().join("metrics.csv")).unwrap(), before);
    assert!(d.path().join("config.toml").exists());
}

#[test]
fn the_write_plan_bounds_what_the_run_writes() {
    let d = tempfile::tempdir().unwrap();
    let mut cfg = small();
    cfg.snapshot_every_steps = 128;
    let mut run = Run::create(cfg, d.path()).unwrap();
    let plan = run.write_plan();
    assert_eq!(plan.snapshots, 4);
    run.train(|_| true).unwrap();
    run.finish().unwrap();
    let mut total = 0;
    for e in walk(d.path()) {
        total += std::fs::metadata(e).unwrap().len();
    }
    assert!(total <= plan.total_max_bytes(), "{total} > {plan}");
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// A run of `cfg()` (an observation with episode state: `section` in its config, the
/// network's state part `state_dim` wide) resumes byte-identical when stopped mid-episode,
/// and is not the plain run.
fn assert_observation_run_resumes(cfg: impl Fn() -> TrainConfig, section: &str, state_dim: usize) {
    assert_eq!(cfg().net_config().state_dim, state_dim);
    let a = tempfile::tempdir().unwrap();
    complete(a.path(), cfg());
    let toml = std::fs::read_to_string(a.path().join("config.toml")).unwrap();
    assert!(toml.contains(section), "{toml}");
    let b = tempfile::tempdir().unwrap();
    stopped_after(cfg(), b.path(), 2);
    resume_to_the_end(b.path());
    assert_eq!(files(a.path()), files(b.path()));
    // The extra numbers change what the network sees, so the run is not the plain one.
    let c = tempfile::tempdir().unwrap();
    complete(c.path(), small());
    assert_ne!(files(a.path())[3], files(c.path())[3]);
}

/// The map observation (`[map]`, issue 42): its maps travel in the checkpoint with the
/// in-flight episodes, so a run stopped mid-episode resumes to the same bytes; the
/// network reads the window with the state, and the run's config keeps the section.
#[test]
fn a_map_observation_run_resumes_byte_identical() {
    let mapped = || {
        let mut cfg = small();
        cfg.sim.map = Some(reppo_sim::map::MapObsConfig::default());
        cfg
    };
    assert_observation_run_resumes(mapped, "[sim.map]", 4 + 324);
}

/// The guide observation (`[guide]`, issue 42): its maps travel in the checkpoint with
/// the in-flight episodes, so a run stopped mid-episode resumes to the same bytes; the
/// network reads the waypoint with the state.
#[test]
fn a_guide_run_resumes_byte_identical() {
    let guided = || {
        let mut cfg = small();
        cfg.sim.guide = Some(reppo_sim::explore::GuideConfig::default());
        cfg
    };
    assert_observation_run_resumes(guided, "[sim.guide]", 4 + 5);
}
