//! The City: streets between box buildings, with trees (paper section 4.4).

use super::World;
use crate::config::SimConfig;
use crate::error::{ordered, within, ConfigError, MAX_SHAPES};
use crate::geometry::{Shape, Vec2};
use crate::layout::{Layout, LayoutError};
use crate::rng::{uniform, SimRng};
use serde::{Deserialize, Serialize};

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

/// The city block of section 4.4.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CityConfig {
    /// Side length of the square city, metres (walls on its border).
    pub size: f32,
    /// Nominal street width, metres; leftover width is shared among the streets.
    pub street_width: f32,
    /// Shortest building side, metres.
    pub min_building: f32,
    /// Longest building side, metres.
    pub max_building: f32,
    /// Spacing of candidate tree positions along each street edge, metres.
    pub tree_spacing: f32,
    /// Probability that a candidate tree position holds a tree.
    pub tree_probability: f32,
    /// Distance of tree centres from the building line, metres.
    pub tree_setback: f32,
    /// Smallest tree radius, metres.
    pub min_tree_radius: f32,
    /// Largest tree radius, metres.
    pub max_tree_radius: f32,
    /// Largest start-target distance, metres, so that 1000 steps can find the target.
    pub max_target_distance: f32,
}

impl Default for CityConfig {
    fn default() -> Self {
        Self {
            size: 120.0,
            street_width: 10.0,
            min_building: 8.0,
            max_building: 20.0,
            tree_spacing: 10.0,
            tree_probability: 0.5,
            tree_setback: 1.6,
            min_tree_radius: 0.4,
            max_tree_radius: 1.2,
            max_target_distance: 35.0,
        }
    }
}

impl CityConfig {
    /// Checks `[city]`, naming the field (every config's, whatever its world): the
    /// ranges, and a bound on the shapes a city can hold (each episode generates its
    /// layout).
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        let c = self;
        within("city.size", c.size, 20.0, false, 2000.0)?;
        within("city.street_width", c.street_width, 1.0, false, 100.0)?;
        within("city.min_building", c.min_building, 1.0, false, 500.0)?;
        within("city.max_building", c.max_building, 1.0, false, 500.0)?;
        ordered(
            "city.min_building",
            c.min_building,
            "city.max_building",
            c.max_building,
        )?;
        within("city.tree_spacing", c.tree_spacing, 0.5, false, 1000.0)?;
        within("city.tree_probability", c.tree_probability, 0.0, false, 1.0)?;
        within("city.tree_setback", c.tree_setback, 0.0, false, 50.0)?;
        within("city.min_tree_radius", c.min_tree_radius, 0.05, false, 10.0)?;
        within("city.max_tree_radius", c.max_tree_radius, 0.05, false, 10.0)?;
        ordered(
            "city.min_tree_radius",
            c.min_tree_radius,
            "city.max_tree_radius",
            c.max_tree_radius,
        )?;
        within(
            "city.max_target_distance",
            c.max_target_distance,
            0.0,
            true,
            10_000.0,
        )?;
        let per_axis = (c.size / (c.street_width + c.min_building)).floor() as f64;
        let buildings = per_axis * per_axis;
        let trees_per_face = (2.0 * c.max_building / c.tree_spacing).ceil() as f64;
        let trees = if c.tree_probability > 0.0 {
            buildings * 4.0 * trees_per_face
        } else {
            0.0
        };
        if buildings + trees > MAX_SHAPES as f64 {
            return Err(ConfigError::new(
                "city.size",
                c.size,
                format!(
                    "the city could hold about {} buildings and trees, more than {MAX_SHAPES} (see also city.street_width, city.min_building, city.tree_spacing)",
                    (buildings + trees) as u64
                ),
            ));
        }
        Ok(())
    }
}
