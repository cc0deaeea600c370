//! The world a request names, and the config files it may come from: one rule for the
//! command line, Python and the lab.
//!
//! A front end's request names its world with up to three things: a base config (a
//! config file, or a trained run's config), a scenario name and a scene. The rule:
//! - scenario names are case-insensitive (`B` is `b`, [`ScenarioKind::parse`]);
//! - a scene sets the scenario to `scene`: a scene given together with any other scenario
//!   is refused, with the one error text [`SCENE_CONFLICT`];
//! - over a base, a scenario sets only the kind and a scene only the world, every other
//!   field of the base stays; without a base, the defaults of the scenario, of the scene,
//!   or of [`DEFAULT_SCENARIO`] when neither is named.
//!
//! Feasibility (can a start and a target be placed, [`SimConfig::check_feasible`]) is not
//! part of this rule: it is checked once where an env or a run is made.

use reppo_ppo::TrainConfig;
use reppo_sim::{ConfigError, ScenarioKind, Scene, SimConfig};
use std::path::{Path, PathBuf};

/// The scenario of a request that names none (no scenario, no scene, no base config):
/// Scenario B, the paper's main world, for `reppo train`, `reppo env`, `reppo.train` and
/// `reppo.UavEnv` alike.
pub const DEFAULT_SCENARIO: ScenarioKind = ScenarioKind::B;

/// Why a scene and a scenario other than `scene` cannot be given together.
pub const SCENE_CONFLICT: &str = "a scene sets the scenario to `scene`; give one of the two";

/// The scenario a request names: `scenario` parsed, checked against a scene being given
/// (a scene with a scenario other than `scene` is an error on field `scenario`), or
/// `scene` when only a scene is given. `None` when the request names neither.
pub fn requested_scenario(
    scenario: Option<&str>,
    scene_given: bool,
) -> Result<Option<ScenarioKind>, ConfigError> {
    let kind = scenario.map(ScenarioKind::parse).transpose()?;
    match (kind, scene_given) {
        (Some(k), true) if k != ScenarioKind::Scene => Err(ConfigError::new(
            "scenario",
            scenario.unwrap_or_default(),
            SCENE_CONFLICT,
        )),
        (None, true) => Ok(Some(ScenarioKind::Scene)),
        (k, _) => Ok(k),
    }
}

/// The simulator config of a request: `base` (or the defaults the request implies) with
/// the scenario and the scene applied by the module's rule. Not checked for feasibility.
///
/// For a caller that holds the scene already; a front end that reads the scene from a
/// file calls [`requested_scenario`] first (so a conflict is told before the file is
/// read) and then [`resolve_world_kind`] with the kind it returned, parsing the name once.
pub fn resolve_world(
    base: Option<SimConfig>,
    scenario: Option<&str>,
    scene: Option<Scene>,
) -> Result<SimConfig, ConfigError> {
    let kind = requested_scenario(scenario, scene.is_some())?;
    Ok(resolve_world_kind(base, kind, scene))
}

/// [`resolve_world`] for a scenario already parsed and checked by [`requested_scenario`]
/// (with `scene_given` equal to `scene.is_some()`).
pub fn resolve_world_kind(
    base: Option<SimConfig>,
    kind: Option<ScenarioKind>,
    scene: Option<Scene>,
) -> SimConfig {
    debug_assert!(scene.is_none() || kind == Some(ScenarioKind::Scene));
    let mut sim = match base {
        Some(mut b) => {
            if let Some(k) = kind {
                b.scenario = k;
            }
            b
        }
        None => SimConfig::for_scenario(kind.unwrap_or(DEFAULT_SCENARIO)),
    };
    if let Some(s) = scene {
        sim.set_scene(s);
    }
    sim
}

/// Why a config file could not be read, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigFileError {
    /// The file could not be read.
    #[error("cannot read config file {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a valid config (TOML syntax, an unknown or mistyped field, a bad
    /// value, a scene file it names).
    #[error("{}: {source}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field error (`(toml)` for one the TOML parser found).
        #[source]
        source: ConfigError,
    },
}

/// Parses `text` as a config of type `T` (strict: unknown fields are errors); a TOML
/// error is a [`ConfigError`] on field `(toml)`.
fn parse_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::new("(toml)", "", e.to_string().trim()))
}

/// A training config from TOML text, a relative `sim.scene.file` read from folder `dir`
/// (the config file's folder; the working directory when `None`) and a relative
/// `init_from` made relative to it too. Not validated: the options a front end lays over
/// it come first ([`crate::TrainOptions::resolve`]).
pub fn parse_train_config(text: &str, dir: Option<&Path>) -> Result<TrainConfig, ConfigError> {
    let mut cfg: TrainConfig = parse_toml(text)?;
    cfg.sim
        .resolve_scene_file(dir)
        .map_err(|e| e.within("sim"))?;
    if let (Some(from), Some(dir)) = (&cfg.init_from, dir) {
        if Path::new(from).is_relative() && !from.trim().is_empty() {
            cfg.init_from = Some(dir.join(from).display().to_string());
        }
    }
    Ok(cfg)
}

/// A simulator config from TOML text, a relative `scene.file` read from folder `dir`.
pub fn parse_sim_config(text: &str, dir: Option<&Path>) -> Result<SimConfig, ConfigError> {
    let mut cfg: SimConfig = parse_toml(text)?;
    cfg.resolve_scene_file(dir)?;
    Ok(cfg)
}

fn read_file(path: &Path) -> Result<String, ConfigFileError> {
    std::fs::read_to_string(path).map_err(|source| ConfigFileError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads training config file `path` ([`parse_train_config`] from its folder).
pub fn read_train_config(path: &Path) -> Result<TrainConfig, ConfigFileError> {
    parse_train_config(&read_file(path)?, path.parent()).map_err(|source| {
        ConfigFileError::Invalid {
            path: path.to_path_buf(),
            source,
        }
    })
}

/// Reads simulator config file `path` ([`parse_sim_config`] from its folder).
pub fn read_sim_config(path: &Path) -> Result<SimConfig, ConfigFileError> {
    parse_sim_config(&read_file(path)?, path.parent()).map_err(|source| ConfigFileError::Invalid {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_scene() -> Scene {
        toml::from_str(
            "name = \"box\"\n[arena]\nsize = [20.0, 20.0]\n[[obstacles]]\nkind = \"circle\"\ncenter = [0.0, 0.0]\nradius = 1.0\n",
        )
        .unwrap()
    }

    #[test]
    fn a_relative_init_from_in_a_config_file_is_read_from_its_folder() {
        let rel = parse_train_config("init_from = \"runs/x\"\n", Some(Path::new("cfgs"))).unwrap();
        assert_eq!(rel.init_from.as_deref(), Some("cfgs/runs/x"));
        let abs = parse_train_config("init_from = \"/r/x\"\n", Some(Path::new("cfgs"))).unwrap();
        assert_eq!(abs.init_from.as_deref(), Some("/r/x"));
        let here = parse_train_config("init_from = \"runs/x\"\n", None).unwrap();
        assert_eq!(here.init_from.as_deref(), Some("runs/x"));
    }

    #[test]
    fn a_request_naming_nothing_gets_the_one_default() {
        let sim = resolve_world(None, None, None).unwrap();
        assert_eq!(sim, SimConfig::for_scenario(DEFAULT_SCENARIO));
    }

    #[test]
    fn scenario_names_are_case_insensitive() {
        let lower = resolve_world(None, Some("city"), None).unwrap();
        assert_eq!(resolve_world(None, Some("CiTy"), None).unwrap(), lower);
    }

    #[test]
    fn a_scene_with_another_scenario_is_refused_and_with_scene_accepted() {
        let e = resolve_world(None, Some("b"), Some(small_scene())).unwrap_err();
        assert_eq!(
            (e.field.as_str(), e.reason.as_str()),
            ("scenario", SCENE_CONFLICT)
        );
        let sim = resolve_world(None, Some("Scene"), Some(small_scene())).unwrap();
        assert_eq!(sim, SimConfig::for_scene(small_scene()));
        assert_eq!(resolve_world(None, None, Some(small_scene())).unwrap(), sim);
    }

    #[test]
    fn over_a_base_only_the_kind_and_the_world_change() {
        let mut base = SimConfig::for_scenario(ScenarioKind::A);
        base.sensor.rays = 9;
        let sim = resolve_world(Some(base.clone()), Some("b"), None).unwrap();
        assert_eq!((sim.scenario, sim.sensor.rays), (ScenarioKind::B, 9));
        assert_eq!(sim.arena, base.arena);
        let sim = resolve_world(Some(base), None, Some(small_scene())).unwrap();
        assert_eq!((sim.scenario, sim.sensor.rays), (ScenarioKind::Scene, 9));
    }

    #[test]
    fn a_bad_file_names_the_file_and_the_field() {
        let dir = std::env::temp_dir().join(format!("reppo-world-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, "[sensor]\nrayz = 3\n").unwrap();
        let e = read_sim_config(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains("rayz"), "{e}");
        let missing = dir.join("missing.toml");
        let e = read_train_config(&missing).unwrap_err().to_string();
        assert!(e.starts_with("cannot read config file") && e.contains("missing.toml"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
