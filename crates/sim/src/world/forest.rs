//! A forest (issue 25's procedural generators): round trunks scattered at a given density
//! with radii in a range, every trunk at least `world.gap` from every other and from the
//! walls. With that gap wider than the UAV, the grown obstacles never touch each other or
//! the walls, so the free space is connected and every target is reachable.

use super::scatter::{check_scattered, scatter};
use super::{World, WorldParam};
use crate::config::SimConfig;
use crate::error::ConfigError;
use crate::geometry::Shape;
use crate::layout::{Layout, LayoutError};
use crate::rng::{uniform, SimRng};

/// The forest world: trunks at `world.density` per 100 m^2 in an `arena.size` square.
#[derive(Debug)]
pub struct Forest;

static PARAMS: [WorldParam; 4] = [
    WorldParam {
        name: "density",
        default: 1.5,
        low: 0.0,
        high: 20.0,
        doc: "trunks per 100 square metres (fewer when they cannot all be placed)",
    },
    WorldParam {
        name: "min_radius",
        default: 0.3,
        low: 0.05,
        high: 10.0,
        doc: "smallest trunk radius, metres",
    },
    WorldParam {
        name: "max_radius",
        default: 1.0,
        low: 0.05,
        high: 10.0,
        doc: "largest trunk radius, metres",
    },
    WorldParam {
        name: "gap",
        default: 1.2,
        low: 0.0,
        high: 50.0,
        doc: "least free distance between two trunks and between a trunk and a wall, metres",
    },
];

impl World for Forest {
    fn name(&self) -> &'static str {
        "forest"
    }
    fn label(&self) -> &'static str {
        "Forest"
    }
    fn title(&self) -> &'static str {
        "the forest"
    }
    fn summary(&self) -> &'static str {
        "round trunks scattered at a density (a procedural generator, [world] density, min_radius, max_radius, gap)"
    }
    fn side(&self, cfg: &SimConfig) -> f32 {
        cfg.arena.size
    }
    fn params(&self) -> &'static [WorldParam] {
        &PARAMS
    }
    fn check(&self, cfg: &SimConfig) -> Result<(), ConfigError> {
        check_scattered(cfg, "min_radius", "max_radius", "trunks")
    }
    fn draw(
        &self,
        cfg: &SimConfig,
        layout: &mut Layout,
        rng: &mut SimRng,
    ) -> Result<(), LayoutError> {
        let side = 2.0 * layout.half_size;
        let want = (cfg.world_param("density") * side * side / 100.0).round() as usize;
        let (lo, hi) = (cfg.world_param("min_radius"), cfg.world_param("max_radius"));
        let gap = cfg.world_param("gap");
        let trunks = scatter(layout.half_size, want, gap, hi, rng, |rng| {
            let r = uniform(rng, lo, hi);
            (r, r)
        });
        for (center, radius) in trunks {
            layout.shapes.push(Shape::Circle { center, radius });
        }
        Ok(())
    }
    fn infeasible(&self, cfg: &SimConfig) -> ConfigError {
        ConfigError::new(
            "world.density",
            cfg.world_param("density"),
            format!(
                "no start and target {} m apart with {} m clearance could be placed among the trunks (spawn.*, world.gap)",
                cfg.spawn.min_distance, cfg.spawn.clearance
            ),
        )
    }
}
