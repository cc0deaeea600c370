//! Checkpoints as `safetensors` files.
//!
//! Tensors (all `F32`, row-major):
//! * every network tensor under its PyTorch name (see `reppo_nn`'s crate docs:
//!   `perception.0.weight`, `gru.weight_ih_l0`, ..., `log_std`), so
//!   `safetensors.torch.load_file` gives a `state_dict`;
//! * `adam.m.<name>` and `adam.v.<name>`: Adam's first and second moments (training
//!   checkpoints only);
//! * `trainer.hidden`: the policy's GRU state per env, `[num_envs, hidden]` (training
//!   checkpoints only, OMI methods).
//!
//! Metadata (`__metadata__`, strings): `format` = `reppo-checkpoint/1`, `method`,
//! `net_config` (JSON), `train_config` (TOML of the run), and for training checkpoints
//! `adam` (JSON: lr, betas, eps, step) and `trainer` (JSON: counters, RNG state, every
//! env's state), which together make a resumed run bit-identical to an uninterrupted one.

use crate::config::{Method, TrainConfig};
use crate::io::write_atomic;
use reppo_nn::{ActorCritic, Adam, NetConfig};
use reppo_sim::{SimRng, VecEnvSnapshot};
use safetensors::tensor::{Dtype, TensorView};
use safetensors::SafeTensors;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// Format tag written into every checkpoint.
pub const CHECKPOINT_FORMAT: &str = "reppo-checkpoint/1";

/// Trainer state needed to resume exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainerState {
    /// Env steps taken.
    pub global_step: u64,
    /// Updates done.
    pub update: u64,
    /// The trainer's generator (action sampling, minibatch order).
    pub rng: SimRng,
    /// Every env's state.
    pub envs: VecEnvSnapshot,
    /// Whether each env's next observation starts an episode.
    pub starts: Vec<bool>,
    /// Running reward-component sums of each env's current episode.
    pub components: Vec<[f64; 3]>,
    /// Episodes finished so far.
    pub episodes: u64,
}

/// What a checkpoint holds.
pub struct Checkpoint {
    /// The method.
    pub method: Method,
    /// The run's configuration.
    pub config: TrainConfig,
    /// The network.
    pub model: ActorCritic<f32>,
    /// Optimiser state (training checkpoints).
    pub adam: Option<Adam<f32>>,
    /// Trainer state (training checkpoints).
    pub trainer: Option<TrainerState>,
    /// GRU state per env (training checkpoints, OMI methods).
    pub hidden: Vec<f32>,
}

#[derive(Serialize, Deserialize)]
struct AdamMeta {
    lr: f64,
    beta1: f64,
    beta2: f64,
    eps: f64,
    step: u64,
}

fn bytes_of(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn floats_of(b: &[u8]) -> Vec<f32> {
    b.chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// Writes a checkpoint atomically (temp file + rename).
pub fn save(
    path: &Path,
    config: &TrainConfig,
    model: &ActorCritic<f32>,
    adam: Option<&Adam<f32>>,
    trainer: Option<(&TrainerState, &[f32])>,
) -> Result<(), String> {
    let mut owned: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
    for t in model.tensors() {
        owned.push((
            t.name.clone(),
            t.shape.clone(),
            bytes_of(&model.params()[t.range()]),
        ));
        if let Some(a) = adam {
            owned.push((
                format!("adam.m.{}", t.name),
                t.shape.clone(),
                bytes_of(&a.m[t.range()]),
            ));
            owned.push((
                format!("adam.v.{}", t.name),
                t.shape.clone(),
                bytes_of(&a.v[t.range()]),
            ));
        }
    }
    let mut meta = HashMap::new();
    meta.insert("format".to_string(), CHECKPOINT_FORMAT.to_string());
    meta.insert("method".to_string(), config.method.name().to_string());
    meta.insert(
        "net_config".to_string(),
        serde_json::to_string(model.config()).map_err(|e| e.to_string())?,
    );
    meta.insert("train_config".to_string(), config.to_toml());
    if let Some(a) = adam {
        let m = AdamMeta {
            lr: a.lr,
            beta1: a.beta1,
            beta2: a.beta2,
            eps: a.eps,
            step: a.step,
        };
        meta.insert(
            "adam".to_string(),
            serde_json::to_string(&m).map_err(|e| e.to_string())?,
        );
    }
    if let Some((state, hidden)) = trainer {
        meta.insert(
            "trainer".to_string(),
            serde_json::to_string(state).map_err(|e| e.to_string())?,
        );
        if !hidden.is_empty() {
            let h = model.hidden_size();
            owned.push((
                "trainer.hidden".to_string(),
                vec![hidden.len() / h, h],
                bytes_of(hidden),
            ));
        }
    }
    let views: Vec<(String, TensorView<'_>)> = owned
        .iter()
        .map(|(n, s, b)| {
            (
                n.clone(),
                TensorView::new(Dtype::F32, s.clone(), b).expect("sizes match"),
            )
        })
        .collect();
    let bytes = safetensors::serialize(views, Some(meta))
        .map_err(|e| format!("serialising checkpoint: {e}"))?;
    write_atomic(path, &bytes)
}

/// Reads and checks a checkpoint; every problem is an error naming the file.
pub fn load(path: &Path) -> Result<Checkpoint, String> {
    let p = path.display();
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read checkpoint {p}: {e}"))?;
    let st = SafeTensors::deserialize(&bytes)
        .map_err(|e| format!("{p} is not a valid checkpoint (truncated or corrupt?): {e}"))?;
    let (_, header) =
        SafeTensors::read_metadata(&bytes).map_err(|e| format!("{p}: corrupt header: {e}"))?;
    let meta = header
        .metadata()
        .clone()
        .ok_or_else(|| format!("{p}: no reppo metadata (not a reppo checkpoint)"))?;
    let get = |k: &str| {
        meta.get(k)
            .ok_or_else(|| format!("{p}: metadata `{k}` missing (not a reppo checkpoint?)"))
    };
    if get("format")? != CHECKPOINT_FORMAT {
        return Err(format!(
            "{p}: format `{}` is not {CHECKPOINT_FORMAT}",
            get("format")?
        ));
    }
    let method = Method::parse(get("method")?).map_err(|e| format!("{p}: {e}"))?;
    let net: NetConfig = serde_json::from_str(get("net_config")?)
        .map_err(|e| format!("{p}: bad net_config: {e}"))?;
    let config: TrainConfig =
        toml::from_str(get("train_config")?).map_err(|e| format!("{p}: bad train_config: {e}"))?;
    if config.method != method {
        return Err(format!(
            "{p}: metadata says method {method} but its config says {}",
            config.method
        ));
    }
    let mut model = ActorCritic::<f32>::new(&net, 0).map_err(|e| format!("{p}: {e}"))?;
    let read = |name: &str, shape: &[usize]| -> Result<Vec<f32>, String> {
        let t = st
            .tensor(name)
            .map_err(|_| format!("{p}: tensor `{name}` missing"))?;
        if t.dtype() != Dtype::F32 {
            return Err(format!(
                "{p}: tensor `{name}` is {:?}, expected F32",
                t.dtype()
            ));
        }
        if t.shape() != shape {
            return Err(format!(
                "{p}: tensor `{name}` has shape {:?}, expected {shape:?}",
                t.shape()
            ));
        }
        Ok(floats_of(t.data()))
    };
    let tensors = model.tensors().to_vec();
    for t in &tensors {
        let v = read(&t.name, &t.shape)?;
        model.params_mut()[t.range()].copy_from_slice(&v);
    }
    if let Some(bad) = model.params().iter().position(|x| !x.is_finite()) {
        return Err(format!("{p}: parameter {bad} is not finite"));
    }
    let adam = match meta.get("adam") {
        None => None,
        Some(js) => {
            let m: AdamMeta =
                serde_json::from_str(js).map_err(|e| format!("{p}: bad adam metadata: {e}"))?;
            let mut a = Adam::<f32>::new(model.num_params(), m.lr);
            a.beta1 = m.beta1;
            a.beta2 = m.beta2;
            a.eps = m.eps;
            a.step = m.step;
            for t in &tensors {
                a.m[t.range()].copy_from_slice(&read(&format!("adam.m.{}", t.name), &t.shape)?);
                a.v[t.range()].copy_from_slice(&read(&format!("adam.v.{}", t.name), &t.shape)?);
            }
            Some(a)
        }
    };
    let trainer: Option<TrainerState> = match meta.get("trainer") {
        None => None,
        Some(js) => {
            Some(serde_json::from_str(js).map_err(|e| format!("{p}: bad trainer metadata: {e}"))?)
        }
    };
    let hidden = match (&trainer, model.hidden_size()) {
        (Some(s), h) if h > 0 => read("trainer.hidden", &[s.starts.len(), h])?,
        _ => Vec::new(),
    };
    Ok(Checkpoint {
        method,
        config,
        model,
        adam,
        trainer,
        hidden,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("reppo-ckpt-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join("c.safetensors")
    }

    #[test]
    fn round_trip_keeps_weights_and_adam() {
        let cfg = TrainConfig::default();
        let model = ActorCritic::<f32>::new(&cfg.net_config(), 4).unwrap();
        let mut adam = Adam::<f32>::new(model.num_params(), 1e-4);
        adam.step = 7;
        adam.m
            .iter_mut()
            .enumerate()
            .for_each(|(i, m)| *m = i as f32 * 1e-3);
        let path = tmp("rt");
        save(&path, &cfg, &model, Some(&adam), None).unwrap();
        let c = load(&path).unwrap();
        assert_eq!(c.model.params(), model.params());
        let a = c.adam.unwrap();
        assert_eq!(a.m, adam.m);
        assert_eq!(a.step, 7);
        assert_eq!(c.method, Method::RePpo);
    }

    #[test]
    fn truncated_and_foreign_files_are_clear_errors() {
        let cfg = TrainConfig::default();
        let model = ActorCritic::<f32>::new(&cfg.net_config(), 4).unwrap();
        let path = tmp("bad");
        save(&path, &cfg, &model, None, None).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let err = load(&path).err().unwrap();
        assert!(
            err.contains("c.safetensors") && err.contains("truncated or corrupt"),
            "{err}"
        );
        std::fs::write(&path, b"hello").unwrap();
        assert!(load(&path)
            .err()
            .unwrap()
            .contains("not a valid checkpoint"));
        let err = load(&path.with_file_name("missing.safetensors"))
            .err()
            .unwrap();
        assert!(err.contains("missing.safetensors"), "{err}");
        // A tensor of the wrong shape (a different network) is named.
        let other = safetensors::serialize(
            vec![(
                "log_std".to_string(),
                TensorView::new(Dtype::F32, vec![3], &[0u8; 12]).unwrap(),
            )],
            Some(
                [
                    ("format".to_string(), CHECKPOINT_FORMAT.to_string()),
                    ("method".to_string(), "re-ppo".to_string()),
                    (
                        "net_config".to_string(),
                        serde_json::to_string(&cfg.net_config()).unwrap(),
                    ),
                    ("train_config".to_string(), cfg.to_toml()),
                ]
                .into_iter()
                .collect(),
            ),
        )
        .unwrap();
        std::fs::write(&path, other).unwrap();
        let err = load(&path).err().unwrap();
        assert!(
            err.contains("perception.0.weight") && err.contains("missing"),
            "{err}"
        );
    }
}
