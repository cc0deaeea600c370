//! Shared CLI helpers: config loading with flag overrides, mapping library errors to the
//! flags that caused them, the stop-on-signal flag.

use anyhow::{Context, Result};
use reppo_sim::{ConfigError, SimConfig};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Loads the simulator config of `--config`, `--scenario` and `--scene` by the rule every
/// front end shares ([`reppo_run::world`]): the TOML file `config` (strict; a relative
/// `scene.file` is read from its folder) or the defaults, the scenario and the scene over
/// it. The result is checked for feasibility.
pub fn load_sim_config(
    config: Option<&Path>,
    scenario: Option<&str>,
    scene: Option<&Path>,
) -> Result<SimConfig> {
    let flags = [("scenario", "--scenario")];
    let kind = reppo_run::world::requested_scenario(scenario, scene.is_some())
        .map_err(|e| flag_error(e, &flags))?;
    let base = config.map(reppo_run::world::read_sim_config).transpose()?;
    let scene = scene
        .map(reppo_sim::Scene::load)
        .transpose()
        .map_err(scene_flag_error)?;
    let cfg = reppo_run::resolve_world_kind(base, kind, scene);
    match config {
        Some(path) => cfg
            .check_feasible()
            .with_context(|| format!("in {}", path.display()))?,
        None => cfg.check_feasible()?,
    }
    Ok(cfg)
}

/// A scene-file error told in terms of `--scene` when it is about the file itself.
pub fn scene_flag_error(e: ConfigError) -> anyhow::Error {
    let option = reppo_run::option_of(&e.field).filter(|o| *o == "scene");
    option_flag_error(e, option)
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

/// An error in the mixture file of `--worlds` (its field is the mixture's,
/// `worlds.<name>.<field>`, and the reason names the file), told as the flag's.
pub fn worlds_flag_error(e: ConfigError) -> anyhow::Error {
    anyhow::Error::new(e).context("invalid --worlds")
}

/// Whether a config error's field lies in a mixture of worlds.
pub fn is_mixture_field(field: &str) -> bool {
    field == "worlds"
        || field.starts_with("worlds.")
        || field.starts_with("worlds[")
        || field == "state.position_scale"
}

/// A grid setting's error in terms of its flag.
pub fn grid_flag_error(e: ConfigError) -> anyhow::Error {
    let option = reppo_lab::options::grid_option_of(&e.field);
    option_flag_error(e, option)
}
