//! Checkpoints as `safetensors` files, written byte-for-byte reproducibly and read as
//! untrusted input.
//!
//! Tensors (all `F32`, row-major):
//! * every network tensor under its PyTorch name (see `reppo_nn`'s crate docs:
//!   `perception.0.weight`, `gru.weight_ih_l0`, ..., `log_std`), so
//!   `safetensors.torch.load_file` gives a `state_dict`;
//! * `adam.m.<name>` and `adam.v.<name>`: Adam's first and second moments (training
//!   checkpoints only);
//! * `trainer.hidden`: the policy's GRU state per env, `[num_envs, hidden]` (training
//!   checkpoints only, memory networks).
//!
//! Metadata (`__metadata__`, strings): `format` = `reppo-checkpoint/1`, `method`,
//! `net_config` (JSON), `train_config` (TOML of the run), and for training checkpoints
//! `adam` (JSON: lr, betas, eps, step) and `trainer` (JSON: counters, RNG state, every
//! env's state), which together make a resumed run bit-identical to an uninterrupted one.
//!
//! # Reproducible bytes
//! The `safetensors` crate writes its header from a `HashMap`, in an order that changes
//! from one map to the next; [`save`] rewrites the header with every key sorted, so two
//! runs of one config give files with one `sha256sum`.
//!
//! # Untrusted input
//! A checkpoint may come from anyone. [`load`] bounds the file size before reading it,
//! validates `train_config` like a config file, requires `net_config` to be exactly the
//! network that config describes (whose size is bounded) before allocating anything,
//! checks every tensor's dtype and shape, and every number for finiteness. A learner
//! state is checked against the config when it is restored (`Learner::restore`).

use crate::config::{Method, TrainConfig};
use crate::io::{write_atomic, WriteError};
use crate::learner::LearnerState;
use reppo_nn::{ActorCritic, Adam, NetConfig};
use reppo_sim::ConfigError;
use safetensors::tensor::{Dtype, TensorView};
use safetensors::SafeTensors;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Format tag written into every checkpoint.
pub const CHECKPOINT_FORMAT: &str = "reppo-checkpoint/1";

/// Largest checkpoint file [`load`] reads (the largest network with its optimiser state
/// is about 200 MB).
pub const MAX_CHECKPOINT_BYTES: u64 = 512 << 20;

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
    /// Learner state (training checkpoints).
    pub learner: Option<LearnerState>,
    /// GRU state per env (training checkpoints of memory networks).
    pub hidden: Vec<f32>,
}

/// Why a checkpoint could not be read or written; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The file cannot be read.
    #[error("cannot read checkpoint {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file is larger than [`MAX_CHECKPOINT_BYTES`].
    #[error("{} is {bytes} bytes, more than a checkpoint can be ({MAX_CHECKPOINT_BYTES})", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        bytes: u64,
    },
    /// Not a safetensors file, or truncated.
    #[error("{} is not a valid checkpoint (truncated or corrupt?): {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        reason: String,
    },
    /// A safetensors file, but not one of ours or not a consistent one.
    #[error("{}: {reason}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Its `train_config` is not a valid config.
    #[error("{}: its train_config is invalid: {source}", path.display())]
    Config {
        /// The file.
        path: PathBuf,
        /// The config error, naming the field.
        #[source]
        source: ConfigError,
    },
    /// The checkpoint could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// The metadata keys of [`CHECKPOINT_FORMAT`].
const METADATA_KEYS: [&str; 6] = [
    "adam",
    "format",
    "method",
    "net_config",
    "train_config",
    "trainer",
];

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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

/// The checkpoint's bytes (see [`save`]).
pub fn to_bytes(
    config: &TrainConfig,
    model: &ActorCritic<f32>,
    adam: Option<&Adam<f32>>,
    learner: Option<(&LearnerState, &[f32])>,
) -> Vec<u8> {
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
    meta.insert("net_config".to_string(), json(model.config()));
    meta.insert("train_config".to_string(), config.to_toml());
    if let Some(a) = adam {
        let m = AdamMeta {
            lr: a.lr,
            beta1: a.beta1,
            beta2: a.beta2,
            eps: a.eps,
            step: a.step,
        };
        meta.insert("adam".to_string(), json(&m));
    }
    if let Some((state, hidden)) = learner {
        meta.insert("trainer".to_string(), json(state));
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
    let bytes = safetensors::serialize(views, Some(meta)).expect("a checkpoint always serialises");
    canonical_header(&bytes)
}

/// Metadata as JSON text.
fn json<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).expect("metadata serialises")
}

/// `bytes` (a safetensors file) with its JSON header rewritten with sorted keys and
/// padded to 8 bytes as the format requires; the tensor data is unchanged (its offsets
/// are relative to the end of the header).
fn canonical_header(bytes: &[u8]) -> Vec<u8> {
    let n = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes")) as usize;
    let header: Value = serde_json::from_slice(&bytes[8..8 + n]).expect("our own header parses");
    let mut text = serde_json::to_string(&sorted(&header)).expect("serialises");
    while !text.len().is_multiple_of(8) {
        text.push(' ');
    }
    let mut out = Vec::with_capacity(bytes.len());
    out.extend_from_slice(&(text.len() as u64).to_le_bytes());
    out.extend_from_slice(text.as_bytes());
    out.extend_from_slice(&bytes[8 + n..]);
    out
}

/// A JSON value whose objects are built in sorted key order, whatever map type
/// `serde_json` uses (sorted or insertion-ordered), so it serialises sorted.
fn sorted(v: &Value) -> Value {
    match v {
        Value::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            let mut out = Map::new();
            for k in keys {
                out.insert(k.clone(), sorted(&m[k]));
            }
            Value::Object(out)
        }
        Value::Array(a) => Value::Array(a.iter().map(sorted).collect()),
        other => other.clone(),
    }
}

/// Writes a checkpoint atomically (see [`crate::io::write_atomic`]); identical inputs
/// give identical bytes.
pub fn save(
    path: &Path,
    config: &TrainConfig,
    model: &ActorCritic<f32>,
    adam: Option<&Adam<f32>>,
    learner: Option<(&LearnerState, &[f32])>,
) -> Result<(), CheckpointError> {
    write_atomic(path, &to_bytes(config, model, adam, learner))?;
    Ok(())
}

/// Reads and checks a checkpoint (see the module docs); every problem is an error naming
/// the file.
pub fn load(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let read_err = |source| CheckpointError::Read {
        path: path.to_path_buf(),
        source,
    };
    let size = std::fs::metadata(path).map_err(read_err)?.len();
    if size > MAX_CHECKPOINT_BYTES {
        return Err(CheckpointError::TooLarge {
            path: path.to_path_buf(),
            bytes: size,
        });
    }
    let bytes = std::fs::read(path).map_err(read_err)?;
    from_bytes(&bytes, path)
}

/// [`load`] from bytes already in memory; `path` only names the file in errors.
pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Checkpoint, CheckpointError> {
    let invalid = |reason: String| CheckpointError::Invalid {
        path: path.to_path_buf(),
        reason,
    };
    let st = SafeTensors::deserialize(bytes).map_err(|e| CheckpointError::Corrupt {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let (_, header) = SafeTensors::read_metadata(bytes).map_err(|e| CheckpointError::Corrupt {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let meta = header
        .metadata()
        .clone()
        .ok_or_else(|| invalid("no reppo metadata (not a reppo checkpoint)".into()))?;
    let get = |k: &str| {
        meta.get(k)
            .ok_or_else(|| invalid(format!("metadata `{k}` missing (not a reppo checkpoint?)")))
    };
    // Every key is one this format defines: an unknown one is refused rather than
    // silently ignored (it may be a newer format's, whose meaning this one lacks).
    if let Some(k) = meta
        .keys()
        .filter(|k| !METADATA_KEYS.contains(&k.as_str()))
        .min()
    {
        return Err(invalid(format!(
            "unknown metadata key `{k}` (expected only {})",
            METADATA_KEYS.join(", ")
        )));
    }
    if get("format")? != CHECKPOINT_FORMAT {
        return Err(invalid(format!(
            "format `{}` is not {CHECKPOINT_FORMAT}",
            get("format")?
        )));
    }
    let method = Method::parse(get("method")?).map_err(|e| invalid(e.to_string()))?;
    let config =
        TrainConfig::from_toml(get("train_config")?).map_err(|source| CheckpointError::Config {
            path: path.to_path_buf(),
            source,
        })?;
    if config.method != method {
        return Err(invalid(format!(
            "metadata says method {method} but its config says {}",
            config.method
        )));
    }
    let net: NetConfig = serde_json::from_str(get("net_config")?)
        .map_err(|e| invalid(format!("bad net_config: {e}")))?;
    // The network must be the one the (validated, size-bounded) config describes: this
    // also checks its widths against the world's, before anything is allocated.
    if net != config.net_config() {
        return Err(invalid(
            "its net_config is not the network its train_config describes (widths, body or heads differ)".into(),
        ));
    }
    let mut model = ActorCritic::<f32>::new(&net, 0).map_err(|e| invalid(e.to_string()))?;
    let read = |name: &str, shape: &[usize]| -> Result<Vec<f32>, CheckpointError> {
        let t = st
            .tensor(name)
            .map_err(|_| invalid(format!("tensor `{name}` missing")))?;
        if t.dtype() != Dtype::F32 {
            return Err(invalid(format!(
                "tensor `{name}` is {:?}, expected F32",
                t.dtype()
            )));
        }
        if t.shape() != shape {
            return Err(invalid(format!(
                "tensor `{name}` has shape {:?}, expected {shape:?}",
                t.shape()
            )));
        }
        let v = floats_of(t.data());
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(invalid(format!(
                "tensor `{name}` has a non-finite value at {i}"
            )));
        }
        Ok(v)
    };
    let tensors = model.tensors().to_vec();
    for t in &tensors {
        let v = read(&t.name, &t.shape)?;
        model.params_mut()[t.range()].copy_from_slice(&v);
    }
    // Finite is not enough: no training run produces a log_std outside this range (the
    // learner clamps to it), and one of 80 saturates every action at once.
    let (lo, hi) = reppo_nn::LOG_STD_RANGE;
    if let Some((i, v)) = model
        .log_std()
        .iter()
        .enumerate()
        .find(|(_, v)| !(lo..=hi).contains(&f64::from(**v)))
    {
        return Err(invalid(format!(
            "tensor `log_std` has {v} at {i}, outside [{lo}, {hi}] (no training run makes it)"
        )));
    }
    let adam = match meta.get("adam") {
        None => None,
        Some(js) => {
            let m: AdamMeta =
                serde_json::from_str(js).map_err(|e| invalid(format!("bad adam metadata: {e}")))?;
            let ok = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
            if !(ok(m.lr, 0.0, 1.0)
                && ok(m.beta1, 0.0, 1.0)
                && ok(m.beta2, 0.0, 1.0)
                && ok(m.eps, 0.0, 1.0))
            {
                return Err(invalid("adam metadata has values outside [0, 1]".into()));
            }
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
    let learner: Option<LearnerState> = match meta.get("trainer") {
        None => None,
        Some(js) => Some(
            serde_json::from_str(js).map_err(|e| invalid(format!("bad trainer metadata: {e}")))?,
        ),
    };
    let hidden = match (&learner, model.hidden_size()) {
        (Some(_), h) if h > 0 => read("trainer.hidden", &[config.ppo.num_envs, h])?,
        _ => Vec::new(),
    };
    Ok(Checkpoint {
        method,
        config,
        model,
        adam,
        learner,
        hidden,
    })
}

/// Writes to `path` the checkpoint of a fresh `method` network for `sim` (seed `seed`,
/// optionally with a separate critic) with every parameter nudged by up to +-0.1, so a
/// check of where each tensor goes (the ONNX export against onnxruntime and against the
/// Rust policy, the PyTorch module) sees non-zero biases. `reppo.write_init_checkpoint`
/// in Python.
pub fn write_perturbed_init(
    path: &Path,
    method: Method,
    seed: u64,
    sim: reppo_sim::SimConfig,
    separate_critic: bool,
) -> Result<(), CheckpointError> {
    let mut cfg = TrainConfig {
        method,
        seed,
        sim,
        ..TrainConfig::default()
    };
    if separate_critic {
        let mut net = cfg.net_spec();
        net.separate_critic = true;
        cfg.net = Some(net);
    }
    write_perturbed_init_of(path, &cfg)
}

/// [`write_perturbed_init`] for a whole training config `cfg` (its network, world and
/// seed): e.g. a body with options no method names, such as OMI's `map`.
pub fn write_perturbed_init_of(path: &Path, cfg: &TrainConfig) -> Result<(), CheckpointError> {
    let seed = cfg.seed;
    let mut model =
        ActorCritic::<f32>::new(&cfg.net_config(), seed).map_err(|e| CheckpointError::Invalid {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
    let mut s = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    for p in model.params_mut().iter_mut() {
        s = reppo_sim::derive_seed(s, 1);
        *p += ((s >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 0.2;
    }
    save(path, cfg, &model, None, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp() -> (tempfile::TempDir, PathBuf) {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("c.safetensors");
        (d, p)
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
        let (_d, path) = tmp();
        save(&path, &cfg, &model, Some(&adam), None).unwrap();
        let c = load(&path).unwrap();
        assert_eq!(c.model.params(), model.params());
        let a = c.adam.unwrap();
        assert_eq!(a.m, adam.m);
        assert_eq!(a.step, 7);
        assert_eq!(c.method, Method::RE_PPO);
    }

    /// Issue 8: the metadata map was written in hash order, so two saves of one state
    /// differed in bytes.
    #[test]
    fn regression_identical_states_give_identical_bytes() {
        let cfg = TrainConfig::default();
        let model = ActorCritic::<f32>::new(&cfg.net_config(), 4).unwrap();
        let adam = Adam::<f32>::new(model.num_params(), 1e-4);
        let first = to_bytes(&cfg, &model, Some(&adam), None);
        for _ in 0..8 {
            assert_eq!(to_bytes(&cfg, &model, Some(&adam), None), first);
        }
        // Still a valid safetensors file with the same content.
        let (_d, path) = tmp();
        std::fs::write(&path, &first).unwrap();
        assert_eq!(load(&path).unwrap().model.params(), model.params());
    }

    #[test]
    fn truncated_and_foreign_files_are_clear_errors() {
        let cfg = TrainConfig::default();
        let model = ActorCritic::<f32>::new(&cfg.net_config(), 4).unwrap();
        let (_d, path) = tmp();
        save(&path, &cfg, &model, None, None).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let err = load(&path).err().unwrap().to_string();
        assert!(
            err.contains("c.safetensors") && err.contains("truncated or corrupt"),
            "{err}"
        );
        std::fs::write(&path, b"hello").unwrap();
        assert!(load(&path)
            .err()
            .unwrap()
            .to_string()
            .contains("not a valid checkpoint"));
        let err = load(&path.with_file_name("missing.safetensors"))
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("missing.safetensors"), "{err}");
        // A tensor missing (a different network) is named.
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
        let err = load(&path).err().unwrap().to_string();
        assert!(
            err.contains("perception.0.weight") && err.contains("missing"),
            "{err}"
        );
    }

    /// Rewrites the metadata of a saved checkpoint with `edit` (tensors kept).
    fn with_metadata(bytes: &[u8], edit: impl FnOnce(&mut HashMap<String, String>)) -> Vec<u8> {
        let st = SafeTensors::deserialize(bytes).unwrap();
        let (_, header) = SafeTensors::read_metadata(bytes).unwrap();
        let mut meta = header.metadata().clone().unwrap();
        edit(&mut meta);
        let views: Vec<(String, TensorView<'_>)> = st.tensors().into_iter().collect();
        safetensors::serialize(views, Some(meta)).unwrap()
    }

    /// Regression (issue 20.7): a checkpoint whose `log_std` is 80 was accepted for
    /// evaluation and resumed, and its actions saturated at once.
    #[test]
    fn log_std_of_80_was_accepted() {
        let cfg = TrainConfig::default();
        let mut model = ActorCritic::<f32>::new(&cfg.net_config(), 4).unwrap();
        let at = model.log_std_offset();
        model.params_mut()[at] = 80.0;
        let (_d, path) = tmp();
        save(&path, &cfg, &model, None, None).unwrap();
        let err = load(&path).err().unwrap().to_string();
        assert!(err.contains("log_std") && err.contains("80"), "{err}");
        for ok in [reppo_nn::LOG_STD_RANGE.0, 0.0, reppo_nn::LOG_STD_RANGE.1] {
            model.params_mut()[at] = ok as f32;
            save(&path, &cfg, &model, None, None).unwrap();
            assert!(load(&path).is_ok(), "log_std {ok} is inside the range");
        }
        model.params_mut()[at] = -20.5;
        save(&path, &cfg, &model, None, None).unwrap();
        assert!(load(&path).is_err());
    }

    /// Regression (issue 20.7): unknown metadata keys, at the top level or inside the
    /// trainer's or the optimiser's JSON, were silently ignored.
    #[test]
    fn unknown_metadata_keys_were_ignored() {
        let cfg = TrainConfig::default();
        let model = ActorCritic::<f32>::new(&cfg.net_config(), 4).unwrap();
        let adam = Adam::<f32>::new(model.num_params(), 1e-4);
        let bytes = to_bytes(&cfg, &model, Some(&adam), None);
        let (_d, path) = tmp();
        let top = with_metadata(&bytes, |m| {
            m.insert("learning_rate_schedule".into(), "cosine".into());
        });
        std::fs::write(&path, top).unwrap();
        let err = load(&path).err().unwrap().to_string();
        assert!(
            err.contains("unknown metadata key `learning_rate_schedule`"),
            "{err}"
        );
        let inner = with_metadata(&bytes, |m| {
            let a = m.get_mut("adam").unwrap();
            *a = a.replacen('{', "{\"amsgrad\":true,", 1);
        });
        std::fs::write(&path, inner).unwrap();
        let err = load(&path).err().unwrap().to_string();
        assert!(err.contains("amsgrad"), "{err}");
        // A learner state with an extra key is refused by serde too.
        let state = r#"{"global_step":0,"update":0,"extra":1}"#;
        let e = serde_json::from_str::<LearnerState>(state)
            .unwrap_err()
            .to_string();
        assert!(e.contains("extra") || e.contains("unknown field"), "{e}");
    }
}
