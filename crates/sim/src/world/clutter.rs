//! Clutter (issue 25's procedural generators): a mix of turned boxes and round pillars of
//! random sizes scattered at a density, every object's bounding circle at least
//! `world.gap` from every other and from the walls, so every target is reachable (see
//! `scatter`).

use super::scatter::{check_scattered, scatter};
use super::{World, WorldParam};
use crate::config::{ConfigError, SimConfig};
use crate::geometry::{Shape, Vec2};
use crate::layout::{Layout, LayoutError};
use crate::rng::{uniform, SimRng};

/// The clutter world: `world.density` objects per 100 m^2 in an `arena.size` square.
#[derive(Debug)]
pub struct Clutter;

static PARAMS: [WorldParam; 5] = [
    WorldParam {
        name: "density",
        default: 1.0,
        low: 0.0,
        high: 20.0,
        doc: "objects per 100 square metres (fewer when they cannot all be placed)",
    },
    WorldParam {
        name: "min_size",
        default: 1.0,
        low: 0.1,
        high: 50.0,
        doc: "smallest object, metres (a box's side, a pillar's diameter)",
    },
    WorldParam {
        name: "max_size",
        default: 4.0,
        low: 0.1,
        high: 50.0,
        doc: "largest object, metres",
    },
    WorldParam {
        name: "box_share",
        default: 0.6,
        low: 0.0,
        high: 1.0,
        doc: "chance that an object is a turned box rather than a round pillar",
    },
    WorldParam {
        name: "gap",
        default: 1.2,
        low: 0.0,
        high: 50.0,
        doc: "least free distance between two objects' bounding circles and from the walls, metres",
    },
];

impl World for Clutter {
    fn name(&self) -> &'static str {
        "clutter"
    }
    fn label(&self) -> &'static str {
        "Clutter"
    }
    fn title(&self) -> &'static str {
        "the clutter"
    }
    fn summary(&self) -> &'static str {
        "turned boxes and round pillars of mixed sizes (a procedural generator, [world] density, min_size, max_size, box_share, gap)"
    }
    fn side(&self, cfg: &SimConfig) -> f32 {
        cfg.arena.size
    }
    fn params(&self) -> &'static [WorldParam] {
        &PARAMS
    }
    fn check(&self, cfg: &SimConfig) -> Result<(), ConfigError> {
        check_scattered(cfg, "min_size", "max_size", "objects")
    }
    fn draw(
        &self,
        cfg: &SimConfig,
        layout: &mut Layout,
        rng: &mut SimRng,
    ) -> Result<(), LayoutError> {
        let side = 2.0 * layout.half_size;
        let want = (cfg.world_param("density") * side * side / 100.0).round() as usize;
        let (lo, hi) = (cfg.world_param("min_size"), cfg.world_param("max_size"));
        let boxes = cfg.world_param("box_share");
        let gap = cfg.world_param("gap");
        // The largest bounding radius: a box of side `hi` by `hi`.
        let max_bound = hi * std::f32::consts::FRAC_1_SQRT_2;
        let objects = scatter(layout.half_size, want, gap, max_bound, rng, |rng| {
            if uniform(rng, 0.0, 1.0) < boxes {
                let half = Vec2::new(0.5 * uniform(rng, lo, hi), 0.5 * uniform(rng, lo, hi));
                let yaw = uniform(rng, -std::f32::consts::PI, std::f32::consts::PI);
                (
                    Shape::Box {
                        center: Vec2::default(),
                        half,
                        yaw,
                    },
                    half.length(),
                )
            } else {
                let radius = 0.5 * uniform(rng, lo, hi);
                (
                    Shape::Circle {
                        center: Vec2::default(),
                        radius,
                    },
                    radius,
                )
            }
        });
        for (c, shape) in objects {
            layout.shapes.push(match shape {
                Shape::Box { half, yaw, .. } => Shape::Box {
                    center: c,
                    half,
                    yaw,
                },
                Shape::Circle { radius, .. } => Shape::Circle { center: c, radius },
                other => other,
            });
        }
        Ok(())
    }
    fn infeasible(&self, cfg: &SimConfig) -> ConfigError {
        ConfigError::new(
            "world.density",
            cfg.world_param("density"),
            format!(
                "no start and target {} m apart with {} m clearance could be placed in the clutter (spawn.*, world.gap)",
                cfg.spawn.min_distance, cfg.spawn.clearance
            ),
        )
    }
}
