//! `city3d`: the City at free altitude.

use super::city::{city_infeasible, draw_city};
use super::{ScenarioKind, World};
use crate::config::SimConfig;
use crate::error::ConfigError;
use crate::layout::{Layout, LayoutError};
use crate::rng::SimRng;

/// The City's buildings raised to random heights, its trees as trunk and canopy, under
/// a ceiling (`[space]`).
#[derive(Debug)]
pub struct City3d;

impl World for City3d {
    fn name(&self) -> &'static str {
        "city3d"
    }
    fn label(&self) -> &'static str {
        "City3D"
    }
    fn title(&self) -> &'static str {
        "the City in 3D"
    }
    fn summary(&self) -> &'static str {
        "the City at free altitude: buildings of random heights, trees as trunk and canopy"
    }
    fn stable_id(&self) -> u64 {
        5
    }
    fn free_altitude(&self) -> bool {
        true
    }
    fn footprint(&self) -> Option<ScenarioKind> {
        Some(ScenarioKind::City)
    }
    fn side(&self, cfg: &SimConfig) -> f32 {
        cfg.city.size
    }
    fn draw(
        &self,
        cfg: &SimConfig,
        layout: &mut Layout,
        rng: &mut SimRng,
    ) -> Result<(), LayoutError> {
        draw_city(cfg, layout, rng);
        Ok(())
    }
    fn max_target_distance(&self, cfg: &SimConfig) -> f32 {
        cfg.city.max_target_distance
    }
    fn infeasible(&self, cfg: &SimConfig) -> ConfigError {
        city_infeasible(cfg)
    }
}
