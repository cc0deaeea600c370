//! `b3d`: Scenario B at free altitude (the paper's first future work).

use super::pillars::{check_pillars_fit, draw_pillars, pillars_infeasible};
use super::{ScenarioKind, World};
use crate::config::{SimConfig, SpaceConfig};
use crate::error::ConfigError;
use crate::layout::{Layout, LayoutError};
use crate::rng::SimRng;

/// Scenario B's pillars raised to random heights under a ceiling (`[space]`); the UAV
/// climbs and descends.
#[derive(Debug)]
pub struct B3d;

impl World for B3d {
    fn name(&self) -> &'static str {
        "b3d"
    }
    fn label(&self) -> &'static str {
        "B3D"
    }
    fn title(&self) -> &'static str {
        "Scenario B in 3D"
    }
    fn summary(&self) -> &'static str {
        "Scenario B at free altitude: pillars of random heights under a ceiling"
    }
    fn stable_id(&self) -> u64 {
        4
    }
    fn free_altitude(&self) -> bool {
        true
    }
    fn footprint(&self) -> Option<ScenarioKind> {
        Some(ScenarioKind::B)
    }
    fn side(&self, cfg: &SimConfig) -> f32 {
        cfg.arena.size
    }
    fn check(&self, cfg: &SimConfig) -> Result<(), ConfigError> {
        check_pillars_fit(cfg)
    }
    fn draw(
        &self,
        cfg: &SimConfig,
        layout: &mut Layout,
        rng: &mut SimRng,
    ) -> Result<(), LayoutError> {
        draw_pillars(cfg, layout, rng)
    }
    fn infeasible(&self, cfg: &SimConfig) -> ConfigError {
        pillars_infeasible(cfg)
    }
    fn feasible_first(&self) -> Option<ScenarioKind> {
        Some(ScenarioKind::A)
    }
    fn box_heights(&self, space: &SpaceConfig) -> (f32, f32) {
        (space.pillar_min_height, space.pillar_max_height)
    }
}
