//! The static obstacles of an episode, drawn by its world (`crate::world`) as a pure
//! function of a seed, with the broad-phase grid, clearance queries and the square's
//! spawn rule.

use crate::config::SimConfig;
use crate::geometry::{point_in_polygon, PreparedShape, Shape, Vec2};
use crate::rng::{uniform, SimRng};
use rand::SeedableRng;
use std::sync::{Arc, LazyLock, Mutex, Weak};

/// Cell side of the broad-phase grid, metres. About a building side, so a 13 m ray
/// touches a handful of cells.
const GRID_CELL: f32 = 8.0;

/// The static obstacles of one episode inside the square world `[-half_size, half_size]²`,
/// whose border is a wall.
#[derive(Clone, Debug, Default)]
pub struct Layout {
    /// Half the side of the square world, metres.
    pub half_size: f32,
    /// Obstacles inside the walls (pillars, buildings, trees; in a scene also the
    /// segments of its polygons and of its arena): what the caster and the planner see.
    pub shapes: Vec<Shape>,
    /// A scene's polygon obstacles (outer rings; their edges are in `shapes`): solid,
    /// so no start or target lies inside one.
    pub polygons: Vec<Vec<Vec2>>,
    /// A scene's arena polygon when it is not the world square itself (its edges are in
    /// `shapes`); empty otherwise.
    pub arena: Vec<Vec2>,
    prepared: Arc<Vec<PreparedShape>>,
    grid: Option<Arc<Grid>>,
    /// What this layout was built from when its scene has no randomisation (every
    /// episode then has the same layout, which is kept instead of rebuilt, and whose
    /// prepared shapes and grid every layout of the process flying that scene shares).
    fixed: Option<Arc<FixedScene>>,
}

/// A fixed scene's prepared shapes and grid, shared by every layout built from the same
/// scene, inflation and size (issue 22: 64 envs each held their own copy of 40,000
/// prepared shapes, and the grid walk missed the cache).
#[derive(Debug)]
struct FixedScene {
    scene: crate::scene::Scene,
    inflate: f32,
    half_size: f32,
    prepared: Arc<Vec<PreparedShape>>,
    grid: Option<Arc<Grid>>,
}

/// The fixed scenes some layout of the process still uses.
static FIXED_SCENES: LazyLock<Mutex<Vec<Weak<FixedScene>>>> =
    LazyLock::new(|| Mutex::new(Vec::new()));

/// Layouts with more shapes than this get a broad-phase grid.
const GRID_MIN_SHAPES: usize = 16;

/// A uniform grid over the world; each cell lists the shapes whose inflated bounding
/// box overlaps it (compressed rows: `start[c]..start[c+1]` index `items`).
#[derive(Clone, Debug, Default)]
struct Grid {
    n: usize,
    origin: f32,
    start: Vec<u32>,
    items: Vec<GridItem>,
}

/// One listing of a shape in a cell, with what the walk's tests read inline: a walk then
/// reads its cells' items in a row instead of two arrays as long as the layout at random
/// places (at 40,000 shapes, the cache misses that dominated the walk).
#[derive(Clone, Copy, Debug, Default)]
struct GridItem {
    /// The shape's bounding-circle centre (`PreparedShape::center`).
    center: Vec2,
    /// Its bounding-circle radius (`PreparedShape::bound`).
    bound: f32,
    /// Its index in the layout's shapes.
    index: u32,
    /// Its first cell `(x, y)`: the low corner of the cells it is listed in.
    first: (u32, u32),
}

/// Why a layout or spawn could not be produced.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LayoutError {
    /// A pillar cannot fit inside the arena.
    #[error("a pillar of bounding radius {0:.2} m does not fit in the arena")]
    PillarTooLarge(f32),
    /// The scenario is `scene` but the config holds no scene.
    #[error("scenario = \"scene\" but the config has no [scene]")]
    NoScene,
    /// Rejection sampling found no valid start or target.
    #[error("no valid {what} found in {attempts} attempts")]
    NoSpawn {
        /// `start` or `target`.
        what: &'static str,
        /// Attempts made.
        attempts: u32,
    },
}

impl Layout {
    /// Draws the layout of `cfg.scenario` for `seed`: the same seed always gives the
    /// same layout.
    pub fn generate(cfg: &SimConfig, seed: u64) -> Result<Self, LayoutError> {
        let mut l = Layout::default();
        l.regenerate(cfg, seed)?;
        Ok(l)
    }

    /// As [`Layout::generate`], reusing this layout's allocations.
    pub fn regenerate(&mut self, cfg: &SimConfig, seed: u64) -> Result<(), LayoutError> {
        let inflate = cfg.sensor.cast_radius.max(cfg.uav.radius);
        let world = cfg.scenario.world();
        let fixed = cfg.scene.as_ref().filter(|_| world.layout_is_fixed(cfg));
        if let (Some(s), Some(f)) = (fixed, &self.fixed) {
            if *s == f.scene && f.inflate == inflate && self.half_size == cfg.half_size() {
                return Ok(());
            }
        }
        self.fixed = None;
        let mut rng = SimRng::seed_from_u64(seed);
        self.half_size = cfg.half_size();
        self.shapes.clear();
        self.polygons.clear();
        self.arena.clear();
        world.draw(cfg, self, &mut rng)?;
        if let Some(scene) = fixed {
            let f = self.shared_fixed(scene, inflate);
            self.prepared = f.prepared.clone();
            self.grid = f.grid.clone();
            self.fixed = Some(f);
            return Ok(());
        }
        match Arc::get_mut(&mut self.prepared) {
            Some(p) => {
                p.clear();
                p.extend(self.shapes.iter().map(Shape::prepare));
            }
            None => self.prepared = Arc::new(self.shapes.iter().map(Shape::prepare).collect()),
        }
        self.grid = (self.shapes.len() > GRID_MIN_SHAPES).then(|| {
            Arc::new(Grid::build(
                &self.shapes,
                &self.prepared,
                self.half_size,
                inflate,
            ))
        });
        Ok(())
    }

    /// The shared parts of the fixed `scene` just drawn into this layout: those another
    /// layout built, or new ones (then registered for the next).
    fn shared_fixed(&self, scene: &crate::scene::Scene, inflate: f32) -> Arc<FixedScene> {
        let mut all = FIXED_SCENES.lock().unwrap_or_else(|e| e.into_inner());
        all.retain(|w| w.strong_count() > 0);
        let same = |f: &FixedScene| {
            f.inflate == inflate && f.half_size == self.half_size && f.scene == *scene
        };
        if let Some(f) = all.iter().filter_map(Weak::upgrade).find(|f| same(f)) {
            return f;
        }
        let prepared: Arc<Vec<PreparedShape>> =
            Arc::new(self.shapes.iter().map(Shape::prepare).collect());
        let grid = (self.shapes.len() > GRID_MIN_SHAPES).then(|| {
            Arc::new(Grid::build(
                &self.shapes,
                &prepared,
                self.half_size,
                inflate,
            ))
        });
        let f = Arc::new(FixedScene {
            scene: scene.clone(),
            inflate,
            half_size: self.half_size,
            prepared,
            grid,
        });
        all.push(Arc::downgrade(&f));
        f
    }

    /// The prepared shapes (same order as [`Layout::shapes`]).
    pub fn prepared(&self) -> &[PreparedShape] {
        &self.prepared
    }

    /// Fills `out` with every shape whose bounding circle comes within `radius` of `p`
    /// (a superset of the shapes within `radius`, found through the grid when the layout
    /// has one), each once, in the order of discovery.
    pub fn gather(&self, p: Vec2, radius: f32, out: &mut Vec<PreparedShape>) {
        out.clear();
        self.for_each_near(p, radius, None, |i| out.push(self.prepared[i]));
    }

    /// As [`Layout::gather`], walking only the grid cells that also overlap the box
    /// `(lo, hi)` that `bounds` gives: a superset of the shapes within `radius` of `p`
    /// whose bounding boxes overlap the box (a sensor's fan passes the bounds of its
    /// sector, about half of the circle's square). Without a grid it is
    /// [`Layout::gather`] and `bounds` is not called.
    pub fn gather_in_box(
        &self,
        p: Vec2,
        radius: f32,
        bounds: impl FnOnce() -> (Vec2, Vec2),
        out: &mut Vec<PreparedShape>,
    ) {
        out.clear();
        let within = self.grid.as_ref().map(|_| bounds());
        self.for_each_near(p, radius, within, |i| out.push(self.prepared[i]));
    }

    /// As [`Layout::gather`], giving the shapes' indices (in [`Layout::shapes`] order of
    /// discovery) instead of copies.
    pub fn gather_indices(&self, p: Vec2, radius: f32, out: &mut Vec<u32>) {
        out.clear();
        self.for_each_near(p, radius, None, |i| out.push(i as u32));
    }

    /// Calls `f` with the index of every shape whose bounding circle comes within
    /// `radius` of `p`, each once; with a grid and `within`, only of the cells that also
    /// overlap that box.
    #[inline]
    fn for_each_near(
        &self,
        p: Vec2,
        radius: f32,
        within: Option<(Vec2, Vec2)>,
        mut f: impl FnMut(usize),
    ) {
        // Only shapes whose bounding circle comes within `radius`: most pillars of a
        // 40 m arena are out of a 13 m sensor's reach, and the sweep's reach is 3 m.
        let near = |s: &PreparedShape| {
            (s.center - p).length_sq() <= (s.bound + radius) * (s.bound + radius)
        };
        let Some(g) = &self.grid else {
            for (i, s) in self.prepared.iter().enumerate() {
                if near(s) {
                    f(i);
                }
            }
            return;
        };
        let (mut lo, mut hi) = (p - Vec2::new(radius, radius), p + Vec2::new(radius, radius));
        if let Some((blo, bhi)) = within {
            (lo, hi) = (
                Vec2::new(lo.x.max(blo.x), lo.y.max(blo.y)),
                Vec2::new(hi.x.min(bhi.x), hi.y.min(bhi.y)),
            );
            if lo.x > hi.x || lo.y > hi.y {
                return;
            }
        }
        let (c0x, c1x) = g.span(lo.x, hi.x);
        let (c0y, c1y) = g.span(lo.y, hi.y);
        for cy in c0y..=c1y {
            for cx in c0x..=c1x {
                let c = cy * g.n + cx;
                for it in &g.items[g.start[c] as usize..g.start[c + 1] as usize] {
                    // A shape listed in several cells is taken in the first of them the
                    // scan meets (row by row): the order of discovery a mark per shape
                    // gave, without a per-env array as long as the layout.
                    let (fx, fy) = it.first;
                    if cx == (fx as usize).max(c0x)
                        && cy == (fy as usize).max(c0y)
                        && (it.center - p).length_sq() <= (it.bound + radius) * (it.bound + radius)
                    {
                        f(it.index as usize);
                    }
                }
            }
        }
    }

    /// Signed distance from `p` to the nearest obstacle surface, walls included
    /// (negative inside an obstacle, a scene's polygon included, or outside the arena).
    pub fn clearance(&self, p: Vec2) -> f32 {
        let wall = self.half_size - p.x.abs().max(p.y.abs());
        let d = self
            .prepared
            .iter()
            .fold(wall, |d, s| d.min(s.signed_distance(p)));
        // Segments give unsigned distances: the sign comes from the polygons they bound.
        let outside_arena = !self.arena.is_empty() && !point_in_polygon(p, &self.arena);
        if d > 0.0 && (outside_arena || self.polygons.iter().any(|r| point_in_polygon(p, r))) {
            -d
        } else {
            d
        }
    }

    /// Whether `p` keeps at least `c` (> 0) from every obstacle surface and wall, inside
    /// the arena and outside every polygon: `clearance(p) >= c`, decided from the shapes
    /// near `p` only (through the grid when the layout has one).
    pub fn is_clear(&self, p: Vec2, c: f32) -> bool {
        if self.half_size - p.x.abs().max(p.y.abs()) < c {
            return false;
        }
        if (!self.arena.is_empty() && !point_in_polygon(p, &self.arena))
            || self.polygons.iter().any(|r| point_in_polygon(p, r))
        {
            return false;
        }
        let Some(g) = &self.grid else {
            return self.prepared.iter().all(|s| s.signed_distance(p) >= c);
        };
        // A shape nearer than `c` has its box within `c` of `p`, and is listed in every
        // cell its box overlaps; repeats across cells are harmless here.
        let (c0x, c1x) = g.span(p.x - c, p.x + c);
        let (c0y, c1y) = g.span(p.y - c, p.y + c);
        (c0y..=c1y).all(|cy| {
            (c0x..=c1x).all(|cx| {
                let cell = cy * g.n + cx;
                g.items[g.start[cell] as usize..g.start[cell + 1] as usize]
                    .iter()
                    .all(|it| self.prepared[it.index as usize].signed_distance(p) >= c)
            })
        })
    }

    /// Draws a start and a target under the world's spawn rule ([`crate::World::sample_spawn`]:
    /// rejection sampling under `cfg.spawn` in the square by default).
    pub fn sample_spawn(
        &self,
        cfg: &SimConfig,
        rng: &mut SimRng,
    ) -> Result<(Vec2, Vec2), LayoutError> {
        cfg.scenario.world().sample_spawn(cfg, self, rng)
    }

    /// The square's spawn rule: a start uniformly in the square with `spawn.clearance`,
    /// then a target at least `spawn.min_distance` and at most `max_d` from it.
    pub fn sample_square_spawn(
        &self,
        cfg: &SimConfig,
        max_d: f32,
        rng: &mut SimRng,
    ) -> Result<(Vec2, Vec2), LayoutError> {
        let sp = &cfg.spawn;
        let lim = self.half_size - sp.clearance;
        if lim <= 0.0 {
            return Err(LayoutError::NoSpawn {
                what: "start",
                attempts: 0,
            });
        }
        let mut start = None;
        for _ in 0..sp.max_attempts {
            let p = Vec2::new(uniform(rng, -lim, lim), uniform(rng, -lim, lim));
            if self.is_clear(p, sp.clearance) {
                start = Some(p);
                break;
            }
        }
        let start = start.ok_or(LayoutError::NoSpawn {
            what: "start",
            attempts: sp.max_attempts,
        })?;
        let (lo_x, hi_x) = ((start.x - max_d).max(-lim), (start.x + max_d).min(lim));
        let (lo_y, hi_y) = ((start.y - max_d).max(-lim), (start.y + max_d).min(lim));
        for _ in 0..sp.max_attempts {
            let t = Vec2::new(uniform(rng, lo_x, hi_x), uniform(rng, lo_y, hi_y));
            let d = (t - start).length();
            if d >= sp.min_distance && d <= max_d && self.is_clear(t, sp.clearance) {
                return Ok((start, t));
            }
        }
        Err(LayoutError::NoSpawn {
            what: "target",
            attempts: sp.max_attempts,
        })
    }
}

impl Layout {
    /// A scene's spawn: a fixed pair, or a start in the start regions and a target in the
    /// target regions (the arena's bounding box when none) under `cfg.spawn`.
    pub(crate) fn sample_scene_spawn(
        &self,
        cfg: &SimConfig,
        rng: &mut SimRng,
    ) -> Result<(Vec2, Vec2), LayoutError> {
        let scene = cfg.scene.as_ref().ok_or(LayoutError::NoScene)?;
        let sp = &cfg.spawn;
        let pairs = &scene.spawn.pairs;
        if !pairs.is_empty() {
            use rand::Rng;
            let p = pairs[rng.random_range(0..pairs.len())];
            let (s, t) = (
                Vec2::new(p.start[0], p.start[1]),
                Vec2::new(p.target[0], p.target[1]),
            );
            // A randomised layout may cover a fixed point: the caller redraws the layout.
            if self.clearance(s) < sp.clearance {
                return Err(LayoutError::NoSpawn {
                    what: "start",
                    attempts: 1,
                });
            }
            if self.clearance(t) < sp.clearance {
                return Err(LayoutError::NoSpawn {
                    what: "target",
                    attempts: 1,
                });
            }
            return Ok((s, t));
        }
        let (lo, hi) = self.spawn_box();
        let mut start = None;
        for _ in 0..sp.max_attempts {
            let p = crate::scene::sample_in(&scene.spawn.start_regions, lo, hi, rng);
            if self.is_clear(p, sp.clearance) {
                start = Some(p);
                break;
            }
        }
        let start = start.ok_or(LayoutError::NoSpawn {
            what: "start",
            attempts: sp.max_attempts,
        })?;
        for _ in 0..sp.max_attempts {
            let t = crate::scene::sample_in(&scene.spawn.target_regions, lo, hi, rng);
            if (t - start).length() >= sp.min_distance && self.is_clear(t, sp.clearance) {
                return Ok((start, t));
            }
        }
        Err(LayoutError::NoSpawn {
            what: "target",
            attempts: sp.max_attempts,
        })
    }

    /// The box spawns are drawn in when a scene gives no regions: the arena's bounds.
    fn spawn_box(&self) -> (Vec2, Vec2) {
        if self.arena.is_empty() {
            let h = self.half_size;
            return (Vec2::new(-h, -h), Vec2::new(h, h));
        }
        crate::scene::bounds(&self.arena)
    }
}

impl Grid {
    /// The grid of `shapes` (prepared as `prepared`, same order), each listed in every
    /// cell its bounding box, grown by `inflate`, overlaps.
    fn build(shapes: &[Shape], prepared: &[PreparedShape], half: f32, inflate: f32) -> Grid {
        let n = ((2.0 * half) / GRID_CELL).ceil().max(1.0) as usize;
        let mut g = Grid {
            n,
            origin: -half,
            start: vec![0; n * n + 1],
            items: Vec::new(),
        };
        // Two passes (count, then fill) give compressed rows without per-cell vectors.
        let mut spans = Vec::with_capacity(shapes.len());
        for s in shapes {
            let (lo, hi) = s.aabb();
            let (x0, x1) = g.span(lo.x - inflate, hi.x + inflate);
            let (y0, y1) = g.span(lo.y - inflate, hi.y + inflate);
            spans.push((x0, x1, y0, y1));
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    g.start[cy * n + cx + 1] += 1;
                }
            }
        }
        for c in 0..n * n {
            g.start[c + 1] += g.start[c];
        }
        let mut fill = g.start.clone();
        g.items = vec![GridItem::default(); g.start[n * n] as usize];
        for (i, (&(x0, x1, y0, y1), ps)) in spans.iter().zip(prepared).enumerate() {
            let item = GridItem {
                center: ps.center,
                bound: ps.bound,
                index: i as u32,
                first: (x0 as u32, y0 as u32),
            };
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    let c = cy * n + cx;
                    g.items[fill[c] as usize] = item;
                    fill[c] += 1;
                }
            }
        }
        g
    }

    /// Inclusive range of cell indices covering `[lo, hi]`, clamped to the grid.
    fn span(&self, lo: f32, hi: f32) -> (usize, usize) {
        let f =
            |v: f32| (((v - self.origin) / GRID_CELL).floor().max(0.0) as usize).min(self.n - 1);
        (f(lo), f(hi))
    }
}

pub(crate) fn rng_count(rng: &mut SimRng, lo: u32, hi: u32) -> u32 {
    use rand::Rng;
    rng.random_range(lo..=hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ScenarioKind;

    #[test]
    fn same_seed_same_layout() {
        for s in [ScenarioKind::B, ScenarioKind::City] {
            let cfg = SimConfig::for_scenario(s);
            let a = Layout::generate(&cfg, 42).unwrap();
            let b = Layout::generate(&cfg, 42).unwrap();
            let c = Layout::generate(&cfg, 43).unwrap();
            assert_eq!(a.shapes, b.shapes);
            assert_ne!(a.shapes, c.shapes);
        }
    }

    #[test]
    fn pillar_counts_and_sizes_follow_config() {
        let cfg = SimConfig::for_scenario(ScenarioKind::B);
        for seed in 0..500 {
            let l = Layout::generate(&cfg, seed).unwrap();
            assert!((4..=8).contains(&l.shapes.len()));
            for s in &l.shapes {
                let Shape::Box { center, half, .. } = *s else {
                    panic!("pillars are boxes")
                };
                assert!((0.75..=2.0).contains(&half.x) && (0.75..=2.0).contains(&half.y));
                let (lo, hi) = s.aabb();
                assert!(
                    lo.x >= -20.0 && lo.y >= -20.0 && hi.x <= 20.0 && hi.y <= 20.0,
                    "{center:?}"
                );
            }
        }
    }

    #[test]
    fn city_has_buildings_and_trees_within_spec() {
        let cfg = SimConfig::for_scenario(ScenarioKind::City);
        for seed in 0..50 {
            let l = Layout::generate(&cfg, seed).unwrap();
            let (mut boxes, mut trees) = (0, 0);
            for s in &l.shapes {
                match *s {
                    Shape::Box { half, .. } => {
                        boxes += 1;
                        assert!(
                            half.x >= 3.999
                                && half.x <= 10.001
                                && half.y >= 3.999
                                && half.y <= 10.001,
                            "{half:?}"
                        );
                    }
                    Shape::Circle { radius, .. } => {
                        trees += 1;
                        assert!((0.4..=1.2).contains(&radius));
                    }
                    Shape::Segment { .. } => panic!("the city has no segments"),
                }
            }
            assert!(boxes >= 9, "seed {seed}: {boxes} buildings");
            assert!(trees >= 20, "seed {seed}: {trees} trees");
        }
    }

    /// Issue 22: the grid walk dropped its per-env array of marks (one per shape); it
    /// must find the shapes in the order the marks gave (the first cell of the scan that
    /// lists a shape), which every cast's tie-breaking and the goldens rest on.
    #[test]
    fn grid_gather_keeps_the_order_of_discovery_marks_gave() {
        let cfg = SimConfig::for_scenario(ScenarioKind::City);
        let l = Layout::generate(&cfg, 3).unwrap();
        let g = l.grid.as_ref().expect("the City has a grid");
        let mut rng = SimRng::seed_from_u64(2);
        let mut got = Vec::new();
        for _ in 0..500 {
            let p = Vec2::new(
                uniform(&mut rng, -70.0, 70.0),
                uniform(&mut rng, -70.0, 70.0),
            );
            let r = uniform(&mut rng, 0.5, 20.0);
            l.gather_indices(p, r, &mut got);
            let mut seen = vec![false; l.prepared().len()];
            let mut want = Vec::new();
            let (c0x, c1x) = g.span(p.x - r, p.x + r);
            let (c0y, c1y) = g.span(p.y - r, p.y + r);
            for cy in c0y..=c1y {
                for cx in c0x..=c1x {
                    let c = cy * g.n + cx;
                    for it in &g.items[g.start[c] as usize..g.start[c + 1] as usize] {
                        let i = it.index;
                        let s = &l.prepared()[i as usize];
                        if !std::mem::replace(&mut seen[i as usize], true)
                            && (s.center - p).length_sq() <= (s.bound + r) * (s.bound + r)
                        {
                            want.push(i);
                        }
                    }
                }
            }
            assert_eq!(got, want, "at {p:?} within {r}");
        }
    }

    #[test]
    fn grid_gather_is_a_superset_of_nearby_shapes() {
        let cfg = SimConfig::for_scenario(ScenarioKind::City);
        let l = Layout::generate(&cfg, 7).unwrap();
        let mut out = Vec::new();
        let mut rng = SimRng::seed_from_u64(1);
        for _ in 0..500 {
            let p = Vec2::new(
                uniform(&mut rng, -60.0, 60.0),
                uniform(&mut rng, -60.0, 60.0),
            );
            l.gather(p, 13.5, &mut out);
            for s in l.prepared() {
                if s.signed_distance(p) <= 13.5 {
                    assert!(out.contains(s), "missed a shape near {p:?}");
                }
            }
            // no duplicates
            for (i, a) in out.iter().enumerate() {
                assert!(!out[i + 1..].contains(a));
            }
        }
    }

    /// The sensor's walk over the cells its fan's box overlaps reads what the walk over
    /// the whole circle reads, to the bit: in the City and a random pillar field, for
    /// fans narrow, wide, reflex and of one ray, from random poses (many next to walls).
    #[test]
    fn the_fan_box_walk_reads_what_the_circle_walk_reads() {
        use crate::config::SensorConfig;
        use crate::sensor::{HitKind, RayHit, RaySensor};
        let city = Layout::generate(&SimConfig::for_scenario(ScenarioKind::City), 5).unwrap();
        let mut rng = SimRng::seed_from_u64(4);
        let mut field = city.clone();
        field.shapes = (0..400)
            .map(|_| Shape::Circle {
                center: Vec2::new(
                    uniform(&mut rng, -70.0, 70.0),
                    uniform(&mut rng, -70.0, 70.0),
                ),
                radius: uniform(&mut rng, 0.2, 1.5),
            })
            .collect();
        field.prepared = Arc::new(field.shapes.iter().map(Shape::prepare).collect());
        field.grid = Some(Arc::new(Grid::build(
            &field.shapes,
            &field.prepared,
            field.half_size,
            0.0,
        )));
        let blank = RayHit {
            kind: HitKind::Void,
            distance: 0.0,
        };
        let (mut full, mut boxed) = (Vec::new(), Vec::new());
        let mut differs_in_count = 0;
        for l in [&city, &field] {
            for &(rays, fov, length) in &[
                (15u32, 70.0f32, 13.0f32),
                (1, 0.0, 13.0),
                (7, 120.0, 30.0),
                (30, 180.0, 8.0),
                (9, 100.0, 13.0),
            ] {
                let s = RaySensor::new(&SensorConfig {
                    rays,
                    half_fov_deg: fov,
                    length,
                    ..SensorConfig::default()
                });
                let (mut a, mut b) = (vec![blank; rays as usize], vec![blank; rays as usize]);
                let reach = s.length + s.cast_radius;
                for _ in 0..1500 {
                    let h = l.half_size;
                    let pos = Vec2::new(uniform(&mut rng, -h, h), uniform(&mut rng, -h, h));
                    let fwd = Vec2::from_angle(uniform(&mut rng, -3.2, 3.2));
                    let target =
                        pos + Vec2::new(uniform(&mut rng, -9.0, 9.0), uniform(&mut rng, -9.0, 9.0));
                    l.gather(pos, reach, &mut full);
                    l.gather_in_box(pos, reach, || s.fan_bounds(pos, fwd), &mut boxed);
                    differs_in_count += usize::from(full.len() != boxed.len());
                    s.retain_in_fan_facing(pos, fwd, &mut full);
                    s.retain_in_fan_facing(pos, fwd, &mut boxed);
                    let na = s.sense_facing(pos, fwd, h, &full, target, 0.5, &mut a);
                    let nb = s.sense_facing(pos, fwd, h, &boxed, target, 0.5, &mut b);
                    assert_eq!(na.to_bits(), nb.to_bits(), "at {pos:?} facing {fwd:?}");
                    for (x, y) in a.iter().zip(&b) {
                        assert_eq!(x.kind, y.kind, "at {pos:?} facing {fwd:?}");
                        assert_eq!(x.distance.to_bits(), y.distance.to_bits());
                    }
                }
            }
        }
        // The box skips shapes (else the test would hold trivially).
        assert!(differs_in_count > 5000, "{differs_in_count}");
    }
}
