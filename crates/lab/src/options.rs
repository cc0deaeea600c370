//! The options of `reppo reproduce` and `reppo study`, shared by every driver of a grid
//! (the CLI's threads, the Python Ray sweep): the same options give the same grid
//! config, the same pinned settings file and the same runs, whoever executes them.

use crate::grid::{ReproduceConfig, RunSpec};
use crate::study::{StudyConfig, StudyRecipe, RECIPE_METHODS, RECIPE_SEEDS};
use crate::LabError;
use reppo_ppo::io::write_atomic;
use reppo_ppo::Method;
use reppo_sim::ConfigError;
use serde::Deserialize;
use std::path::Path;

/// Options of a grid, as flags (`--paper-seeds`) or as JSON keys (`paper_seeds`).
/// `None` takes the default (which `quick` changes).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridOptions {
    /// Seeds per cell (reproduce, default 3); seeds on the non-paper rungs (study,
    /// default 5, quick 3).
    pub seeds: Option<usize>,
    /// Study only: seeds on the paper's worlds (default 10, quick 3).
    pub paper_seeds: Option<usize>,
    /// Parallel runs of the CLI's runner (default: the cores). No result depends on it.
    pub jobs: Option<usize>,
    /// The quick variant (a tenth of the budgets, fewer episodes).
    #[serde(default)]
    pub quick: bool,
    /// Fraction of the paper's budgets (overrides quick's 0.1).
    pub scale: Option<f64>,
    /// Evaluation episodes per model (default 100, quick 50).
    pub eval_episodes: Option<usize>,
    /// Study only: the long-budget column's factor (default 5, quick 3; 0 = none).
    pub long_factor: Option<f64>,
    /// Rollout steps per env per update (small values make tiny test grids).
    pub num_steps: Option<usize>,
    /// Study only: the recipe the learned methods train with (a built-in name or a
    /// `.toml` file; none: the paper's settings). See `reppo_lab::study`.
    pub recipe: Option<String>,
    /// Study only: run only these rungs (a study in chunks).
    pub rungs: Option<Vec<String>>,
    /// Study only, with a recipe: only these learned methods (e.g. a learning aid's
    /// ablation).
    pub methods: Option<Vec<String>>,
}

/// Settings and the option names that set them, for error messages (`--paper-seeds`
/// on the command line is `paper_seeds` here).
pub const GRID_OPTIONS: &[(&str, &str)] = &[
    ("seeds", "seeds"),
    ("paper_seeds", "paper_seeds"),
    ("jobs", "jobs"),
    ("scale", "scale"),
    ("eval_episodes", "eval_episodes"),
    ("long_factor", "long_factor"),
    ("ppo.num_steps", "num_steps"),
    ("recipe", "recipe"),
    ("rungs", "rungs"),
    ("methods", "methods"),
];

/// The option that sets grid setting `field`, if one does.
pub fn grid_option_of(field: &str) -> Option<&'static str> {
    GRID_OPTIONS
        .iter()
        .find(|(f, _)| *f == field)
        .map(|(_, o)| *o)
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl GridOptions {
    /// The `reppo reproduce` config, validated.
    pub fn reproduce(&self) -> Result<ReproduceConfig, ConfigError> {
        for (name, given) in [
            ("paper_seeds", self.paper_seeds.is_some()),
            ("long_factor", self.long_factor.is_some()),
            ("recipe", self.recipe.is_some()),
            ("rungs", self.rungs.is_some()),
            ("methods", self.methods.is_some()),
        ] {
            if given {
                return Err(ConfigError::new(
                    name,
                    "(given)",
                    "is an option of the study, not of reproduce",
                ));
            }
        }
        let mut cfg = ReproduceConfig {
            seeds: self.seeds.unwrap_or(3),
            jobs: self.jobs.unwrap_or_else(cores),
            scale: self.scale.unwrap_or(if self.quick { 0.1 } else { 1.0 }),
            eval_episodes: self
                .eval_episodes
                .unwrap_or(if self.quick { 50 } else { 100 }),
            ..ReproduceConfig::default()
        };
        if let Some(n) = self.num_steps {
            cfg.ppo.num_steps = n;
        }
        cfg.validate()?;
        Ok(cfg)
    }

    /// The `reppo study` config, validated.
    pub fn study(&self) -> Result<StudyConfig, ConfigError> {
        let mut cfg = if self.quick {
            StudyConfig::quick()
        } else {
            StudyConfig::default()
        };
        cfg.jobs = self.jobs.unwrap_or_else(cores);
        if let Some(name) = &self.recipe {
            if self.paper_seeds.is_some() {
                return Err(ConfigError::new(
                    "paper_seeds",
                    "(given)",
                    "a study under a recipe has no paper's-world cells (`b` takes `seeds`)",
                ));
            }
            let methods = match &self.methods {
                Some(names) => names
                    .iter()
                    .map(|n| {
                        let m = Method::parse(n)
                            .map_err(|e| ConfigError::new("methods", n, e.reason))?;
                        if RECIPE_METHODS.contains(&m) {
                            Ok(m)
                        } else {
                            Err(ConfigError::new(
                                "methods",
                                n,
                                "not a method of the study under a recipe (re-ppo, omi-ppo, drpar-ppo, ppo)",
                            ))
                        }
                    })
                    .collect::<Result<Vec<_>, _>>()?,
                None => RECIPE_METHODS.to_vec(),
            };
            cfg.only_methods = if self.methods.is_some() {
                methods.clone()
            } else {
                Vec::new()
            };
            cfg.recipe = Some(StudyRecipe::resolve(name, &methods)?);
            cfg.seeds = RECIPE_SEEDS;
            cfg.long_factor = 0.0;
        }
        if let (Some(_), None) = (&self.methods, &self.recipe) {
            return Err(ConfigError::new(
                "methods",
                "(given)",
                "a study at the paper's settings runs every method; give --methods with --recipe",
            ));
        }
        if let Some(r) = &self.rungs {
            cfg.rungs = r.clone();
        }
        if let Some(s) = self.seeds {
            cfg.seeds = s;
        }
        if let Some(s) = self.paper_seeds {
            cfg.paper_seeds = s;
        }
        if let Some(s) = self.scale {
            cfg.scale = s;
        }
        if let Some(e) = self.eval_episodes {
            cfg.eval_episodes = e;
        }
        if let Some(f) = self.long_factor {
            cfg.long_factor = f;
        }
        if let Some(n) = self.num_steps {
            cfg.ppo.num_steps = n;
        }
        cfg.validate()?;
        Ok(cfg)
    }
}

/// Records the settings of a grid in `out/<file>`, or checks that the ones already there
/// are the same: one output folder never mixes runs of two grids (the worker count is
/// left out by the callers since it changes no result).
pub fn pin_settings(out: &Path, file: &str, settings: &str) -> Result<(), LabError> {
    std::fs::create_dir_all(out).map_err(LabError::io("cannot create", out))?;
    let saved = out.join(file);
    if saved.exists() {
        let old = std::fs::read_to_string(&saved).map_err(LabError::io("cannot read", &saved))?;
        if old != settings {
            return Err(LabError::SettingsChanged {
                dir: out.to_path_buf(),
                file: saved,
            });
        }
        Ok(())
    } else {
        write_atomic(&saved, settings.as_bytes())?;
        Ok(())
    }
}

/// Pins the `reppo reproduce` settings (`reproduce.toml`).
pub fn pin_reproduce(out: &Path, cfg: &ReproduceConfig) -> Result<(), LabError> {
    let mut fixed = cfg.clone();
    fixed.jobs = 0;
    let text = toml::to_string(&fixed).expect("the grid config serialises");
    pin_settings(out, "reproduce.toml", &text)
}

/// Pins the `reppo study` settings (`study.toml`).
pub fn pin_study(out: &Path, cfg: &StudyConfig) -> Result<(), LabError> {
    let mut fixed = cfg.clone();
    fixed.jobs = 0;
    // A study run in chunks (`--rungs`) fills one folder a few rungs at a time.
    fixed.rungs.clear();
    let text = toml::to_string(&fixed).expect("the study config serialises");
    pin_settings(out, "study.toml", &text)
}

/// The run of `runs` named `name`, for a driver that hands out runs by name.
pub fn find_run<'a>(runs: &'a [RunSpec], name: &str) -> Result<&'a RunSpec, LabError> {
    runs.iter()
        .find(|r| r.name == name)
        .ok_or_else(|| LabError::UnknownRun { name: name.into() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quick_changes_the_defaults_and_flags_win() {
        let o = GridOptions {
            quick: true,
            seeds: Some(2),
            jobs: Some(1),
            ..Default::default()
        };
        let r = o.reproduce().unwrap();
        assert_eq!((r.seeds, r.scale, r.eval_episodes, r.jobs), (2, 0.1, 50, 1));
        let s = o.study().unwrap();
        assert_eq!((s.seeds, s.paper_seeds, s.scale), (2, 3, 0.1));
    }

    #[test]
    fn study_options_are_refused_by_reproduce() {
        let o = GridOptions {
            paper_seeds: Some(4),
            ..Default::default()
        };
        assert_eq!(o.reproduce().unwrap_err().field, "paper_seeds");
    }

    #[test]
    fn unknown_keys_are_refused_by_name() {
        let e = serde_json::from_str::<GridOptions>(r#"{"sedes": 3}"#).unwrap_err();
        assert!(e.to_string().contains("sedes"), "{e}");
    }

    #[test]
    fn other_settings_in_the_same_folder_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        pin_settings(dir.path(), "x.toml", "a = 1\n").unwrap();
        pin_settings(dir.path(), "x.toml", "a = 1\n").unwrap();
        let e = pin_settings(dir.path(), "x.toml", "a = 2\n").unwrap_err();
        assert!(e.to_string().contains("other settings"), "{e}");
    }
}
