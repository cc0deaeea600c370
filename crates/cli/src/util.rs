//! Shared CLI helpers: config loading with flag overrides, output paths.

use anyhow::{bail, Context, Result};
use reppo_sim::{ScenarioKind, SimConfig};
use std::path::Path;

/// Loads the simulator config: the defaults of `scenario` (or of Scenario A), or the
/// TOML file `config` (strict: unknown fields are errors) with `scenario` overriding
/// its `scenario` field. The result is validated.
pub fn load_sim_config(config: Option<&Path>, scenario: Option<&str>) -> Result<SimConfig> {
    let mut cfg = match config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read config file {}", path.display()))?;
            let cfg: SimConfig = toml::from_str(&text)
                .map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.to_string().trim()))?;
            cfg
        }
        None => SimConfig::for_scenario(ScenarioKind::A),
    };
    if let Some(s) = scenario {
        let kind = ScenarioKind::parse(s)?;
        if config.is_none() {
            cfg = SimConfig::for_scenario(kind);
        } else {
            cfg.scenario = kind;
        }
    }
    match config {
        Some(path) => cfg
            .validate()
            .with_context(|| format!("in {}", path.display()))?,
        None => cfg.validate()?,
    }
    Ok(cfg)
}

/// Fails unless the directory that will hold `out` exists (so a typo does not write
/// somewhere unexpected); creates nothing.
pub fn check_parent(out: &Path) -> Result<()> {
    if let Some(p) = out.parent() {
        if !p.as_os_str().is_empty() && !p.is_dir() {
            bail!("output directory {} does not exist", p.display());
        }
    }
    Ok(())
}
