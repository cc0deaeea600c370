//! `init_from`: a new run that starts from another run's network (fine-tuning, a
//! curriculum in stages), with everything else fresh, resumable like any run, and a
//! clear refusal (nothing written) when the weights cannot be this run's.

use reppo_ppo::checkpoint;
use reppo_ppo::TrainConfig;
use reppo_run::{latest_checkpoint, Run, RunError, TrainEnd};
use reppo_sim::{ScenarioKind, SimConfig};
use std::path::Path;
use std::sync::atomic::Ordering;

fn small(seed: u64) -> TrainConfig {
    let mut cfg = TrainConfig {
        total_steps: 3 * 4 * 32,
        seed,
        threads: 1,
        checkpoint_every: 1,
        eval_episodes: 3,
        sim: SimConfig::for_scenario(ScenarioKind::B),
        ..TrainConfig::default()
    };
    cfg.ppo.num_envs = 4;
    cfg.ppo.num_steps = 32;
    cfg.ppo.seqs_per_minibatch = 4;
    cfg.ppo.update_epochs = 1;
    cfg
}

fn trained(cfg: TrainConfig, dir: &Path) {
    let mut run = Run::create(cfg, dir).unwrap();
    assert_eq!(run.train(|_| true).unwrap(), TrainEnd::Finished);
    run.finish().unwrap();
}

fn weights(file: &Path) -> Vec<f32> {
    checkpoint::load(file).unwrap().model.params().to_vec()
}

fn from(src: &Path, seed: u64) -> TrainConfig {
    TrainConfig {
        init_from: Some(src.display().to_string()),
        ..small(seed)
    }
}

#[test]
fn a_run_from_init_from_starts_with_the_source_weights_and_fresh_counters() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    trained(small(1), &src);
    let dst = tmp.path().join("dst");
    let run = Run::create(from(&src, 7), &dst).unwrap();
    assert_eq!(run.global_step(), 0, "the step count starts fresh");
    assert_eq!(
        run.learner().model().params(),
        &weights(&latest_checkpoint(&src))[..],
        "the network is the source's, not the seed's"
    );
    assert!(
        run.learner().adam().m.iter().all(|m| *m == 0.0),
        "the optimiser starts fresh"
    );
    let fresh = Run::create(small(7), &tmp.path().join("fresh")).unwrap();
    assert_ne!(
        fresh.learner().model().params(),
        run.learner().model().params()
    );
    // The config records where the weights came from; a checkpoint file works too.
    let text = std::fs::read_to_string(dst.join("config.toml")).unwrap();
    assert!(text.contains("init_from = "), "{text}");
    let by_file = TrainConfig {
        init_from: Some(latest_checkpoint(&src).display().to_string()),
        ..small(7)
    };
    let run = Run::create(by_file, &tmp.path().join("by-file")).unwrap();
    assert_eq!(
        run.learner().model().params(),
        &weights(&latest_checkpoint(&src))[..]
    );
}

#[test]
fn a_run_from_init_from_resumes_byte_identical_without_its_source() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    trained(small(1), &src);
    let whole = tmp.path().join("whole");
    trained(from(&src, 2), &whole);
    let parts = tmp.path().join("parts");
    let mut run = Run::create(from(&src, 2), &parts).unwrap();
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
    // The source is gone: a resumed run has the weights in its own checkpoint.
    std::fs::remove_dir_all(&src).unwrap();
    let mut run = Run::resume(&parts).unwrap();
    run.stop_handle().store(false, Ordering::SeqCst);
    assert_eq!(run.train(|_| true).unwrap(), TrainEnd::Finished);
    run.finish().unwrap();
    for f in [
        "config.toml",
        "episodes.csv",
        "eval.json",
        "checkpoints/latest.safetensors",
    ] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(parts.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn weights_that_cannot_be_this_run_s_are_refused_naming_init_from_and_nothing_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    trained(small(1), &src);
    let refused = |cfg: TrainConfig| -> String {
        let dst = tmp.path().join("dst");
        let e = Run::create(cfg, &dst).err().expect("refused");
        assert!(matches!(e, RunError::InitFrom { .. }), "{e}");
        assert!(!dst.exists(), "nothing written for {e}");
        e.to_string()
    };
    let missing = refused(from(&tmp.path().join("nowhere"), 2));
    assert!(
        missing.contains("init_from") && missing.contains("no such"),
        "{missing}"
    );
    std::fs::create_dir_all(tmp.path().join("empty")).unwrap();
    let empty = refused(from(&tmp.path().join("empty"), 2));
    assert!(empty.contains("no run checkpoint"), "{empty}");
    let mut rays = from(&src, 2);
    rays.sim.sensor.rays = 9;
    let e = refused(rays);
    assert!(e.contains("widths (rays 60") && e.contains("(36,"), "{e}");
    let mut method = from(&src, 2);
    method.method = reppo_ppo::Method::PPO;
    let e = refused(method);
    assert!(e.contains("method"), "{e}");
    let mut std = from(&src, 2);
    std.ppo.init_log_std = -0.5;
    let e = refused(std);
    assert!(e.contains("ppo.init_log_std"), "{e}");
}

#[test]
fn an_empty_init_from_is_refused_by_validation() {
    let cfg = TrainConfig {
        init_from: Some(" ".into()),
        ..small(1)
    };
    assert_eq!(cfg.validate().unwrap_err().field, "init_from");
}
