//! Shortest collision-free paths of the UAV's ball at free altitude (issue 44, item 1): the
//! `L*` that SPL divides by in `b3d` and `city3d`, and the route the 3D oracle flies.
//!
//! The UAV is a ball of radius `r` that must keep out of every solid, inside the arena's
//! walls and between the ground and the ceiling. The planar planner (`planner.rs`) is exact
//! because a shortest path among grown discs is a tangent graph; in 3D among grown prisms
//! and cylinders it is not (shortest paths bend over edges and around rims on curves no
//! finite graph lists), so this planner is *resolution complete*:
//!
//! 1. **Grid.** Voxels of side `cell` (0.5 m by default) over the arena, from the ground
//!    to the ceiling; a voxel's centre is free when its clearance, the distance to the
//!    nearest solid, wall, ground or ceiling less `r`, is not negative.
//! 2. **Edges.** Each voxel links to its 26 neighbours. A link is kept only when the ball
//!    swept along it touches nothing: exactly, by the sphere casts the simulator uses
//!    (`geometry3`), skipped when an end's clearance already exceeds the link's length
//!    (every signed distance is 1-Lipschitz, so no point of the link is nearer).
//! 3. **Search.** A* from the start (joined to the free centres around it by checked
//!    straight links) to the arrival ball (`goal_radius` around the goal: a voxel near it
//!    joins it by a checked straight link), with the straight-line distance to the ball
//!    as heuristic (admissible), ties broken by voxel index (deterministic).
//! 4. **Smoothing.** The voxel path is pulled taut: from each kept point, the farthest
//!    later point that a checked straight link reaches is the next (any-angle), so the
//!    26 grid directions leave no zigzag.
//!
//! Every link of the result is swept with the exact casts, so the path never touches a
//! solid; its length is an upper bound of the true shortest length that tightens as
//! `cell` shrinks (the tests compare it with the exact planar planner where the 3D problem
//! is planar: solids up to the ceiling, or a wall across the whole arena, flown in its
//! vertical plane). When the grid finds no path, the search is repeated at half the
//! cell, down to [`MIN_CELL`]; only then is the goal reported unreachable.
//!
//! Cost: the search runs in a box around the start and the goal, `margin` wider on each
//! side in x and y (the whole height always), with `margin` doubled until the path found
//! is no longer than `2 * margin - goal_radius` (the least length of any path that leaves
//! the box) or the box holds the arena. Clearances are computed only for the voxels the
//! search reaches, from the solids bucketed near each.

use crate::geometry::{cast_arena_walls, Vec2};
use crate::geometry3::{cast_ground_ceiling, PreparedSolid, Solid, Vec3};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// The default voxel side, metres.
pub const DEFAULT_CELL: f32 = 0.5;

/// The smallest voxel side tried before a goal is called unreachable, metres.
pub const MIN_CELL: f32 = 0.125;

/// The most voxels one search's box may hold (a finer cell is not tried past it; a world
/// too large for it at the first cell has no path: its SPL is not computed).
pub const MAX_VOXELS: usize = 1 << 24;

/// The world a ball flies in at free altitude: its solids, the square arena's half side
/// and the ceiling (the ground is `z = 0`).
#[derive(Clone, Copy, Debug)]
pub struct SpaceScene<'a> {
    /// The solids of the layout.
    pub solids: &'a [Solid],
    /// Half the arena's side: the walls are at `x, y = ±half`.
    pub half: f32,
    /// The ceiling's height.
    pub ceiling: f32,
}

impl<'a> SpaceScene<'a> {
    /// The scene of `env`'s episode with its start and its goal (the target's centre):
    /// `None` outside a space world.
    pub fn of_episode(env: &'a crate::UavEnv) -> Option<(Self, Vec3, Vec3)> {
        let (start_z, target_z) = env.space_heights()?;
        let (s, t) = (env.start().pos, env.target());
        let scene = Self {
            solids: env.solids(),
            half: env.layout().half_size,
            ceiling: env.config().space().ceiling,
        };
        Some((
            scene,
            Vec3::new(s.x, s.y, start_z),
            Vec3::new(t.x, t.y, target_z),
        ))
    }
}

/// A path found by [`shortest_path_3d`].
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedPath3 {
    /// Its length, metres: from the start to the first point of the arrival ball.
    pub length: f64,
    /// The path from the start to its end on the arrival ball.
    pub waypoints: Vec<Vec3>,
    /// The voxel side it was found at, metres.
    pub cell: f32,
}

/// The shortest path of a ball of radius `radius` from `start` to the ball of radius
/// `goal_radius` around `goal` in `scene`, found on voxels of side `cell` (halved down to
/// [`MIN_CELL`] while none is found and the arena's grid stays within [`MAX_VOXELS`]);
/// `None` when the start is not free or no path exists at the finest cell. See the module
/// docs.
pub fn shortest_path_3d(
    scene: &SpaceScene<'_>,
    start: Vec3,
    goal: Vec3,
    goal_radius: f32,
    radius: f32,
    cell: f32,
) -> Option<PlannedPath3> {
    let world = World::new(scene, radius);
    if world.clearance(start) < -1e-5 {
        return None;
    }
    let rho = goal_radius.max(0.0);
    if world.link_free(start, entry(start, goal, rho)) {
        let length = (dist(start, goal) - rho as f64).max(0.0);
        let waypoints = vec![start, entry(start, goal, rho)];
        return Some(PlannedPath3 {
            length,
            waypoints,
            cell,
        });
    }
    let mut h = cell.max(MIN_CELL);
    loop {
        if let Some(p) = plan_at(&world, start, goal, rho, h) {
            return Some(p);
        }
        // A finer cell only where its whole-arena box still fits.
        let n = |c: f32| (2.0 * scene.half / c).ceil().powi(2) * (scene.ceiling / c).floor();
        if h <= MIN_CELL || n(0.5 * h) > MAX_VOXELS as f32 {
            return None;
        }
        h = (0.5 * h).max(MIN_CELL);
    }
}

fn dist(a: Vec3, b: Vec3) -> f64 {
    let (dx, dy, dz) = (
        a.x as f64 - b.x as f64,
        a.y as f64 - b.y as f64,
        a.z as f64 - b.z as f64,
    );
    (dx * dx + dy * dy + dz * dz).sqrt()
}

/// Where the straight line from `p` to the goal's centre enters the arrival ball.
fn entry(p: Vec3, goal: Vec3, rho: f32) -> Vec3 {
    let d = p - goal;
    let l = d.length();
    if l <= rho || l <= 0.0 {
        return p;
    }
    goal + d.scale(rho / l)
}

/// The scene prepared for clearance queries and exact sweeps.
struct World {
    solids: Vec<PreparedSolid>,
    half: f32,
    ceiling: f32,
    r: f32,
    /// Buckets of solid indices on an xy grid of side `BUCKET` over the arena.
    buckets: Vec<Vec<u32>>,
    nb: usize,
}

/// The bucket side, metres.
const BUCKET: f32 = 4.0;

/// The bucket of coordinate `v` among `nb` over `[-half, half]` (clamped).
fn bin_of(v: f32, half: f32, nb: usize) -> usize {
    (((v + half) / BUCKET).floor().max(0.0) as usize).min(nb - 1)
}
/// Clearances above this are reported as this (no link is longer than `cell * sqrt 3`
/// at the default cell, and the start's links at most twice that).
const CAP: f32 = 2.0;

impl World {
    fn new(scene: &SpaceScene<'_>, r: f32) -> Self {
        let nb = ((2.0 * scene.half / BUCKET).ceil() as usize).max(1);
        let mut buckets = vec![Vec::new(); nb * nb];
        let solids: Vec<PreparedSolid> = scene.solids.iter().map(Solid::prepare).collect();
        let bin = |v: f32| bin_of(v, scene.half, nb);
        for (i, s) in solids.iter().enumerate() {
            // Every bucket a point within the solid's bounding ball + r + CAP may be in.
            let reach = s.br + r + CAP;
            let c = s.bc;
            for by in bin(c.y - reach)..=bin(c.y + reach) {
                for bx in bin(c.x - reach)..=bin(c.x + reach) {
                    buckets[by * nb + bx].push(i as u32);
                }
            }
        }
        Self {
            solids,
            half: scene.half,
            ceiling: scene.ceiling,
            r,
            buckets,
            nb,
        }
    }

    fn bucket(&self, p: Vec3) -> &[u32] {
        let bin = |v: f32| bin_of(v, self.half, self.nb);
        &self.buckets[bin(p.y) * self.nb + bin(p.x)]
    }

    /// Distance from `p` to the nearest solid, wall, ground or ceiling, less `r`, capped
    /// at [`CAP`] (exact below it: every solid within reach is in `p`'s bucket).
    fn clearance(&self, p: Vec3) -> f32 {
        let r = self.r;
        let mut c = (self.half - p.x.abs())
            .min(self.half - p.y.abs())
            .min(p.z)
            .min(self.ceiling - p.z)
            - r;
        c = c.min(CAP);
        for &i in self.bucket(p) {
            c = c.min(self.solids[i as usize].solid.signed_distance(p) - r);
        }
        c
    }

    /// Whether the ball swept from `a` to `b` touches nothing (exact casts).
    fn link_free(&self, a: Vec3, b: Vec3) -> bool {
        let d = b - a;
        let len = d.length();
        if len <= 0.0 {
            return self.clearance(a) >= -1e-5;
        }
        let u = d.scale(1.0 / len);
        let r = self.r;
        let hz = Vec2::new(u.x, u.y);
        let hl = hz.length();
        if hl > 1e-9 {
            let t = cast_arena_walls(a.xy(), hz.scale(1.0 / hl), self.half, r) / hl;
            if t < len {
                return false;
            }
        }
        if cast_ground_ceiling(a.z, u.z, self.ceiling, r) < len {
            return false;
        }
        // Solids whose bounding ball the swept ball can reach. A link no longer than CAP
        // can only touch solids within `r + CAP` of its start: those of its bucket.
        let mid = a + d.scale(0.5);
        let reach = 0.5 * len + r;
        let hits = |s: &PreparedSolid| {
            (s.bc - mid).length() <= s.br + reach && s.cast_sphere(a, u, r, len).is_some()
        };
        if len <= CAP {
            !self
                .bucket(a)
                .iter()
                .any(|&i| hits(&self.solids[i as usize]))
        } else {
            !self.solids.iter().any(hits)
        }
    }
}

/// The voxel grid of one search: the box `[x0, x0 + nx * h] x [y0, y0 + ny * h] x
/// [0, nz * h]`; voxel `(i, j, k)` has index `(k * ny + j) * nx + i` and its centre at
/// the middle of its cell.
struct Grid {
    x0: f32,
    y0: f32,
    h: f32,
    nx: usize,
    ny: usize,
    nz: usize,
}

impl Grid {
    fn center(&self, idx: usize) -> Vec3 {
        let i = idx % self.nx;
        let j = (idx / self.nx) % self.ny;
        let k = idx / (self.nx * self.ny);
        Vec3::new(
            self.x0 + (i as f32 + 0.5) * self.h,
            self.y0 + (j as f32 + 0.5) * self.h,
            (k as f32 + 0.5) * self.h,
        )
    }
    fn len(&self) -> usize {
        self.nx * self.ny * self.nz
    }
    /// The voxel whose cell holds `p` (clamped into the grid).
    fn cell_of(&self, p: Vec3) -> (i64, i64, i64) {
        let f = |v: f32, o: f32, n: usize| -> i64 {
            (((v - o) / self.h).floor() as i64).clamp(0, n as i64 - 1)
        };
        (
            f(p.x, self.x0, self.nx),
            f(p.y, self.y0, self.ny),
            f(p.z, 0.0, self.nz),
        )
    }
    fn index(&self, i: i64, j: i64, k: i64) -> Option<usize> {
        let inside = (0..self.nx as i64).contains(&i)
            && (0..self.ny as i64).contains(&j)
            && (0..self.nz as i64).contains(&k);
        inside.then(|| ((k as usize * self.ny + j as usize) * self.nx) + i as usize)
    }
}

/// A node of the open list: its estimate, then its index (the tie-break); the goal is
/// `usize::MAX`.
#[derive(Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    idx: usize,
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Open {
    // A min-heap on (f, idx).
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f).then(o.idx.cmp(&self.idx))
    }
}

const GOAL: usize = usize::MAX;
/// The parent of a voxel the start links to.
const START: u32 = u32::MAX;

/// The search at voxel side `h`, in boxes of growing margin (see the module docs).
fn plan_at(world: &World, s: Vec3, g: Vec3, rho: f32, h: f32) -> Option<PlannedPath3> {
    let half = world.half;
    let direct = dist(s, g) as f32;
    let mut margin = (0.5 * direct).max(8.0);
    loop {
        let lo = |a: f32, b: f32| (a.min(b) - margin).max(-half);
        let hi = |a: f32, b: f32| (a.max(b) + margin).min(half);
        let (x0, x1, y0, y1) = (lo(s.x, g.x), hi(s.x, g.x), lo(s.y, g.y), hi(s.y, g.y));
        let everything = x0 <= -half && y0 <= -half && x1 >= half && y1 >= half;
        // Align the box to the arena's voxel lattice (the same voxels at every margin).
        let snap = |v: f32| ((v + half) / h).floor() * h - half;
        let (gx0, gy0) = (snap(x0), snap(y0));
        let grid = Grid {
            x0: gx0,
            y0: gy0,
            h,
            nx: (((x1 - gx0) / h).ceil() as usize).max(1),
            ny: (((y1 - gy0) / h).ceil() as usize).max(1),
            nz: ((world.ceiling / h).floor() as usize).max(1),
        };
        if grid.len() > MAX_VOXELS {
            return None;
        }
        let found = search(world, &grid, s, g, rho);
        match found {
            Some(p) if everything || p.length <= (2.0 * margin - rho) as f64 => return Some(p),
            None if everything => return None,
            _ => margin *= 2.0,
        }
    }
}

/// A* on `grid` from `s` to the arrival ball, then the taut path.
fn search(world: &World, grid: &Grid, s: Vec3, g: Vec3, rho: f32) -> Option<PlannedPath3> {
    let n = grid.len();
    let h = grid.h;
    let mut cost = vec![f64::INFINITY; n];
    let mut parent = vec![START; n];
    debug_assert!(n < START as usize, "the grid is bounded by the arena");
    let mut clear = vec![f32::NAN; n];
    let mut closed = vec![false; n];
    let mut heap = BinaryHeap::new();
    let heuristic = |p: Vec3| (dist(p, g) - rho as f64).max(0.0);
    let clearance_of = |idx: usize, clear: &mut [f32]| -> f32 {
        if clear[idx].is_nan() {
            clear[idx] = world.clearance(grid.center(idx));
        }
        clear[idx]
    };
    // The start joins the free centres of the 5 x 5 x 5 voxels around it.
    let (si, sj, sk) = grid.cell_of(s);
    for dk in -2..=2 {
        for dj in -2..=2 {
            for di in -2..=2 {
                let Some(v) = grid.index(si + di, sj + dj, sk + dk) else {
                    continue;
                };
                if clearance_of(v, &mut clear) < 0.0 {
                    continue;
                }
                let c = grid.center(v);
                if world.link_free(s, c) {
                    let d = dist(s, c);
                    if d < cost[v] {
                        cost[v] = d;
                        heap.push(Open {
                            f: d + heuristic(c),
                            idx: v,
                        });
                    }
                }
            }
        }
    }
    // Voxels this near the goal try a straight link into the arrival ball.
    let near_goal = rho as f64 + 2.0 * h as f64;
    let (mut goal_cost, mut goal_parent) = (f64::INFINITY, START);
    while let Some(Open { f, idx }) = heap.pop() {
        if idx == GOAL {
            break;
        }
        if closed[idx] || f > goal_cost {
            continue;
        }
        closed[idx] = true;
        let p = grid.center(idx);
        let cp = clear[idx];
        if dist(p, g) <= near_goal {
            let e = entry(p, g, rho);
            if world.link_free(p, e) {
                let total = cost[idx] + dist(p, e);
                if total < goal_cost {
                    goal_cost = total;
                    goal_parent = idx as u32;
                    heap.push(Open {
                        f: total,
                        idx: GOAL,
                    });
                }
            }
        }
        let i = (idx % grid.nx) as i64;
        let j = ((idx / grid.nx) % grid.ny) as i64;
        let k = (idx / (grid.nx * grid.ny)) as i64;
        for dk in -1..=1i64 {
            for dj in -1..=1i64 {
                for di in -1..=1i64 {
                    if di == 0 && dj == 0 && dk == 0 {
                        continue;
                    }
                    let Some(v) = grid.index(i + di, j + dj, k + dk) else {
                        continue;
                    };
                    if closed[v] {
                        continue;
                    }
                    let cv = clearance_of(v, &mut clear);
                    if cv < 0.0 {
                        continue;
                    }
                    let len = h * ((di * di + dj * dj + dk * dk) as f32).sqrt();
                    let q = grid.center(v);
                    // Lipschitz: an end this clear keeps the whole link clear.
                    if cp.max(cv) < len && !world.link_free(p, q) {
                        continue;
                    }
                    let c = cost[idx] + len as f64;
                    if c < cost[v] {
                        cost[v] = c;
                        parent[v] = idx as u32;
                        heap.push(Open {
                            f: c + heuristic(q),
                            idx: v,
                        });
                    }
                }
            }
        }
    }
    if goal_parent == START {
        return None;
    }
    // The voxel path, start first.
    let mut points = Vec::new();
    let mut v = goal_parent;
    while v != START {
        points.push(grid.center(v as usize));
        v = parent[v as usize];
    }
    points.push(s);
    points.reverse();
    Some(taut(world, &points, g, rho, h))
}

/// Passes of corner cutting over the taut path.
const CUT_PASSES: usize = 3;

/// Each interior corner of `path` cut as far as a free link allows (the ends stay).
fn cut_corners(world: &World, path: &[Vec3]) -> Vec<Vec3> {
    let mut out = vec![path[0]];
    for k in 1..path.len().saturating_sub(1) {
        let (a, b, c) = (*out.last().expect("the start"), path[k], path[k + 1]);
        let at = |t: f32| (b + (a - b).scale(t), b + (c - b).scale(t));
        // The largest free fraction in [0, 1/2] (half, so cuts of neighbours never cross).
        let (mut lo, mut hi) = (0.0f32, 0.5f32);
        for _ in 0..12 {
            let mid = 0.5 * (lo + hi);
            let (p, q) = at(mid);
            // `a -> p` and `q -> c` lie on links already kept free: only the cut is new.
            if world.link_free(p, q) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        if lo > 0.0 {
            let (p, q) = at(lo);
            out.extend([p, q]);
        } else {
            out.push(b);
        }
    }
    if path.len() > 1 {
        out.push(path[path.len() - 1]);
    }
    out
}

/// The voxel path `points` (start first) pulled taut, ending on the arrival ball.
fn taut(world: &World, points: &[Vec3], g: Vec3, rho: f32, h: f32) -> PlannedPath3 {
    let mut kept = vec![points[0]];
    let mut i = 0;
    loop {
        // The goal itself is reachable from here: the path ends.
        if world.link_free(points[i], entry(points[i], g, rho)) {
            break;
        }
        let next = (i + 1..points.len())
            .rev()
            .find(|&j| j == i + 1 || world.link_free(points[i], points[j]))
            .expect("the voxel path's own links are free");
        kept.push(points[next]);
        i = next;
        if i == points.len() - 1 {
            break;
        }
    }
    let last = *kept.last().expect("the start");
    let end = entry(last, g, rho);
    kept.push(end);
    for _ in 0..CUT_PASSES {
        kept = cut_corners(world, &kept);
    }
    let length = kept.windows(2).map(|w| dist(w[0], w[1])).sum();
    PlannedPath3 {
        length,
        waypoints: kept,
        cell: h,
    }
}
