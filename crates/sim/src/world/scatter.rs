//! Scattering objects in the square with a least free distance between any two and from
//! the walls (the forest's trunks, the clutter's mixed shapes). Each object is drawn first
//! (its shape and bounding radius), then its centre; a draw that comes within the gap of
//! an earlier object is dropped. With the gap wider than the UAV, the grown objects never
//! touch each other or the walls, so the free space is connected and every target is
//! reachable.

use crate::config::SimConfig;
use crate::error::{ConfigError, MAX_SHAPES};
use crate::geometry::Vec2;
use crate::rng::{uniform, SimRng};

/// Draws per object before the scatter settles for fewer.
const TRIES_PER_OBJECT: usize = 30;

/// Up to `want` objects in the square `[-half, half]^2`, each drawn by `draw` as (the
/// object, its bounding radius at most `max_bound`) and placed at a uniform centre at
/// least `gap` (bounding circle to bounding circle) from every earlier one and from the
/// walls. A grid of cells at least as wide as the exclusion distance keeps each test to
/// the 3 x 3 cells around the draw.
pub(super) fn scatter<T>(
    half: f32,
    want: usize,
    gap: f32,
    max_bound: f32,
    rng: &mut SimRng,
    mut draw: impl FnMut(&mut SimRng) -> (T, f32),
) -> Vec<(Vec2, T)> {
    let side = 2.0 * half;
    let mut placed: Vec<(Vec2, f32)> = Vec::with_capacity(want);
    let mut objects: Vec<(Vec2, T)> = Vec::with_capacity(want);
    let reach = 2.0 * max_bound + gap;
    let per_axis = ((side / reach).floor() as usize).clamp(1, 1024);
    let cell = side / per_axis as f32;
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); per_axis * per_axis];
    let cell_of = |p: Vec2| {
        let f = |v: f32| (((v + half) / cell) as usize).min(per_axis - 1);
        (f(p.x), f(p.y))
    };
    for _ in 0..want * TRIES_PER_OBJECT {
        if placed.len() == want {
            break;
        }
        let (object, r) = draw(rng);
        let lim = half - r - gap;
        if lim <= 0.0 {
            break;
        }
        let c = Vec2::new(uniform(rng, -lim, lim), uniform(rng, -lim, lim));
        let (ci, cj) = cell_of(c);
        let clear = (ci.saturating_sub(1)..(ci + 2).min(per_axis)).all(|i| {
            (cj.saturating_sub(1)..(cj + 2).min(per_axis)).all(|j| {
                grid[j * per_axis + i].iter().all(|&k| {
                    let (q, rq) = placed[k as usize];
                    (q - c).length() >= r + rq + gap
                })
            })
        });
        if clear {
            grid[cj * per_axis + ci].push(placed.len() as u32);
            placed.push((c, r));
            objects.push((c, object));
        }
    }
    objects
}

/// The checks every scattered world shares, naming the field: `world.<min>` at most
/// `world.<max>`, a `world.gap` wider than the UAV (so every target is reachable), and
/// at most `MAX_SHAPES` objects at `world.density` over the arena (`what` names them).
pub(super) fn check_scattered(
    cfg: &SimConfig,
    min: &str,
    max: &str,
    what: &str,
) -> Result<(), ConfigError> {
    let (lo, hi) = (cfg.world_param(min), cfg.world_param(max));
    if lo > hi {
        return Err(ConfigError::new(
            &format!("world.{min}"),
            lo,
            format!("must be <= world.{max} ({hi})"),
        ));
    }
    let gap = cfg.world_param("gap");
    let need = 2.0 * cfg.uav.radius;
    if gap <= need {
        return Err(ConfigError::new(
            "world.gap",
            gap,
            format!("must be > 2 x uav.radius ({need}): the UAV must fit between any two {what}, so every target is reachable"),
        ));
    }
    let count = cfg.world_param("density") * cfg.arena.size * cfg.arena.size / 100.0;
    if count > MAX_SHAPES as f32 {
        return Err(ConfigError::new(
            "world.density",
            cfg.world_param("density"),
            format!("about {count:.0} {what}, more than {MAX_SHAPES}"),
        ));
    }
    Ok(())
}
