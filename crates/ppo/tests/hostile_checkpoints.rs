//! Issue 9, item 1: a shared checkpoint could kill the process. Checkpoint metadata is
//! untrusted input: every case below must be a clean error naming the file, and loading
//! must never allocate much (a counting allocator watches the peak).

use reppo_nn::{ActorCritic, Adam};
use reppo_ppo::checkpoint::{self, CheckpointError};
use reppo_ppo::{Learner, LearnerState, TrainConfig};
use serde_json::Value;
use std::path::Path;

mod common;
use common::peak_of;

/// A small valid training checkpoint (4 envs) as bytes.
fn valid() -> (TrainConfig, Vec<u8>) {
    let mut cfg = TrainConfig::default();
    cfg.ppo.num_envs = 4;
    let learner = Learner::new(cfg.clone()).unwrap();
    let state = learner.state();
    let bytes = checkpoint::to_bytes(
        &cfg,
        learner.model(),
        Some(learner.adam()),
        Some((&state, learner.hidden())),
    );
    (cfg, bytes)
}

/// `bytes` with metadata `key` replaced by `f(old)`.
fn edit(bytes: &[u8], key: &str, f: impl Fn(&str) -> String) -> Vec<u8> {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let mut header: Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let old = header["__metadata__"][key].as_str().unwrap().to_string();
    header["__metadata__"][key] = Value::String(f(&old));
    let mut text = serde_json::to_string(&header).unwrap();
    while !text.len().is_multiple_of(8) {
        text.push(' ');
    }
    let mut out = (text.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(text.as_bytes());
    out.extend_from_slice(&bytes[8 + n..]);
    out
}

/// Loads `bytes`, expecting an error; returns its text and the peak extra allocation.
fn load_err(bytes: &[u8]) -> (String, usize) {
    let (r, peak) = peak_of(|| checkpoint::from_bytes(bytes, Path::new("shared.safetensors")));
    match r {
        Ok(_) => panic!("a hostile checkpoint was accepted"),
        Err(e) => {
            let text = e.to_string();
            assert!(text.contains("shared.safetensors"), "{text}");
            (text, peak)
        }
    }
}

/// A bound far below the gigabytes the old loader asked for, and far above a valid load.
const BOUND: usize = 64 << 20;

#[test]
fn regression_huge_or_inconsistent_networks_are_refused_before_allocating() {
    let (_, ok) = valid();
    for gru in ["100000", "4611686018427387904"] {
        let bad = edit(&ok, "net_config", |s| {
            s.replace("\"gru\":128", &format!("\"gru\":{gru}"))
        });
        let (err, peak) = load_err(&bad);
        assert!(err.contains("net_config"), "{err}");
        assert!(peak < BOUND, "allocated {peak} bytes for gru = {gru}");
    }
    // A network whose ray width does not fit the world of its own config.
    let bad = edit(&ok, "net_config", |s| {
        s.replace("\"ray_dim\":60", "\"ray_dim\":44")
    });
    assert!(load_err(&bad).0.contains("net_config"));
}

#[test]
fn regression_invalid_train_configs_in_metadata_are_refused_naming_the_field() {
    let (_, ok) = valid();
    for (from, to, field) in [
        ("dt = 1.0", "dt = nan", "sim.uav.dt"),
        ("max_steps = 1000", "max_steps = 0", "sim.episode.max_steps"),
        ("rays = 15", "rays = 100000", "sim.sensor.rays"),
        (
            "num_envs = 4",
            "num_envs = 4611686018427387904",
            "ppo.num_envs",
        ),
    ] {
        let bad = edit(&ok, "train_config", |s| {
            assert!(s.contains(from), "{from}");
            s.replacen(from, to, 1)
        });
        let (err, peak) = load_err(&bad);
        assert!(err.contains(field), "{field}: {err}");
        assert!(peak < BOUND, "{field}: allocated {peak} bytes");
    }
    let e = checkpoint::from_bytes(&edit(&ok, "format", |_| "other/1".into()), Path::new("x"));
    assert!(matches!(e, Err(CheckpointError::Invalid { .. })));
}

#[test]
fn regression_learner_states_that_do_not_fit_the_config_are_refused() {
    let (cfg, ok) = valid();
    let restore = |bytes: &[u8]| {
        let ck = checkpoint::from_bytes(bytes, Path::new("c.safetensors"))?;
        Learner::restore(
            ck.config,
            ck.model,
            ck.adam.unwrap(),
            ck.learner.unwrap(),
            ck.hidden,
        )
        .map(|_| ())
        .map_err(|e| CheckpointError::Invalid {
            path: "c.safetensors".into(),
            reason: e.to_string(),
        })
    };
    restore(&ok).unwrap();
    // The state of 3 envs for a config of 4 (was a panic at train.rs:384).
    let three = edit(&ok, "trainer", |s| {
        let mut v: LearnerState = serde_json::from_str(s).unwrap();
        v.starts.pop();
        v.components.pop();
        v.envs.envs.pop();
        serde_json::to_string(&v).unwrap()
    });
    let err = restore(&three).unwrap_err().to_string();
    assert!(err.contains("envs"), "{err}");
    // global_step = 2^64 - 1 "finished" without training.
    let far = edit(&ok, "trainer", |s| {
        let mut v: LearnerState = serde_json::from_str(s).unwrap();
        v.global_step = u64::MAX;
        serde_json::to_string(&v).unwrap()
    });
    assert!(restore(&far).unwrap_err().to_string().contains("step"));
    // Weights that are not finite.
    let model = ActorCritic::<f32>::new(&cfg.net_config(), 0).unwrap();
    let mut adam = Adam::<f32>::new(model.num_params(), 1e-4);
    adam.m[3] = f32::NAN;
    let nan = checkpoint::to_bytes(&cfg, &model, Some(&adam), None);
    assert!(load_err(&nan).0.contains("non-finite"));
}

/// Issue 20.7: the range a checkpoint's `log_std` must lie in is one no training run
/// leaves. A run pushed as hard as its config allows toward a wide policy (the largest
/// entropy bonus, a huge learning rate) stays inside, and its checkpoint loads.
#[test]
fn training_keeps_log_std_inside_the_range_checkpoints_accept() {
    let mut cfg = TrainConfig {
        method: reppo_ppo::Method::PPO,
        ..Default::default()
    };
    cfg.ppo.num_envs = 4;
    cfg.ppo.num_steps = 32;
    cfg.ppo.ent_coef = 10.0;
    cfg.ppo.learning_rate = 1.0;
    cfg.total_steps = 4 * 32 * 12;
    let mut learner = Learner::new(cfg.clone()).unwrap();
    let mut widest = f32::MIN;
    while !learner.finished() {
        if learner.update().is_err() {
            break; // a diverged run stops with an error; its last weights are checked
        }
        widest = learner
            .model()
            .log_std()
            .iter()
            .fold(widest, |w, v| w.max(*v));
    }
    let (lo, hi) = reppo_nn::LOG_STD_RANGE;
    assert!(
        widest >= hi as f32 - 1e-3,
        "the run reached the bound ({widest})"
    );
    for v in learner.model().log_std() {
        assert!((lo as f32..=hi as f32).contains(v), "log_std {v}");
    }
    let state = learner.state();
    let bytes = checkpoint::to_bytes(
        &cfg,
        learner.model(),
        Some(learner.adam()),
        Some((&state, learner.hidden())),
    );
    checkpoint::from_bytes(&bytes, Path::new("pushed.safetensors")).unwrap();
}
