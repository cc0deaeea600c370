//! A mixture file (`reppo train --worlds mix.toml`, `reppo.train(worlds=...)`): the
//! weighted list of worlds a run trains in ([`reppo_sim::WorldMix`]), each made by the one
//! rule of [`crate::world`] (a config file, a scenario, a scene) with sections laid over.
//!
//! ```toml
//! name = "generalist"          # names the runs (default: the file's stem)
//! [state]                      # any config section here applies to every world first
//! position_scale = 60.0        # one state scale for worlds of different sizes
//!
//! [[worlds]]
//! name = "b-far"               # default: the world's file label (`b`, `maze`, ...)
//! scenario = "b"               # or `scene = "file.toml"`, or `config = "sim.toml"`
//! weight = 2.0                 # default 1
//! spawn = { min_distance = 25.0 }   # its own sections, over the shared ones
//!
//! [[worlds]]
//! scenario = "forest"
//! world = { density = 0.06 }
//!
//! [curriculum]                 # optional: training draws more of what it fails
//! floor = 0.25                 # (reppo_sim::Curriculum; defaults shown)
//! window = 200
//! ```
//!
//! Paths are read relative to the mixture file's folder. Every error names the file and
//! the field (`worlds.<name>.<field>`, or `worlds[<i>].<field>` before a name is known).

use crate::world::{parse_sim_config, resolve_world};
use reppo_sim::{ConfigError, Curriculum, MixEntry, Scene, SimConfig, WorldMix};
use std::path::{Path, PathBuf};

/// Why a mixture file could not be read, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum MixtureFileError {
    /// The file could not be read.
    #[error("cannot read mixture file {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a valid mixture.
    #[error("mixture file {}: {source}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field error.
        #[source]
        source: ConfigError,
    },
}

/// Reads, builds and checks (feasibility included) the mixture file at `path`.
pub fn read_mixture(path: &Path) -> Result<WorldMix, MixtureFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| MixtureFileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_mixture(&text, &default_name(path), path.parent())
        .and_then(|m| m.check_feasible().map(|()| m))
        .map_err(|source| MixtureFileError::Invalid {
            path: path.to_path_buf(),
            source,
        })
}

/// [`read_mixture`] as a field error on `worlds` (the front ends' option), the file
/// named in the reason; not checked for feasibility.
pub fn load_mixture_option(path: &Path) -> Result<WorldMix, ConfigError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| ConfigError::new("worlds", &shown, format!("cannot read it: {e}")))?;
    parse_mixture(&text, &default_name(path), path.parent()).map_err(|e| ConfigError {
        reason: format!("{} (in mixture file {shown})", e.reason),
        ..e
    })
}

/// A mixture's name when its file gives none: the file's stem.
fn default_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mix".into())
}

/// Builds a mixture from the TOML `text` of a mixture file (named `default_name` unless
/// it says otherwise; relative paths from folder `dir`), validated but not checked for
/// feasibility.
pub fn parse_mixture(
    text: &str,
    default_name: &str,
    dir: Option<&Path>,
) -> Result<WorldMix, ConfigError> {
    let mut top: toml::Table =
        toml::from_str(text).map_err(|e| ConfigError::new("(toml)", "", e.to_string().trim()))?;
    let name = match top.remove("name") {
        None => default_name.to_string(),
        Some(toml::Value::String(s)) => s,
        Some(v) => return Err(ConfigError::new("name", v, "must be a string")),
    };
    let entries = match top.remove("worlds") {
        Some(toml::Value::Array(a)) => a,
        Some(v) => {
            return Err(ConfigError::new(
                "worlds",
                v.type_str(),
                "must be a list of [[worlds]] tables",
            ))
        }
        None => {
            return Err(ConfigError::new(
                "worlds",
                "(missing)",
                "a mixture file lists its worlds as [[worlds]] tables",
            ))
        }
    };
    let curriculum = match top.remove("curriculum") {
        None => None,
        Some(v) => Some(
            v.try_into::<Curriculum>()
                .map_err(|e| ConfigError::new("curriculum", "", e.to_string().trim()))?,
        ),
    };
    // What is left at the top are sections every world gets.
    let shared = top;
    let mut out = Vec::with_capacity(entries.len());
    for (i, v) in entries.into_iter().enumerate() {
        let toml::Value::Table(t) = v else {
            return Err(ConfigError::new(
                &format!("worlds[{i}]"),
                v.type_str(),
                "must be a table",
            ));
        };
        out.push(entry(i, t, &shared, dir)?);
    }
    let mix = WorldMix {
        name,
        entries: out,
        curriculum,
    };
    mix.validate()?;
    Ok(mix)
}

/// One `[[worlds]]` table into its entry.
fn entry(
    i: usize,
    mut t: toml::Table,
    shared: &toml::Table,
    dir: Option<&Path>,
) -> Result<MixEntry, ConfigError> {
    let at = |f: &str| format!("worlds[{i}].{f}");
    let text = |t: &mut toml::Table, key: &str| -> Result<Option<String>, ConfigError> {
        match t.remove(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(ConfigError::new(&at(key), v, "must be a string")),
        }
    };
    let given_name = text(&mut t, "name")?;
    let scenario = text(&mut t, "scenario")?;
    let scene_file = text(&mut t, "scene")?;
    let config_file = text(&mut t, "config")?;
    let weight = match t.remove("weight") {
        None => 1.0,
        Some(toml::Value::Float(w)) => w,
        Some(toml::Value::Integer(w)) => w as f64,
        Some(v) => return Err(ConfigError::new(&at("weight"), v, "must be a number")),
    };
    let path = |p: &str| match dir {
        Some(d) => d.join(p),
        None => PathBuf::from(p),
    };
    let base = match &config_file {
        Some(f) => {
            let p = path(f);
            let text = std::fs::read_to_string(&p).map_err(|e| {
                ConfigError::new(&at("config"), p.display(), format!("cannot read it: {e}"))
            })?;
            Some(parse_sim_config(&text, p.parent()).map_err(|e| {
                ConfigError {
                    reason: format!("{} (in config file {})", e.reason, p.display()),
                    ..e
                }
                .within(&format!("worlds[{i}]"))
            })?)
        }
        None => None,
    };
    let scene = scene_file
        .as_deref()
        .map(|f| Scene::load(&path(f)).map_err(|e| e.within(&format!("worlds[{i}]"))))
        .transpose()?;
    let sim = resolve_world(base, scenario.as_deref(), scene)
        .map_err(|e| e.within(&format!("worlds[{i}]")))?;
    let label = given_name.clone().unwrap_or_else(|| sim.world_label());
    let sim = overlay(sim, shared, &t).map_err(|e| e.within(&format!("worlds.{label}")))?;
    Ok(MixEntry {
        name: given_name.unwrap_or_else(|| sim.world_label()),
        weight,
        sim,
    })
}

/// `sim` with the `shared` sections, then the entry's own, laid over it (tables merge
/// key by key; anything else replaces). Unknown sections or fields are errors.
fn overlay(
    sim: SimConfig,
    shared: &toml::Table,
    own: &toml::Table,
) -> Result<SimConfig, ConfigError> {
    if shared.is_empty() && own.is_empty() {
        return Ok(sim);
    }
    if let Some(key) = ["scenario", "scene"]
        .into_iter()
        .find(|k| shared.contains_key(*k))
    {
        return Err(ConfigError::new(
            key,
            "(shared)",
            "each world names its own in its [[worlds]] table",
        ));
    }
    let mut table = toml::Table::try_from(&sim).expect("SimConfig serialises to a table");
    merge(&mut table, shared);
    merge(&mut table, own);
    table
        .try_into::<SimConfig>()
        .map_err(|e| ConfigError::new("(toml)", "", e.to_string().trim()))
}

fn merge(into: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (into.get_mut(k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            _ => {
                into.insert(k.clone(), v.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use reppo_sim::ScenarioKind;

    #[test]
    fn entries_take_the_shared_sections_then_their_own() {
        let mix = parse_mixture(
            r#"
            [state]
            position_scale = 60.0
            [spawn]
            min_distance = 8.0

            [[worlds]]
            name = "b-far"
            scenario = "b"
            weight = 2
            spawn = { min_distance = 25.0 }

            [[worlds]]
            scenario = "forest"
            world = { density = 0.05 }
            "#,
            "mix",
            None,
        )
        .unwrap();
        assert_eq!(mix.name, "mix");
        let (far, forest) = (&mix.entries[0], &mix.entries[1]);
        assert_eq!((far.name.as_str(), far.weight), ("b-far", 2.0));
        assert_eq!(far.sim.scenario, ScenarioKind::B);
        assert_eq!(far.sim.spawn.min_distance, 25.0);
        assert_eq!(far.sim.state.position_scale, Some(60.0));
        assert_eq!((forest.name.as_str(), forest.weight), ("forest", 1.0));
        assert_eq!(forest.sim.spawn.min_distance, 8.0);
        assert_eq!(forest.sim.world_param("density"), 0.05);
        // The rest of a world's config is its scenario's defaults.
        let mut want = SimConfig::for_scenario(ScenarioKind::B);
        want.spawn.min_distance = 25.0;
        want.state.position_scale = Some(60.0);
        assert_eq!(far.sim, want);
    }

    #[test]
    fn bad_mixtures_name_the_field() {
        let err = |text: &str| parse_mixture(text, "m", None).unwrap_err();
        assert_eq!(err("name = \"x\"").field, "worlds");
        assert_eq!(
            err("[[worlds]]\nscenario = \"nowhere\"").field,
            "worlds[0].scenario"
        );
        let e = err("[[worlds]]\nscenario = \"b\"\nspawn = { min_distnce = 3.0 }");
        assert!(
            e.field.starts_with("worlds.b.") && e.reason.contains("min_distnce"),
            "{e}"
        );
        let e = err("[[worlds]]\nscenario = \"b\"\nweight = \"heavy\"");
        assert_eq!(e.field, "worlds[0].weight");
        let e = err("[[worlds]]\nscenario = \"b\"\nsensor = { rays = 9 }\n[[worlds]]\nscenario = \"a\"\nname = \"a\"");
        assert_eq!(e.field, "worlds.a.sensor", "{e}");
        let e = err("[[worlds]]\nscenario = \"b\"\n[[worlds]]\nscenario = \"city\"");
        assert_eq!(e.field, "state.position_scale", "{e}");
        let e = err("[[worlds]]\nscenario = \"b\"\n[[worlds]]\nscenario = \"b\"");
        assert_eq!(e.field, "worlds.b.name", "{e}");
        let e = err("[[worlds]]\nscenario = \"b\"\nworld = { density = 9.0 }");
        assert!(e.field.starts_with("worlds.b.world"), "{e}");
        let e = err("[[worlds]]\nconfig = \"/no/such/file.toml\"");
        assert_eq!(e.field, "worlds[0].config", "{e}");
        let e = err("scenario = \"b\"\n[[worlds]]\nscenario = \"b\"");
        assert_eq!(e.field, "worlds.b.scenario", "{e}");
    }
}
