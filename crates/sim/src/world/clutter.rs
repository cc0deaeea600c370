//! Clutter (issue 25's procedural generators): a mix of turned boxes, round pillars and
//! (with `world.polygon_share` > 0) star-shaped polygons of random sizes scattered at a
//! density, every object's bounding circle at least
//! `world.gap` from every other and from the walls, so every target is reachable (see
//! `scatter`).

use super::scatter::{check_scattered, scatter};
use super::{World, WorldParam};
use crate::config::SimConfig;
use crate::error::ConfigError;
use crate::geometry::{Shape, Vec2};
use crate::layout::{Layout, LayoutError};
use crate::rng::{uniform, SimRng};

/// The clutter world: `world.density` objects per 100 m^2 in an `arena.size` square.
#[derive(Debug)]
pub struct Clutter;

static PARAMS: [WorldParam; 6] = [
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
    WorldParam {
        name: "polygon_share",
        default: 0.0,
        low: 0.0,
        high: 1.0,
        doc: "chance that an object is a polygon of 3 to 6 corners (else a box or a pillar by box_share); 0 draws none, and the layouts are those of before",
    },
];

/// One clutter object before it is placed (centred on the origin).
enum Object {
    /// A box or a round pillar.
    Shape(Shape),
    /// A simple star-shaped polygon, counter-clockwise.
    Polygon(Vec<Vec2>),
}

/// A simple polygon of 3 to 6 corners around the origin, counter-clockwise, within
/// `radius`: corner `i` at an angle in the `i`-th of `k` equal sectors, at 0.6 to 1 times
/// the radius (so the ring never crosses itself).
fn star_polygon(rng: &mut SimRng, radius: f32) -> Vec<Vec2> {
    let k = 3 + ((uniform(rng, 0.0, 4.0) as usize).min(3));
    let start = uniform(rng, -std::f32::consts::PI, std::f32::consts::PI);
    let sector = std::f32::consts::TAU / k as f32;
    (0..k)
        .map(|i| {
            let a = start + sector * (i as f32 + uniform(rng, 0.15, 0.85));
            Vec2::from_angle(a).scale(radius * uniform(rng, 0.6, 1.0))
        })
        .collect()
}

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
        "turned boxes, round pillars and polygons of mixed sizes (a procedural generator, [world] density, min_size, max_size, box_share, polygon_share, gap)"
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
        let polygons = cfg.world_param("polygon_share");
        let objects = scatter(layout.half_size, want, gap, max_bound, rng, |rng| {
            // No draw at all without polygons, so the default layouts are unchanged.
            if polygons > 0.0 && uniform(rng, 0.0, 1.0) < polygons {
                let radius = 0.5 * uniform(rng, lo, hi);
                return (Object::Polygon(star_polygon(rng, radius)), radius);
            }
            if uniform(rng, 0.0, 1.0) < boxes {
                let half = Vec2::new(0.5 * uniform(rng, lo, hi), 0.5 * uniform(rng, lo, hi));
                let yaw = uniform(rng, -std::f32::consts::PI, std::f32::consts::PI);
                (
                    Object::Shape(Shape::Box {
                        center: Vec2::default(),
                        half,
                        yaw,
                    }),
                    half.length(),
                )
            } else {
                let radius = 0.5 * uniform(rng, lo, hi);
                (
                    Object::Shape(Shape::Circle {
                        center: Vec2::default(),
                        radius,
                    }),
                    radius,
                )
            }
        });
        for (c, object) in objects {
            match object {
                Object::Shape(Shape::Box { half, yaw, .. }) => layout.shapes.push(Shape::Box {
                    center: c,
                    half,
                    yaw,
                }),
                Object::Shape(Shape::Circle { radius, .. }) => {
                    layout.shapes.push(Shape::Circle { center: c, radius })
                }
                Object::Shape(other) => layout.shapes.push(other),
                Object::Polygon(ring) => {
                    let ring: Vec<Vec2> = ring.into_iter().map(|p| p + c).collect();
                    crate::scene::push_edges(&ring, &mut layout.shapes);
                    layout.polygons.push(ring);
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
                "no start and target {} m apart with {} m clearance could be placed in the clutter (spawn.*, world.gap)",
                cfg.spawn.min_distance, cfg.spawn.clearance
            ),
        )
    }
}
