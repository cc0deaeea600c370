//! Keyword arguments to [`SimConfig`].
//!
//! Scheme (documented in the package README): a config field `section.field` is the
//! keyword `section_field` (`sensor_rays=15`, `reward_lambda2=0.01`,
//! `episode_max_steps=500`); `layout_seed` is itself. A whole section may also be given
//! as a dict (`sensor={"rays": 15}`). An unknown name is a `TypeError` naming it; a value
//! of the wrong type or one [`SimConfig::validate`] rejects is a `ValueError` naming the
//! field and its keyword.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use reppo_sim::{ConfigError, EnvSpec, ObsMode, ScenarioKind, SimConfig, WorldMix};
use serde_json::{Map, Value};
use std::path::PathBuf;

/// The keyword of a dotted config field (`sensor.rays` -> `sensor_rays`); a field of a
/// scene is keyword `scene`'s, one of a mixture of worlds keyword `worlds`'s.
pub fn keyword_of(field: &str) -> String {
    if field == "scene" || field.starts_with("scene.") {
        return "scene".to_string();
    }
    if field == "worlds" || field.starts_with("worlds.") || field.starts_with("worlds[") {
        return "worlds".to_string();
    }
    field.replacen('.', "_", 1)
}

/// A [`ConfigError`] as a Python `ValueError` naming the field and its keyword.
pub fn config_error(e: &ConfigError) -> PyErr {
    PyValueError::new_err(format!(
        "invalid config field `{}` (keyword `{}`) = {}: {}",
        e.field,
        keyword_of(&e.field),
        e.value,
        e.reason
    ))
}

/// Parses a scenario name (`a`, `b`, `city`, any case) into a `ValueError` on failure.
pub fn scenario(name: &str) -> PyResult<ScenarioKind> {
    ScenarioKind::parse(name).map_err(|e| scenario_error(&e))
}

/// An error of [`reppo_run::world::requested_scenario`] as a Python `ValueError`: an
/// unknown name as `unknown scenario ...`, the scene conflict as a field error; both
/// name keyword `scenario`.
pub fn scenario_error(e: &ConfigError) -> PyErr {
    if e.field == "scenario" && e.reason != reppo_run::SCENE_CONFLICT {
        return PyValueError::new_err(format!(
            "unknown scenario `{}`: {} (keyword `scenario`)",
            e.value, e.reason
        ));
    }
    config_error(e)
}

/// The world an env flies: one simulator config, or a mixture of worlds (keyword
/// `worlds`, a mixture file: docs/WORLDS.md), each episode in the world its seed picks.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one per env, built once
pub enum EnvWorld {
    /// One world.
    One(SimConfig),
    /// A validated, feasible mixture.
    Mix(WorldMix),
}

impl EnvWorld {
    /// The contract of the world (of a mixture: its first world's, with the widest
    /// position bound, [`WorldMix::spec`]).
    pub fn spec(&self, mode: ObsMode) -> EnvSpec {
        match self {
            Self::One(c) => c.spec(mode),
            Self::Mix(m) => m.spec(mode),
        }
    }

    /// The config (of a mixture: its first world's, the one the others match).
    pub fn config(&self) -> &SimConfig {
        match self {
            Self::One(c) => c,
            Self::Mix(m) => m.first(),
        }
    }

    /// The mixture, when it is one.
    pub fn mixture(&self) -> Option<&WorldMix> {
        match self {
            Self::One(_) => None,
            Self::Mix(m) => Some(m),
        }
    }
}

/// The world of an env's request: the mixture file `worlds` when given (then no
/// scenario, scene or config keyword may be), else [`resolve`] of the scenario (the
/// front ends' default when `None`) and the keywords.
pub fn resolve_env(
    scenario: Option<&str>,
    overrides: Option<&Bound<'_, PyDict>>,
    worlds: Option<&Bound<'_, PyAny>>,
) -> PyResult<EnvWorld> {
    let Some(worlds) = worlds.filter(|w| !w.is_none()) else {
        let name = scenario.unwrap_or(reppo_run::DEFAULT_SCENARIO.name());
        return resolve(name, overrides).map(EnvWorld::One);
    };
    let path: PathBuf = worlds.extract().map_err(|_| {
        PyTypeError::new_err("keyword `worlds` takes a mixture file path (docs/WORLDS.md)")
    })?;
    let keywords: Vec<String> = match overrides {
        Some(kw) => kw
            .keys()
            .iter()
            .map(|k| k.extract::<String>())
            .collect::<PyResult<_>>()?,
        None => Vec::new(),
    };
    if scenario.is_some() || keywords.iter().any(|k| k == "scene") {
        return Err(config_error(&ConfigError::new(
            "worlds",
            path.display(),
            "a mixture names its own worlds; give it without a scenario or a scene",
        )));
    }
    if let Some(k) = keywords.first() {
        return Err(PyTypeError::new_err(format!(
            "config keyword `{k}` does not apply to a mixture of worlds (keyword `worlds`): set it in \
             the mixture file, whose top-level sections apply to every world (docs/WORLDS.md)"
        )));
    }
    let shown = path.display().to_string();
    // Every field of a mixture is the mixture file's: the error names keyword `worlds`.
    let err = |e: ConfigError| {
        let file = format!("in mixture file {shown}");
        let reason = if e.reason.contains(&file) {
            e.reason
        } else {
            format!("{} ({file})", e.reason)
        };
        PyValueError::new_err(format!(
            "invalid config field `{}` (keyword `worlds`) = {}: {reason}",
            e.field, e.value
        ))
    };
    let mix = reppo_run::mixture_file::load_mixture_option(&path).map_err(err)?;
    mix.check_feasible().map_err(err)?;
    Ok(EnvWorld::Mix(mix))
}

/// A Python value as JSON (bool, int, float, str, None, dict); `name` is the keyword
/// used in error messages.
pub(crate) fn to_json(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::Null);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract::<bool>()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract::<String>()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut m = Map::new();
        for (k, x) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("keys of `{name}` must be str")))?;
            let sub = format!("{name}[{k:?}]");
            m.insert(k, to_json(&sub, &x)?);
        }
        return Ok(Value::Object(m));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, x) in v.try_iter()?.enumerate() {
            out.push(to_json(&format!("{name}[{i}]"), &x?)?);
        }
        return Ok(Value::Array(out));
    }
    // Python ints and NumPy integers (anything with __index__), then floats.
    if v.is_instance_of::<PyInt>() || v.hasattr("__index__")? {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = v.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return Err(PyValueError::new_err(format!(
            "value of `{name}` is out of range: {v}"
        )));
    }
    if v.is_instance_of::<PyFloat>() || v.hasattr("__float__")? {
        let f: f64 = v.extract()?;
        return serde_json::Number::from_f64(f)
            .map(Value::Number)
            .ok_or_else(|| {
                PyValueError::new_err(format!("value of `{name}` must be finite, got {f}"))
            });
    }
    Err(PyTypeError::new_err(format!(
        "value of `{name}` has unsupported type {}",
        v.get_type().name()?
    )))
}

fn fields_of(section: &Map<String, Value>) -> String {
    section.keys().cloned().collect::<Vec<_>>().join(", ")
}

fn unknown(name: &str, base: &Map<String, Value>) -> PyErr {
    let sections: Vec<&String> = base.keys().filter(|k| base[*k].is_object()).collect();
    // A known section prefix with an unknown field: list that section's fields.
    for s in &sections {
        if let Some(rest) = name.strip_prefix(&format!("{s}_")) {
            let fields = base[*s].as_object().map(fields_of).unwrap_or_default();
            return PyTypeError::new_err(format!(
                "unknown keyword argument `{name}`: `{s}` has no field `{rest}` (fields: {fields})"
            ));
        }
    }
    let secs: Vec<&str> = sections.iter().map(|s| s.as_str()).collect();
    PyTypeError::new_err(format!(
        "unknown keyword argument `{name}`: not an env option and not a config field \
         (config fields are `<section>_<field>`, e.g. `sensor_rays`, or `layout_seed`; \
         sections: {})",
        secs.join(", ")
    ))
}

/// Checks that `cfg` still deserialises after setting `keyword` (its JSON type fits).
fn check_type(cfg: &Value, keyword: &str, field: &str) -> PyResult<()> {
    serde_json::from_value::<SimConfig>(cfg.clone())
        .map(|_| ())
        .map_err(|e| {
            PyValueError::new_err(format!(
                "invalid value for config field `{field}` (keyword `{keyword}`): {e}"
            ))
        })
}

/// The scene of keyword `scene`: a path to a scene file (str or `os.PathLike`) or the
/// scene itself as a dict (the file's schema, `docs/SCENES.md`).
fn scene_of(v: &Bound<'_, PyAny>) -> PyResult<reppo_sim::Scene> {
    if let Ok(d) = v.cast::<PyDict>() {
        let json = to_json("scene", d.as_any())?;
        let scene: reppo_sim::Scene = serde_json::from_value(json)
            .map_err(|e| PyValueError::new_err(format!("invalid scene (keyword `scene`): {e}")))?;
        if scene.file.is_some() {
            return Err(PyValueError::new_err(
                "invalid scene (keyword `scene`): give a path as scene=\"file.toml\", not a dict with `file`",
            ));
        }
        scene.check().map_err(|e| config_error(&e))?;
        return Ok(scene);
    }
    let path: std::path::PathBuf = v
        .extract()
        .map_err(|_| PyTypeError::new_err("keyword `scene` takes a scene file path or a dict"))?;
    reppo_sim::Scene::load(&path).map_err(|e| config_error(&e))
}

/// The validated [`SimConfig`] of `scenario` with `overrides` (the keyword arguments
/// that are config fields, and `scene` for scenario `scene`) applied.
pub fn resolve(scenario_name: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<SimConfig> {
    let scene_value = overrides
        .map(|kw| kw.get_item("scene"))
        .transpose()?
        .flatten();
    // The world by the rule of every front end (`reppo_run::world`, as the CLI's): the
    // scenario parsed once (any case) and checked against a scene before the scene's file
    // is read, then the world of that kind and scene.
    let kind = reppo_run::world::requested_scenario(Some(scenario_name), scene_value.is_some())
        .map_err(|e| scenario_error(&e))?;
    let scene = match scene_value {
        Some(v) => Some(scene_of(&v)?),
        None if kind == Some(ScenarioKind::Scene) => {
            return Err(PyTypeError::new_err(
                "scenario `scene` needs scene=\"file.toml\" or scene={...} (the scene as a dict, docs/SCENES.md)",
            ))
        }
        None => None,
    };
    let mut world = reppo_run::resolve_world_kind(None, kind, scene);
    let kind = world.scenario;
    // The keywords are laid over that world's config below, field by field; the scene is
    // not a keyword section (`scene=` gives it whole), so it is kept aside meanwhile.
    let scene = world.scene.take();
    let mut cfg = serde_json::to_value(world).map_err(|e| PyValueError::new_err(e.to_string()))?;
    // A world with `[world]` numbers (the procedural generators) offers them as a section,
    // so `world_cell=5.0` and `world={"cell": 5.0}` work like any other field.
    // The same for `[noise]`, which is not written when off.
    if cfg.get("noise").is_none() {
        cfg["noise"] = serde_json::to_value(reppo_sim::noise::NoiseConfig::default())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    // And `[state]` (`state_position_scale=30.0`), not written at the paper's scale, and
    // `layouts` (`layouts=100`), not written when unset.
    if cfg.get("state").is_none() {
        cfg["state"] = serde_json::json!({ "position_scale": null });
    }
    if cfg.get("layouts").is_none() {
        cfg["layouts"] = Value::Null;
    }
    // And `[map]` (`map_window=9`, `map={"window": 9}`), off when absent: offered with its
    // defaults, kept only when a keyword sets one of its fields.
    let map_offered = cfg.get("map").is_none_or(Value::is_null);
    if map_offered {
        cfg["map"] = serde_json::to_value(reppo_sim::map::MapObsConfig::default())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    // And `[guide]` (`guide=True`, `guide={"follow": True}`, `guide_margin=0.5`), off when
    // absent: offered with its defaults, kept when `guide=True` or a keyword sets a field.
    let guide_offered = cfg.get("guide").is_none_or(Value::is_null);
    if guide_offered {
        cfg["guide"] = serde_json::to_value(reppo_sim::explore::GuideConfig::default())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        // `follow` is not written while false, `residual_scale` while absent; offered all
        // the same.
        cfg["guide"]["follow"] = Value::Bool(false);
        cfg["guide"]["residual_scale"] = Value::Null;
    }
    let mut guide_switch: Option<bool> = None;
    let params = kind.world().params();
    if !params.is_empty() {
        let defaults = params
            .iter()
            .map(|p| (p.name.to_string(), Value::from(f64::from(p.default))))
            .collect();
        cfg["world"] = Value::Object(defaults);
    }
    // Which keyword set each field: a field given twice (`sensor={"rays": ..}` and
    // `sensor_rays=..`) is an error, not a silent preference.
    let mut set_by: std::collections::BTreeMap<String, String> = Default::default();
    let mut claim = |field: String, keyword: &str| -> PyResult<()> {
        if let Some(first) = set_by.insert(field.clone(), keyword.to_string()) {
            return Err(PyTypeError::new_err(format!(
                "config field `{field}` is given twice: by keyword `{first}` and by keyword `{keyword}`"
            )));
        }
        Ok(())
    };
    if let Some(kw) = overrides {
        for (k, v) in kw.iter() {
            let name: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err("keyword names must be str"))?;
            if name == "scene" {
                continue;
            }
            if name == "guide" {
                if let Ok(on) = v.extract::<bool>() {
                    guide_switch = Some(on);
                    continue;
                }
            }
            let value = to_json(&name, &v)?;
            let root = cfg.as_object_mut().expect("config is an object");
            if name == "scenario" {
                return Err(PyTypeError::new_err(
                    "`scenario` is chosen by the env id or the `scenario` argument, not a config override",
                ));
            }
            match root.get(&name).map(|x| x.is_object()) {
                Some(true) => {
                    // A whole section as a dict.
                    let Value::Object(fields) = value else {
                        return Err(PyTypeError::new_err(format!(
                            "keyword `{name}` is a config section and takes a dict of its fields (fields: {})",
                            fields_of(root[&name].as_object().expect("section"))
                        )));
                    };
                    for (f, fv) in fields {
                        let sec = cfg[&name].as_object_mut().expect("section");
                        if !sec.contains_key(&f) {
                            return Err(PyTypeError::new_err(format!(
                                "unknown config field `{name}.{f}` (in keyword `{name}`; fields: {})",
                                fields_of(sec)
                            )));
                        }
                        sec.insert(f.clone(), fv);
                        claim(format!("{name}.{f}"), &name)?;
                        check_type(&cfg, &name, &format!("{name}.{f}"))?;
                    }
                }
                Some(false) => {
                    cfg[&name] = value;
                    claim(name.clone(), &name)?;
                    check_type(&cfg, &name, &name)?;
                }
                None => {
                    let base = root.clone();
                    let target = base
                        .iter()
                        .filter(|(_, x)| x.is_object())
                        .find_map(|(s, x)| {
                            let f = name.strip_prefix(&format!("{s}_"))?;
                            x.as_object()?
                                .contains_key(f)
                                .then(|| (s.clone(), f.to_string()))
                        });
                    let Some((s, f)) = target else {
                        return Err(unknown(&name, &base));
                    };
                    cfg[&s][&f] = value;
                    claim(format!("{s}.{f}"), &name)?;
                    check_type(&cfg, &name, &format!("{s}.{f}"))?;
                }
            }
        }
    }
    if map_offered && !set_by.keys().any(|f| f.starts_with("map.")) {
        cfg["map"] = Value::Null;
    }
    let guide_fields = set_by.keys().any(|f| f.starts_with("guide."));
    match guide_switch {
        Some(false) if guide_fields => {
            return Err(PyTypeError::new_err(
                "`guide=False` turns the guide off, but a keyword also sets one of its fields",
            ))
        }
        Some(false) => cfg["guide"] = Value::Null,
        Some(true) => {}
        None if guide_offered && !guide_fields => cfg["guide"] = Value::Null,
        None => {}
    }
    let mut cfg: SimConfig =
        serde_json::from_value(cfg).map_err(|e| PyValueError::new_err(e.to_string()))?;
    cfg.scene = scene;
    // Keep only the numbers that differ from the world's defaults, as a config file would.
    cfg.world.retain(|k, v| {
        params
            .iter()
            .find(|p| p.name == k)
            .is_none_or(|p| p.default != *v)
    });
    cfg.check_feasible().map_err(|e| config_error(&e))?;
    Ok(cfg)
}
