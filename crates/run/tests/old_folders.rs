//! Run folders written by an older binary still load, evaluate and resume.
//!
//! `fixtures/runs-0ac7876/{ppo,re-ppo}` are two finished tiny runs (5 rays, one 16- or
//! 8-wide layer, 3 updates of 4 x 32 steps, 4 evaluation episodes) written by the binary
//! of commit 0ac7876 (`reppo train --config F --threads 1`, the folder's own
//! `config.toml` as F), before the progressive reward term got its `episodes.csv` column
//! and before the learner's state could carry novelty counts or progress sums. Only the
//! files a reader needs are kept (no `tb/`, pictures or lock).

use reppo_ppo::checkpoint;
use reppo_ppo::EvalReport;
use reppo_run::{Run, TrainEnd};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/runs-0ac7876")
        .join(name)
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), dst).unwrap();
        }
    }
}

#[test]
fn a_0ac7876_run_folder_loads_and_its_evaluation_repeats_exactly() {
    for name in ["ppo", "re-ppo"] {
        let dir = fixture(name);
        let ck = checkpoint::load(&reppo_run::latest_checkpoint(&dir)).unwrap();
        assert_eq!(ck.method.name(), name);
        let cfg = &ck.config;
        let again = reppo_ppo::evaluate(
            &ck.model,
            ck.method.name(),
            cfg.net_spec().obs_mode,
            &cfg.sim,
            cfg.eval_episodes,
            cfg.eval_seed,
            false,
        );
        let then: EvalReport =
            serde_json::from_slice(&std::fs::read(dir.join("eval.json")).unwrap()).unwrap();
        assert_eq!(
            serde_json::to_value(&again).unwrap(),
            serde_json::to_value(&then).unwrap(),
            "{name}: the same episodes, step for step"
        );
        let rows = reppo_run::read_episodes(&dir).unwrap();
        assert!(!rows.is_empty() && rows.iter().all(|e| e.components[3] == 0.0));
        let (columns, metrics) = reppo_run::read_metrics(&dir).unwrap();
        assert_eq!(metrics.len(), 3, "{name}: three updates ({columns:?})");
    }
}

#[test]
fn a_finished_0ac7876_run_resumes_as_finished_and_gets_the_progress_column() {
    for name in ["ppo", "re-ppo"] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join(name);
        copy_dir(&fixture(name), &dir);
        let before = reppo_run::read_episodes(&dir).unwrap();
        let mut run = Run::resume(&dir).unwrap();
        assert_eq!(run.train(|_| true).unwrap(), TrainEnd::Finished);
        drop(run);
        let text = std::fs::read_to_string(dir.join("episodes.csv")).unwrap();
        assert!(
            text.starts_with(reppo_ppo::EpisodeRecord::CSV_HEADER),
            "{name}"
        );
        assert_eq!(reppo_run::read_episodes(&dir).unwrap(), before, "{name}");
        let ck = std::fs::read(dir.join("checkpoints/latest.safetensors")).unwrap();
        let old = std::fs::read(fixture(name).join("checkpoints/latest.safetensors")).unwrap();
        assert_eq!(ck, old, "{name}: a finished run's checkpoint is left alone");
    }
}
