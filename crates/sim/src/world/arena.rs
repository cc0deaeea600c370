//! Scenario A: the walled square, nothing inside (paper section 4.1).

use super::World;
use crate::config::SimConfig;
use crate::error::ConfigError;
use crate::layout::{Layout, LayoutError};
use crate::rng::SimRng;

/// The paper's Scenario A: a square arena of side `arena.size` bounded by four walls.
#[derive(Debug)]
pub struct ScenarioA;

impl World for ScenarioA {
    fn name(&self) -> &'static str {
        "a"
    }
    fn label(&self) -> &'static str {
        "A"
    }
    fn title(&self) -> &'static str {
        "Scenario A"
    }
    fn summary(&self) -> &'static str {
        "a walled square arena, nothing inside (the paper's Scenario A)"
    }
    fn stable_id(&self) -> u64 {
        0
    }
    fn side(&self, cfg: &SimConfig) -> f32 {
        cfg.arena.size
    }
    fn draw(&self, _: &SimConfig, _: &mut Layout, _: &mut SimRng) -> Result<(), LayoutError> {
        Ok(())
    }
    fn infeasible(&self, cfg: &SimConfig) -> ConfigError {
        ConfigError::new(
            "arena.size",
            cfg.arena.size,
            format!(
                "too small to place a start and a target {} m apart with {} m clearance (spawn.*)",
                cfg.spawn.min_distance, cfg.spawn.clearance
            ),
        )
    }
    fn paper_budget(&self) -> u64 {
        200_000
    }
}
