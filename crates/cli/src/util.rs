//! Shared CLI helpers: config loading with flag overrides, mapping library errors to the
//! flags that caused them, the stop-on-signal flag.

use anyhow::{Context, Result};
use reppo_sim::{ConfigError, ScenarioKind, SimConfig};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Loads the simulator config: the defaults of `scenario` (or of Scenario A), or the
/// TOML file `config` (strict: unknown fields are errors; a relative `scene.file` is read
/// from its folder) with `scenario` overriding its `scenario` field, then the `scene`
/// file (`--scene`) over either. The result is validated.
pub fn load_sim_config(
    config: Option<&Path>,
    scenario: Option<&str>,
    scene: Option<&Path>,
) -> Result<SimConfig> {
    if let (Some(s), Some(_)) = (scenario, scene) {
        if !s.eq_ignore_ascii_case("scene") {
            anyhow::bail!(
                "give either --scenario or --scene (a scene file sets the scenario to `scene`)"
            );
        }
    }
    let mut cfg = match config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read config file {}", path.display()))?;
            let mut cfg: SimConfig = toml::from_str(&text)
                .map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.to_string().trim()))?;
            cfg.resolve_scene_file(path.parent())
                .with_context(|| format!("in {}", path.display()))?;
            cfg
        }
        None => SimConfig::for_scenario(ScenarioKind::A),
    };
    if let Some(s) = scenario {
        let kind =
            ScenarioKind::parse(s).map_err(|e| flag_error(e, &[("scenario", "--scenario")]))?;
        if config.is_none() {
            cfg = SimConfig::for_scenario(kind);
        } else {
            cfg.scenario = kind;
        }
    }
    if let Some(path) = scene {
        let scene = reppo_sim::Scene::load(path).map_err(scene_flag_error)?;
        cfg.set_scene(scene);
    }
    match config {
        Some(path) => cfg
            .check_feasible()
            .with_context(|| format!("in {}", path.display()))?,
        None => cfg.check_feasible()?,
    }
    Ok(cfg)
}

/// A scene-file error told in terms of `--scene` when it is about the file itself.
fn scene_flag_error(e: ConfigError) -> anyhow::Error {
    let option = reppo_run::option_of(&e.field).filter(|o| *o == "scene");
    option_flag_error(e, option)
}

/// Puts the world of scene file `path` into `sim` (its other settings kept) and
/// validates the result.
pub fn set_scene_file(sim: &mut SimConfig, path: &Path) -> Result<()> {
    let scene = reppo_sim::Scene::load(path).map_err(scene_flag_error)?;
    sim.set_scene(scene);
    sim.check_feasible()?;
    Ok(())
}

/// A config error whose field was set by a flag, told in terms of that flag:
/// `flags` maps config fields to the flags that set them.
pub fn flag_error(e: ConfigError, flags: &[(&str, &str)]) -> anyhow::Error {
    match flags.iter().find(|(field, _)| *field == e.field) {
        Some((_, flag)) => anyhow::anyhow!("invalid {flag} {}: {}", e.value, e.reason),
        None => anyhow::Error::new(e),
    }
}

/// Checks a numeric flag against a range, naming it.
pub fn check_range<T: PartialOrd + std::fmt::Display>(
    flag: &str,
    v: T,
    lo: T,
    hi: T,
) -> Result<()> {
    if v < lo || v > hi {
        anyhow::bail!("invalid {flag} {v}: must be in {lo}..={hi}");
    }
    Ok(())
}

static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The flag set by the first Ctrl-C / SIGTERM / SIGHUP (installed once); a second
/// signal exits at once with status 130.
pub fn stop_flag() -> Arc<AtomicBool> {
    STOP.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = Arc::clone(&flag);
        let _ = ctrlc::set_handler(move || {
            if f.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("\nstopping after the current update (again to quit at once) ...");
        });
        flag
    })
    .clone()
}

/// A config error told in terms of the flag `--<option>` that set its field, when
/// `option` names one (`paper_seeds` is `--paper-seeds`).
pub fn option_flag_error(e: ConfigError, option: Option<&str>) -> anyhow::Error {
    match option {
        Some(o) => anyhow::anyhow!(
            "invalid --{} {}: {}",
            o.replace('_', "-"),
            e.value,
            e.reason
        ),
        None => anyhow::Error::new(e),
    }
}

/// A grid setting's error in terms of its flag.
pub fn grid_flag_error(e: ConfigError) -> anyhow::Error {
    let option = reppo_lab::options::grid_option_of(&e.field);
    option_flag_error(e, option)
}
