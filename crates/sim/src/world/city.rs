//! The City: streets between box buildings, with trees (paper section 4.4).

use super::World;
use crate::config::{ConfigError, SimConfig};
use crate::geometry::{Shape, Vec2};
use crate::layout::{Layout, LayoutError};
use crate::rng::{uniform, SimRng};

/// The paper's City: a `city.size` square split into streets and blocks, one box
/// building per block, trees along the street side of every face; the target is drawn
/// within `city.max_target_distance` of the start.
#[derive(Debug)]
pub struct City;

impl World for City {
    fn name(&self) -> &'static str {
        "city"
    }
    fn label(&self) -> &'static str {
        "City"
    }
    fn title(&self) -> &'static str {
        "the City"
    }
    fn summary(&self) -> &'static str {
        "streets between box buildings, with trees (the paper's section 4.4)"
    }
    fn stable_id(&self) -> u64 {
        2
    }
    fn side(&self, cfg: &SimConfig) -> f32 {
        cfg.city.size
    }
    fn check(&self, cfg: &SimConfig) -> Result<(), ConfigError> {
        let c = &cfg.city;
        if c.max_target_distance < cfg.spawn.min_distance {
            return Err(ConfigError::new(
                "city.max_target_distance",
                c.max_target_distance,
                format!("must be >= spawn.min_distance ({})", cfg.spawn.min_distance),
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

pub(super) fn city_infeasible(cfg: &SimConfig) -> ConfigError {
    ConfigError::new(
        "city.street_width",
        cfg.city.street_width,
        "the city cannot place a start and a target on its streets under the spawn rules (see also spawn.clearance, city.max_target_distance)",
    )
}

/// Draws the City's blocks and street trees into `layout` (its `half_size` set).
pub(super) fn draw_city(cfg: &SimConfig, layout: &mut Layout, rng: &mut SimRng) {
    let c = &cfg.city;
    let xs = split_axis(c.size, c.street_width, c.min_building, c.max_building, rng);
    let ys = split_axis(c.size, c.street_width, c.min_building, c.max_building, rng);
    let off = -0.5 * c.size;
    for &(x0, x1) in &xs {
        for &(y0, y1) in &ys {
            let center = Vec2::new(off + 0.5 * (x0 + x1), off + 0.5 * (y0 + y1));
            let half = Vec2::new(0.5 * (x1 - x0), 0.5 * (y1 - y0));
            layout.shapes.push(Shape::Box {
                center,
                half,
                yaw: 0.0,
            });
        }
    }
    // Trees stand along the street side of every building face.
    let buildings = layout.shapes.len();
    for i in 0..buildings {
        let Shape::Box { center, half, .. } = layout.shapes[i] else {
            continue;
        };
        // (face midpoint offset, along-face axis, outward normal, face half length)
        let faces = [
            (
                Vec2::new(half.x, 0.0),
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 0.0),
                half.y,
            ),
            (
                Vec2::new(-half.x, 0.0),
                Vec2::new(0.0, 1.0),
                Vec2::new(-1.0, 0.0),
                half.y,
            ),
            (
                Vec2::new(0.0, half.y),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 1.0),
                half.x,
            ),
            (
                Vec2::new(0.0, -half.y),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, -1.0),
                half.x,
            ),
        ];
        for (mid, along, normal, len) in faces {
            let slots = ((2.0 * len) / c.tree_spacing).floor() as i32;
            for k in 0..slots.max(0) {
                let s = -len
                    + c.tree_spacing * (k as f32 + 0.5)
                    + (2.0 * len - slots as f32 * c.tree_spacing) * 0.5;
                let u: f32 = uniform(rng, 0.0, 1.0);
                let radius = uniform(rng, c.min_tree_radius, c.max_tree_radius);
                if u >= c.tree_probability {
                    continue;
                }
                let pos = center + mid + along.scale(s) + normal.scale(c.tree_setback);
                let lim = layout.half_size - radius;
                if pos.x.abs() < lim && pos.y.abs() < lim {
                    layout.shapes.push(Shape::Circle {
                        center: pos,
                        radius,
                    });
                }
            }
        }
    }
}

/// Splits `[0, size]` into alternating street / building intervals starting and ending
/// with a street; returns the building intervals. Leftover width is spread over the
/// streets so they stay about `street` wide.
fn split_axis(size: f32, street: f32, bmin: f32, bmax: f32, rng: &mut SimRng) -> Vec<(f32, f32)> {
    let mut widths = Vec::new();
    let mut pos = street;
    loop {
        let room = size - pos - street;
        if room < bmin {
            break;
        }
        let w = uniform(rng, bmin, bmax.min(room));
        widths.push(w);
        pos += w + street;
    }
    let used: f32 = widths.iter().sum::<f32>() + street * (widths.len() as f32 + 1.0);
    let extra = (size - used).max(0.0) / (widths.len() as f32 + 1.0);
    let mut out = Vec::with_capacity(widths.len());
    let mut x = street + extra;
    for w in widths {
        out.push((x, x + w));
        x += w + street + extra;
    }
    out
}
