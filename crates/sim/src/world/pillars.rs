//! Scenario B: the walled square with random cuboid pillars (paper section 4.1).

use super::{ScenarioKind, World};
use crate::config::SimConfig;
use crate::error::{count, ordered, within, ConfigError};
use crate::geometry::{Shape, Vec2};
use crate::layout::{rng_count, Layout, LayoutError};
use crate::rng::{uniform, SimRng};
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// The paper's Scenario B: arena A plus `pillars.min_count..=max_count` cuboid pillars
/// of random sides and yaw, anywhere their bounding circle fits inside the walls.
#[derive(Debug)]
pub struct ScenarioB;

impl World for ScenarioB {
    fn name(&self) -> &'static str {
        "b"
    }
    fn label(&self) -> &'static str {
        "B"
    }
    fn title(&self) -> &'static str {
        "Scenario B"
    }
    fn summary(&self) -> &'static str {
        "arena A plus random cuboid pillars (the paper's Scenario B)"
    }
    fn stable_id(&self) -> u64 {
        1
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
}

/// The largest pillar's bounding circle must fit in the arena (the layout generator
/// refuses one that does not); checked without drawing a layout.
pub(super) fn check_pillars_fit(cfg: &SimConfig) -> Result<(), ConfigError> {
    let p = &cfg.pillars;
    let largest = p.max_side * std::f32::consts::FRAC_1_SQRT_2;
    if largest >= 0.5 * cfg.arena.size {
        return Err(ConfigError::new(
            "pillars.max_side",
            p.max_side,
            format!("a pillar of bounding radius {largest:.2} m does not fit in the arena"),
        ));
    }
    Ok(())
}

pub(super) fn pillars_infeasible(cfg: &SimConfig) -> ConfigError {
    ConfigError::new(
        "pillars.max_count",
        cfg.pillars.max_count,
        "pillars leave no room for a start and a target under the spawn rules (see also pillars.max_side, spawn.clearance)",
    )
}

/// Draws B's pillars into `layout` (its `half_size` set).
pub(super) fn draw_pillars(
    cfg: &SimConfig,
    layout: &mut Layout,
    rng: &mut SimRng,
) -> Result<(), LayoutError> {
    let p = &cfg.pillars;
    let count = rng_count(rng, p.min_count, p.max_count);
    let h = layout.half_size;
    for _ in 0..count {
        let half = Vec2::new(
            0.5 * uniform(rng, p.min_side, p.max_side),
            0.5 * uniform(rng, p.min_side, p.max_side),
        );
        let yaw = uniform(rng, -PI, PI);
        let bound = half.length();
        if h - bound <= -h + bound {
            return Err(LayoutError::PillarTooLarge(bound));
        }
        let center = Vec2::new(
            uniform(rng, -h + bound, h - bound),
            uniform(rng, -h + bound, h - bound),
        );
        layout.shapes.push(Shape::Box { center, half, yaw });
    }
    Ok(())
}

/// The random cuboid pillars of Scenario B.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PillarConfig {
    /// Fewest pillars per layout.
    pub min_count: u32,
    /// Most pillars per layout.
    pub max_count: u32,
    /// Shortest pillar side, metres.
    pub min_side: f32,
    /// Longest pillar side, metres.
    pub max_side: f32,
}

impl Default for PillarConfig {
    fn default() -> Self {
        Self {
            min_count: 4,
            max_count: 8,
            min_side: 1.5,
            max_side: 4.0,
        }
    }
}

impl PillarConfig {
    /// Checks `[pillars]`, naming the field (every config's, whatever its world).
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        let p = self;
        count("pillars.max_count", p.max_count, 0, 1000)?;
        if p.min_count > p.max_count {
            return Err(ConfigError::new(
                "pillars.min_count",
                p.min_count,
                format!("must be <= pillars.max_count ({})", p.max_count),
            ));
        }
        within("pillars.min_side", p.min_side, 0.0, true, 500.0)?;
        within("pillars.max_side", p.max_side, 0.0, true, 500.0)?;
        ordered(
            "pillars.min_side",
            p.min_side,
            "pillars.max_side",
            p.max_side,
        )?;
        Ok(())
    }
}
