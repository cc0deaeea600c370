//! A corridor maze (issue 25's procedural generators): the arena split into square cells,
//! a random spanning tree of them carved by a depth-first walk, a wall on every cell edge
//! the tree does not cross, and optionally a few of those walls knocked out again to make
//! loops. Every cell is reachable from every other (a spanning tree), so every target is.

use super::{World, WorldParam};
use crate::config::SimConfig;
use crate::error::ConfigError;
use crate::geometry::{Shape, Vec2};
use crate::layout::{Layout, LayoutError};
use crate::rng::{uniform, SimRng};
use rand::Rng;

/// The maze world: cells of about `world.cell` metres in an `arena.size` square.
#[derive(Debug)]
pub struct Maze;

static PARAMS: [WorldParam; 3] = [
    WorldParam {
        name: "cell",
        default: 8.0,
        low: 3.0,
        high: 100.0,
        doc: "corridor pitch, metres (the arena's side is split into whole cells)",
    },
    WorldParam {
        name: "wall",
        default: 0.6,
        low: 0.1,
        high: 5.0,
        doc: "wall thickness, metres",
    },
    WorldParam {
        name: "loops",
        default: 0.1,
        low: 0.0,
        high: 1.0,
        doc: "chance that a wall the spanning tree keeps is removed (0: a perfect maze)",
    },
];

/// Cells per side of the maze of `cfg`.
fn cells(cfg: &SimConfig) -> usize {
    (cfg.arena.size / cfg.world_param("cell")).floor().max(1.0) as usize
}

impl World for Maze {
    fn name(&self) -> &'static str {
        "maze"
    }
    fn label(&self) -> &'static str {
        "Maze"
    }
    fn title(&self) -> &'static str {
        "the maze"
    }
    fn summary(&self) -> &'static str {
        "corridors of a random spanning tree of square cells (a procedural generator, [world] cell, wall, loops)"
    }
    fn side(&self, cfg: &SimConfig) -> f32 {
        cfg.arena.size
    }
    fn params(&self) -> &'static [WorldParam] {
        &PARAMS
    }
    fn check(&self, cfg: &SimConfig) -> Result<(), ConfigError> {
        let n = cells(cfg);
        let pitch = cfg.arena.size / n as f32;
        let corridor = pitch - cfg.world_param("wall");
        let need = 2.0 * cfg.spawn.clearance;
        if corridor <= need {
            return Err(ConfigError::new(
                "world.cell",
                cfg.world_param("cell"),
                format!(
                    "corridors {corridor:.2} m wide (cell {pitch:.2} m minus world.wall) cannot hold a start with spawn.clearance {} m; need more than {need:.2} m",
                    cfg.spawn.clearance
                ),
            ));
        }
        if n > 64 {
            return Err(ConfigError::new(
                "world.cell",
                cfg.world_param("cell"),
                format!("{n} x {n} cells is more than 64 x 64 (raise world.cell)"),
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
        let n = cells(cfg);
        let h = layout.half_size;
        let pitch = 2.0 * h / n as f32;
        let wall = cfg.world_param("wall");
        let loops = cfg.world_param("loops");
        // open[c][0]: the edge east of cell c is open; open[c][1]: the edge north of it.
        let mut open = vec![[false; 2]; n * n];
        let mut seen = vec![false; n * n];
        let first = rng.random_range(0..(n * n) as u32) as usize;
        let mut stack = vec![first];
        seen[first] = true;
        while let Some(&c) = stack.last() {
            let (i, j) = (c % n, c / n);
            let mut next = [(0usize, 0usize, 0usize); 4];
            let mut k = 0;
            let mut push = |nb: usize, edge_cell: usize, dir: usize| {
                next[k] = (nb, edge_cell, dir);
                k += 1;
            };
            if i + 1 < n && !seen[c + 1] {
                push(c + 1, c, 0);
            }
            if i > 0 && !seen[c - 1] {
                push(c - 1, c - 1, 0);
            }
            if j + 1 < n && !seen[c + n] {
                push(c + n, c, 1);
            }
            if j > 0 && !seen[c - n] {
                push(c - n, c - n, 1);
            }
            if k == 0 {
                stack.pop();
                continue;
            }
            let (nb, edge_cell, dir) = next[rng.random_range(0..k as u32) as usize];
            open[edge_cell][dir] = true;
            seen[nb] = true;
            stack.push(nb);
        }
        let half_len = 0.5 * (pitch + wall);
        for (c, edges) in open.iter().enumerate() {
            let (i, j) = (c % n, c / n);
            let x0 = -h + i as f32 * pitch;
            let y0 = -h + j as f32 * pitch;
            // The east edge of the last column and the north edge of the last row are the
            // arena's walls.
            if i + 1 < n && !edges[0] && uniform(rng, 0.0, 1.0) >= loops {
                layout.shapes.push(Shape::Box {
                    center: Vec2::new(x0 + pitch, y0 + 0.5 * pitch),
                    half: Vec2::new(0.5 * wall, half_len),
                    yaw: 0.0,
                });
            }
            if j + 1 < n && !edges[1] && uniform(rng, 0.0, 1.0) >= loops {
                layout.shapes.push(Shape::Box {
                    center: Vec2::new(x0 + 0.5 * pitch, y0 + pitch),
                    half: Vec2::new(half_len, 0.5 * wall),
                    yaw: 0.0,
                });
            }
        }
        Ok(())
    }
    fn infeasible(&self, cfg: &SimConfig) -> ConfigError {
        ConfigError::new(
            "world.cell",
            cfg.world_param("cell"),
            format!(
                "no start and target {} m apart with {} m clearance could be placed in the maze's corridors (spawn.*, world.wall)",
                cfg.spawn.min_distance, cfg.spawn.clearance
            ),
        )
    }
}
