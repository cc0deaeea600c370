//! City blocks (issue 25's procedural generators): the arena split by a grid of streets
//! into square blocks, each block holding building footprints of random sizes, slightly
//! turned from the street grid, scattered with a least free gap between any two and from
//! the block's edge (`scatter`). The streets stay free and every two buildings are a gap
//! apart, so every target is reachable.

use super::scatter::{check_scattered, scatter};
use super::{World, WorldParam};
use crate::config::SimConfig;
use crate::error::ConfigError;
use crate::geometry::{Shape, Vec2};
use crate::layout::{Layout, LayoutError};
use crate::rng::{uniform, SimRng};

/// The city-blocks world: blocks of about `world.block` metres between streets of about
/// `world.street` metres in an `arena.size` square.
#[derive(Debug)]
pub struct Blocks;

static PARAMS: [WorldParam; 7] = [
    WorldParam {
        name: "block",
        default: 14.0,
        low: 4.0,
        high: 500.0,
        doc: "block side, metres (the leftover width is shared among the streets)",
    },
    WorldParam {
        name: "street",
        default: 4.0,
        low: 1.0,
        high: 100.0,
        doc: "street width, metres (at least; streets also run along the walls)",
    },
    WorldParam {
        name: "density",
        default: 3.0,
        low: 0.0,
        high: 20.0,
        doc: "footprints per 100 square metres of block (fewer when they cannot all be placed)",
    },
    WorldParam {
        name: "min_size",
        default: 2.0,
        low: 0.5,
        high: 200.0,
        doc: "shortest footprint side, metres",
    },
    WorldParam {
        name: "max_size",
        default: 5.0,
        low: 0.5,
        high: 200.0,
        doc: "longest footprint side, metres",
    },
    WorldParam {
        name: "turn_deg",
        default: 10.0,
        low: 0.0,
        high: 90.0,
        doc: "largest turn of a footprint from the street grid, degrees",
    },
    WorldParam {
        name: "gap",
        default: 1.0,
        low: 0.0,
        high: 50.0,
        doc: "least free distance between two footprints' bounding circles and from the block's edge, metres",
    },
];

/// Blocks per side and the street width that shares out the leftover.
fn grid(cfg: &SimConfig, side: f32) -> (usize, f32) {
    let (block, street) = (cfg.world_param("block"), cfg.world_param("street"));
    let n = ((side - street) / (block + street)).floor().max(0.0) as usize;
    let street = if n == 0 {
        side
    } else {
        (side - n as f32 * block) / (n + 1) as f32
    };
    (n, street)
}

impl World for Blocks {
    fn name(&self) -> &'static str {
        "blocks"
    }
    fn label(&self) -> &'static str {
        "Blocks"
    }
    fn title(&self) -> &'static str {
        "the city blocks"
    }
    fn summary(&self) -> &'static str {
        "building footprints of random sizes in blocks between streets (a procedural generator, [world] block, street, density, min_size, max_size, turn_deg, gap)"
    }
    fn side(&self, cfg: &SimConfig) -> f32 {
        cfg.arena.size
    }
    fn params(&self) -> &'static [WorldParam] {
        &PARAMS
    }
    fn check(&self, cfg: &SimConfig) -> Result<(), ConfigError> {
        check_scattered(cfg, "min_size", "max_size", "footprints")?;
        let (n, _) = grid(cfg, cfg.arena.size);
        if n == 0 {
            return Err(ConfigError::new(
                "world.block",
                cfg.world_param("block"),
                format!(
                    "no block of this side fits in arena.size {} with streets of world.street {}",
                    cfg.arena.size,
                    cfg.world_param("street")
                ),
            ));
        }
        Ok(())
    }
    fn draw(
        &self,
        cfg: &SimConfig,
        layout: &mut Layout,
        rng: &mut SimRng,
    ) -> Result<(), LayoutError> {
        let h = layout.half_size;
        let (n, street) = grid(cfg, 2.0 * h);
        let block = cfg.world_param("block");
        let want = (cfg.world_param("density") * block * block / 100.0).round() as usize;
        let (lo, hi) = (cfg.world_param("min_size"), cfg.world_param("max_size"));
        let turn = cfg.world_param("turn_deg").to_radians();
        let gap = cfg.world_param("gap");
        let max_bound = hi * std::f32::consts::FRAC_1_SQRT_2;
        for bj in 0..n {
            for bi in 0..n {
                let corner = |k: usize| -h + street + k as f32 * (block + street);
                let centre = Vec2::new(corner(bi) + 0.5 * block, corner(bj) + 0.5 * block);
                let footprints = scatter(0.5 * block, want, gap, max_bound, rng, |rng| {
                    let half = Vec2::new(0.5 * uniform(rng, lo, hi), 0.5 * uniform(rng, lo, hi));
                    let yaw = uniform(rng, -turn, turn);
                    ((half, yaw), half.length())
                });
                for (c, (half, yaw)) in footprints {
                    layout.shapes.push(Shape::Box {
                        center: centre + c,
                        half,
                        yaw,
                    });
                }
            }
        }
        Ok(())
    }
    fn infeasible(&self, cfg: &SimConfig) -> ConfigError {
        ConfigError::new(
            "world.density",
            cfg.world_param("density"),
            format!(
                "no start and target {} m apart with {} m clearance could be placed among the blocks (spawn.*, world.street)",
                cfg.spawn.min_distance, cfg.spawn.clearance
            ),
        )
    }
}
