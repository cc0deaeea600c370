//! Pretrained models (`models/<name>/` in the repository): where a name is found, and
//! the card that says how each was trained and what it scores.
//!
//! A model folder holds `model.safetensors` (a checkpoint, loadable as any run's),
//! `model.onnx` (its actor, `reppo export`), `config.toml` (the full training config),
//! `card.json` (the card, [`ModelCard`]) and `card.md` (the card for people).
//!
//! A name is looked up in, in order: the folder `$REPPO_MODELS`, `./models`, and the
//! repository this binary was built from (so `cargo run -- eval --model generalist` works
//! from anywhere in a clone).

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The checkpoint file of a model folder.
pub const MODEL_FILE: &str = "model.safetensors";
/// The card file of a model folder.
pub const CARD_FILE: &str = "card.json";

/// Why a model name could not be resolved.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// No folder of that name holds a model.
    #[error("no pretrained model `{name}` (looked in {}); available: {}", looked.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "), if available.is_empty() { "none".to_string() } else { available.join(", ") })]
    NotFound {
        /// The name asked for.
        name: String,
        /// The folders searched.
        looked: Vec<PathBuf>,
        /// The models found there.
        available: Vec<String>,
    },
    /// A name that is not a plain folder name.
    #[error("a model name is letters, digits, `-` and `_`, not `{0}`")]
    BadName(String),
}

/// The folders searched for models, in order.
pub fn model_roots() -> Vec<PathBuf> {
    let mut roots = Vec::new();
    if let Some(dir) = std::env::var_os("REPPO_MODELS") {
        roots.push(PathBuf::from(dir));
    }
    roots.push(PathBuf::from("models"));
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
    if built.is_dir() {
        roots.push(built);
    }
    roots
}

/// The folder of model `name`.
pub fn model_dir(name: &str) -> Result<PathBuf, ModelError> {
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(ModelError::BadName(name.to_string()));
    }
    let roots = model_roots();
    for root in &roots {
        let dir = root.join(name);
        if dir.join(MODEL_FILE).is_file() {
            return Ok(dir);
        }
    }
    Err(ModelError::NotFound {
        name: name.to_string(),
        available: available_models(),
        looked: roots,
    })
}

/// The names of the models found in [`model_roots`], sorted, each once.
pub fn available_models() -> Vec<String> {
    let mut names: Vec<String> = model_roots()
        .iter()
        .filter_map(|r| std::fs::read_dir(r).ok())
        .flatten()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join(MODEL_FILE).is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names.dedup();
    names
}

/// A model card (`card.json`): how the model was trained, on what, and its held-out
/// scores, each reproducible with `reppo eval --model NAME <args> --seed S --episodes N`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelCard {
    /// The model's name (its folder).
    pub name: String,
    /// One line on what it is.
    pub summary: String,
    /// The method (`re-ppo`, `drpar-ppo`, ...).
    pub method: String,
    /// The recipe its learner settings come from.
    pub recipe: String,
    /// What it was trained in.
    pub trained_on: String,
    /// How it was trained: the command, the commit, the budget and the seed.
    pub training: String,
    /// How this model was chosen among the runs that could have been shipped.
    pub selection: String,
    /// Its held-out scores.
    pub evaluations: Vec<CardEvaluation>,
    /// What it is for.
    pub intended_use: String,
    /// What it does not do well, or was not tested on.
    pub limits: Vec<String>,
}

/// One held-out score of a [`ModelCard`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CardEvaluation {
    /// Where it flew, as a person reads it (`Scenario B`, `the maze scene`).
    pub world: String,
    /// The `reppo eval` arguments that name the world (`--scenario b`, `--scene F`,
    /// `--worlds F`), paths relative to the repository.
    pub args: Vec<String>,
    /// The evaluation seed.
    pub seed: u64,
    /// Episodes flown.
    pub episodes: usize,
    /// Their success fraction (mean action).
    pub success_rate: f64,
    /// Its Wilson 95% interval.
    pub success_wilson95: [f64; 2],
    /// Their collision fraction.
    pub collision_rate: f64,
    /// Their SPL.
    pub spl: f64,
}

/// The Wilson score interval (95%) of `successes` out of `n`.
pub fn wilson95(successes: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (z, n_f) = (1.959_963_984_540_054_f64, n as f64);
    let p = successes as f64 / n_f;
    let denom = 1.0 + z * z / n_f;
    let centre = (p + z * z / (2.0 * n_f)) / denom;
    let half = z * ((p * (1.0 - p) / n_f) + z * z / (4.0 * n_f * n_f)).sqrt() / denom;
    // Exact at the ends (centre - half rounds to 1e-18, not 0, for no successes).
    [
        if successes == 0 {
            0.0
        } else {
            (centre - half).max(0.0)
        },
        if successes == n {
            1.0
        } else {
            (centre + half).min(1.0)
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_tabulated_values() {
        // Newcombe (1998), Table I: 0/10 -> [0, 0.2775]; 5/10 -> [0.2366, 0.7634].
        let [lo, hi] = wilson95(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 1e-4, "{hi}");
        let [lo, hi] = wilson95(5, 10);
        assert!(
            (lo - 0.2366).abs() < 1e-4 && (hi - 0.7634).abs() < 1e-4,
            "{lo} {hi}"
        );
        assert_eq!(wilson95(0, 0), [0.0, 1.0]);
        // Regression: 0 of 100 gave a lower end of 3.5e-18, so 0 fresh successes fell
        // "outside" the card's interval.
        assert_eq!(wilson95(0, 100)[0], 0.0);
        assert_eq!(wilson95(100, 100)[1], 1.0);
    }

    #[test]
    fn a_bad_or_unknown_name_is_an_error_naming_it() {
        assert!(matches!(model_dir("../etc"), Err(ModelError::BadName(_))));
        let e = model_dir("no-such-model-anywhere").unwrap_err().to_string();
        assert!(
            e.contains("no-such-model-anywhere") && e.contains("available"),
            "{e}"
        );
    }
}
