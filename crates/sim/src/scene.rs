//! A user's world in a file: the arena, the obstacles, where starts and targets go, and
//! how each episode varies the layout (`docs/SCENES.md` is the schema).
//!
//! A scene is plain data ([`Scene`], TOML or JSON). [`Scene::check`] validates everything
//! that does not depend on the UAV (shapes, simple polygons, obstacles inside the arena,
//! sizes); [`crate::SimConfig::validate`] adds what does (free room in the spawn regions
//! for `spawn.clearance`, fixed targets reachable from their starts). [`Scene::draw`]
//! turns it into the primitives the caster knows: boxes, circles and segments (the edges
//! of polygons and of a non-square arena).
//!
//! A polygon obstacle is solid: its edges are cast against and its inside never holds a
//! start or a target. Holes (courtyards of a footprint) are kept in the file, but at a
//! fixed altitude a courtyard enclosed by its building cannot be flown into, so the world
//! treats the polygon as its outer ring.

use crate::error::ConfigError;
use crate::geometry::{point_in_polygon, segment_distance, Shape, Vec2};
use crate::rng::{uniform, SimRng};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A point `[x, y]` in metres (east, north).
pub type Point = [f32; 2];

/// Largest coordinate magnitude of a scene, metres. Positions are observed divided by
/// half the world's side, and the layout limits of the built-in worlds (a 2000 m city)
/// bound it the same way.
pub const MAX_EXTENT: f32 = 1000.0;

/// Most vertices one polygon (obstacle or arena) may have.
pub const MAX_POLYGON_VERTICES: usize = 10_000;

/// Most spawn regions or fixed pairs a scene may list.
pub const MAX_SPAWN_ITEMS: usize = 1000;

/// A world described by a user. See the module docs and `docs/SCENES.md`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A scene file to read (TOML, or JSON by its `.json` extension); replaced by the
    /// file's content when the config is loaded, so a run's `config.toml` holds the
    /// scene itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// The file the content was read from (a record; never read back).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// A short name for reports and file names.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// The walled arena.
    #[serde(default)]
    pub arena: SceneArena,
    /// Obstacles inside the arena.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Where starts and targets are drawn.
    #[serde(default)]
    pub spawn: SceneSpawn,
    /// How each episode varies the obstacles.
    #[serde(default)]
    pub randomize: Randomize,
}

/// The arena: a rectangle centred on the origin or a simple polygon, bounded by walls.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneArena {
    /// `[width, height]` of a rectangle centred on the origin, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<Point>,
    /// The vertices of a simple polygon (either orientation, concave allowed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polygon: Option<Vec<Point>>,
}

/// One obstacle of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Obstacle {
    /// A box (a pillar, a building).
    Box {
        /// Centre, metres.
        center: Point,
        /// Side lengths `[along its x, along its y]`, metres.
        size: Point,
        /// Rotation counter-clockwise from the world's x axis, degrees.
        #[serde(default)]
        yaw_deg: f32,
    },
    /// A disc (a tree, a column).
    Circle {
        /// Centre, metres.
        center: Point,
        /// Radius, metres.
        radius: f32,
    },
    /// A simple polygon (concave allowed), solid.
    Polygon {
        /// Its vertices in order (either orientation; a closing copy of the first is
        /// dropped).
        points: Vec<Point>,
        /// Inner rings (courtyards), kept for the record; see the module docs.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        holes: Vec<Vec<Point>>,
    },
}

/// An axis-aligned rectangle of the plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Lower-left corner, metres.
    pub min: Point,
    /// Upper-right corner, metres.
    pub max: Point,
}

/// A fixed start and target.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpawnPair {
    /// The UAV's start, metres.
    pub start: Point,
    /// The target's centre, metres.
    pub target: Point,
    /// The start heading, degrees counter-clockwise from +x; random when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg: Option<f32>,
}

/// Where starts and targets are drawn. With `pairs`, each episode takes one pair
/// (uniformly); otherwise the start is drawn in `start_regions` and the target in
/// `target_regions` (each anywhere in the arena when empty) under the `spawn` rules of
/// the config (clearance, least distance).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpawn {
    /// Rectangles the start is drawn in (chosen by area).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub start_regions: Vec<Region>,
    /// Rectangles the target is drawn in (chosen by area).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub target_regions: Vec<Region>,
    /// Fixed start/target pairs.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pairs: Vec<SpawnPair>,
}

/// Per-episode variation of the obstacles, drawn from the layout seed (all off by
/// default: every episode has the file's layout).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Randomize {
    /// Each obstacle is moved by a uniform offset in `[-jitter, jitter]` along x and y,
    /// metres.
    pub jitter: f32,
    /// Boxes and polygons are turned by a uniform angle in `[-yaw_jitter_deg,
    /// yaw_jitter_deg]` about their centre, degrees.
    pub yaw_jitter_deg: f32,
    /// Each obstacle is left out with this probability.
    pub drop_probability: f32,
}

impl Randomize {
    /// Whether every episode gets the file's layout unchanged.
    pub fn is_off(&self) -> bool {
        self.jitter == 0.0 && self.yaw_jitter_deg == 0.0 && self.drop_probability == 0.0
    }
}

/// The obstacles of one episode: what [`Scene::draw`] returns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DrawnScene {
    /// Casting primitives: boxes, circles, and the segments of every polygon and of the
    /// arena (when it is not the bounding square).
    pub shapes: Vec<Shape>,
    /// The polygon obstacles (outer rings), for inside tests and pictures.
    pub polygons: Vec<Vec<Vec2>>,
    /// The arena polygon (empty when the arena is the bounding square itself).
    pub arena: Vec<Vec2>,
}

fn v(p: Point) -> Vec2 {
    Vec2::new(p[0], p[1])
}

/// A scene error, for `field` (dotted, inside the scene).
fn err(field: String, value: impl std::fmt::Display, reason: impl Into<String>) -> ConfigError {
    ConfigError::new(&format!("scene.{field}"), value, reason)
}

fn fmt_point(p: Vec2) -> String {
    format!("[{}, {}]", p.x, p.y)
}

impl Scene {
    /// Parses a scene from TOML text (unknown fields rejected); not yet checked.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::new("scene", "(toml)", e.to_string().trim()))
    }

    /// Parses a scene from JSON text (unknown fields rejected); not yet checked.
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        serde_json::from_str(text).map_err(|e| ConfigError::new("scene", "(json)", e.to_string()))
    }

    /// The scene as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene always serialises")
    }

    /// Reads and checks the scene file at `path` (JSON when it ends in `.json`, else
    /// TOML). Errors name the file. `source` is set to `path` as given.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::new("scene.file", &shown, format!("cannot read it: {e}")))?;
        let is_json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        let parsed = if is_json {
            Scene::from_json(&text)
        } else {
            Scene::from_toml(&text)
        };
        let in_file = |e: ConfigError| ConfigError {
            reason: format!("{} (in scene file {shown})", e.reason),
            ..e
        };
        let mut scene = parsed.map_err(in_file)?;
        if scene.file.is_some() {
            return Err(in_file(ConfigError::new(
                "scene.file",
                scene.file.as_deref().unwrap_or(""),
                "a scene file cannot name another scene file",
            )));
        }
        scene.check().map_err(in_file)?;
        scene.source = Some(shown);
        Ok(scene)
    }

    /// Replaces `file` by the file's content (read relative to `base`, or the working
    /// folder). A scene without `file` is left as it is; one with both a file and
    /// content is refused.
    pub fn resolve_file(&mut self, base: Option<&Path>) -> Result<(), ConfigError> {
        let Some(file) = self.file.clone() else {
            return Ok(());
        };
        let content = Scene {
            file: None,
            source: None,
            ..self.clone()
        };
        if content != Scene::default() {
            return Err(ConfigError::new(
                "scene.file",
                &file,
                "give either scene.file or the scene's content (arena, obstacles, ...), not both",
            ));
        }
        let path = match base {
            Some(b) if Path::new(&file).is_relative() => b.join(&file),
            _ => Path::new(&file).to_path_buf(),
        };
        *self = Scene::load(&path)?;
        Ok(())
    }

    /// The arena's polygon, as given or as the rectangle's four corners.
    pub fn arena_polygon(&self) -> Vec<Vec2> {
        match (&self.arena.size, &self.arena.polygon) {
            (_, Some(p)) => clean_ring(p),
            (Some([w, h]), None) => {
                let (x, y) = (0.5 * w, 0.5 * h);
                vec![
                    Vec2::new(-x, -y),
                    Vec2::new(x, -y),
                    Vec2::new(x, y),
                    Vec2::new(-x, y),
                ]
            }
            (None, None) => Vec::new(),
        }
    }

    /// Half the side of the square world that holds the arena (centred on the origin):
    /// the scale of positions in the observation.
    pub fn half_size(&self) -> f32 {
        self.arena_polygon()
            .iter()
            .fold(0.0f32, |m, p| m.max(p.x.abs()).max(p.y.abs()))
    }

    /// Checks everything that does not depend on the UAV, naming the item and the
    /// reason: the arena (one of `size`, `polygon`; a simple polygon; not larger than
    /// [`MAX_EXTENT`]), every obstacle (finite, positive sizes, simple polygons, inside
    /// the arena), the spawn regions and pairs (inside the arena), the randomisation
    /// ranges, and the total count of primitives ([`crate::config::MAX_SHAPES`]).
    ///
    /// The parts run in this order, and the first fault found is the one reported:
    /// `check_resolved`, `check_arena`, `check_obstacles`, `check_spawn` (fixed pairs or
    /// regions, then `check_regions`, `check_pairs`), `check_randomize`.
    pub fn check(&self) -> Result<(), ConfigError> {
        self.check_resolved()?;
        let arena = self.check_arena()?;
        self.check_obstacles(&arena)?;
        self.check_spawn(&arena)?;
        self.check_randomize()
    }

    /// The scene is content, not a `file` still to be read.
    fn check_resolved(&self) -> Result<(), ConfigError> {
        match &self.file {
            Some(f) => Err(ConfigError::new(
                "scene.file",
                f,
                "the scene file was not read (load the config through a loader that resolves scene.file)",
            )),
            None => Ok(()),
        }
    }

    /// The arena: exactly one of `size` (each side in `[5, 2 MAX_EXTENT]` metres) and
    /// `polygon` (simple, at least 5 m across in x and y), within [`MAX_EXTENT`] of the
    /// origin. Returns its polygon, which the other parts check against.
    fn check_arena(&self) -> Result<Vec<Vec2>, ConfigError> {
        let arena = match (&self.arena.size, &self.arena.polygon) {
            (Some(_), Some(_)) => {
                return Err(err(
                    "arena".into(),
                    "size and polygon",
                    "give either arena.size or arena.polygon, not both",
                ))
            }
            (None, None) => {
                return Err(err(
                    "arena".into(),
                    "(missing)",
                    "give arena.size = [width, height] or arena.polygon = [[x, y], ...]",
                ))
            }
            (Some([w, h]), None) => {
                for (k, s) in [w, h].into_iter().enumerate() {
                    if !(s.is_finite() && *s >= 5.0 && *s <= 2.0 * MAX_EXTENT) {
                        let why = if s.is_finite() && *s > 2.0 * MAX_EXTENT {
                            " (too large: positions are observed divided by half the world's side)"
                        } else {
                            ""
                        };
                        return Err(err(
                            format!("arena.size[{k}]"),
                            s,
                            format!("must be in [5, {}] metres{why}", 2.0 * MAX_EXTENT),
                        ));
                    }
                }
                self.arena_polygon()
            }
            (None, Some(p)) => {
                let ring = check_polygon("arena.polygon", p)?;
                let (lo, hi) = bounds(&ring);
                if hi.x - lo.x < 5.0 || hi.y - lo.y < 5.0 {
                    return Err(err(
                        "arena.polygon".into(),
                        format!("{} x {} m", hi.x - lo.x, hi.y - lo.y),
                        "the arena must be at least 5 m across in x and y",
                    ));
                }
                ring
            }
        };
        let extent = self.half_size();
        if extent > MAX_EXTENT {
            return Err(err(
                "arena".into(),
                format!("{extent} m from the origin"),
                format!(
                    "too large: positions are observed divided by half the world's side, which must stay <= {MAX_EXTENT} m (the arena must lie within [-{MAX_EXTENT}, {MAX_EXTENT}] in x and y; centre the scene on the origin)"
                ),
            ));
        }
        Ok(arena)
    }

    /// Every obstacle in order: its own shape ([`check_obstacle`]), then the running
    /// count of primitives (the arena's edges and each obstacle's outline, at most
    /// [`crate::config::MAX_SHAPES`]), then [`check_inside_arena`].
    fn check_obstacles(&self, arena: &[Vec2]) -> Result<(), ConfigError> {
        let mut primitives = arena.len();
        for (i, o) in self.obstacles.iter().enumerate() {
            let field = format!("obstacles[{i}]");
            let outline = check_obstacle(&field, o)?;
            primitives += outline.len().max(1);
            if primitives > crate::error::MAX_SHAPES {
                return Err(err(
                    "obstacles".into(),
                    format!("{} obstacles", self.obstacles.len()),
                    format!(
                        "the scene holds more than {} primitives (boxes, circles and polygon edges)",
                        crate::error::MAX_SHAPES
                    ),
                ));
            }
            check_inside_arena(field, o, &outline, arena)?;
        }
        Ok(())
    }

    /// Where starts and targets go: fixed pairs or regions, not both, then
    /// [`Scene::check_regions`] and [`Scene::check_pairs`].
    fn check_spawn(&self, arena: &[Vec2]) -> Result<(), ConfigError> {
        let sp = &self.spawn;
        let has_regions = !(sp.start_regions.is_empty() && sp.target_regions.is_empty());
        if !sp.pairs.is_empty() && has_regions {
            return Err(err(
                "spawn.pairs".into(),
                format!("{} pairs", sp.pairs.len()),
                "give either fixed pairs or start/target regions, not both",
            ));
        }
        self.check_regions(arena)?;
        self.check_pairs(arena)
    }

    /// The start regions, then the target regions: at most [`MAX_SPAWN_ITEMS`] each,
    /// every one with finite corners, `min < max`, and overlapping the arena's bounding
    /// box.
    fn check_regions(&self, arena: &[Vec2]) -> Result<(), ConfigError> {
        let sp = &self.spawn;
        for (name, list) in [
            ("start_regions", &sp.start_regions),
            ("target_regions", &sp.target_regions),
        ] {
            if list.len() > MAX_SPAWN_ITEMS {
                return Err(err(
                    format!("spawn.{name}"),
                    list.len(),
                    format!("at most {MAX_SPAWN_ITEMS}"),
                ));
            }
            for (i, r) in list.iter().enumerate() {
                let field = format!("spawn.{name}[{i}]");
                let ok = r.min.iter().chain(&r.max).all(|c| c.is_finite());
                if !ok || r.min[0] >= r.max[0] || r.min[1] >= r.max[1] {
                    return Err(err(
                        field,
                        format!("min {:?} max {:?}", r.min, r.max),
                        "must have finite corners with min < max in x and y",
                    ));
                }
                let (lo, hi) = bounds(arena);
                if r.max[0] <= lo.x || r.min[0] >= hi.x || r.max[1] <= lo.y || r.min[1] >= hi.y {
                    return Err(err(
                        field,
                        format!("min {:?} max {:?}", r.min, r.max),
                        "lies outside the arena",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The fixed pairs: at most [`MAX_SPAWN_ITEMS`], each with its start and then its
    /// target a finite point inside the arena, and a finite heading when one is given.
    fn check_pairs(&self, arena: &[Vec2]) -> Result<(), ConfigError> {
        let sp = &self.spawn;
        if sp.pairs.len() > MAX_SPAWN_ITEMS {
            return Err(err(
                "spawn.pairs".into(),
                sp.pairs.len(),
                format!("at most {MAX_SPAWN_ITEMS}"),
            ));
        }
        for (i, p) in sp.pairs.iter().enumerate() {
            for (what, q) in [("start", p.start), ("target", p.target)] {
                let q = v(q);
                let inside = q.x.is_finite() && q.y.is_finite() && point_in_polygon(q, arena);
                if !inside {
                    return Err(err(
                        format!("spawn.pairs[{i}].{what}"),
                        fmt_point(q),
                        "must be a point inside the arena",
                    ));
                }
            }
            if let Some(h) = p.heading_deg {
                if !h.is_finite() {
                    return Err(err(
                        format!("spawn.pairs[{i}].heading_deg"),
                        h,
                        "must be finite",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The randomisation ranges: `jitter` in `[0, 100]` m, `yaw_jitter_deg` in
    /// `[0, 180]`, `drop_probability` in `[0, 1)`, in that order.
    fn check_randomize(&self) -> Result<(), ConfigError> {
        let r = &self.randomize;
        for (name, val, hi) in [
            ("jitter", r.jitter, 100.0),
            ("yaw_jitter_deg", r.yaw_jitter_deg, 180.0),
        ] {
            if !(val.is_finite() && (0.0..=hi).contains(&val)) {
                return Err(err(
                    format!("randomize.{name}"),
                    val,
                    format!("must be in [0, {hi}]"),
                ));
            }
        }
        if !(r.drop_probability.is_finite() && (0.0..1.0).contains(&r.drop_probability)) {
            return Err(err(
                "randomize.drop_probability".into(),
                r.drop_probability,
                "must be in [0, 1)",
            ));
        }
        Ok(())
    }

    /// The obstacles of the episode whose layout generator is `rng` (the file's layout
    /// when randomisation is off; the generator is not touched then).
    pub fn draw(&self, rng: &mut SimRng) -> DrawnScene {
        let mut out = DrawnScene::default();
        let r = &self.randomize;
        let random = !r.is_off();
        for o in &self.obstacles {
            // Every obstacle draws the same numbers whether kept or not, so dropping one
            // does not move the others.
            let (keep, dx, dy, dyaw) = if random {
                let u = uniform(rng, 0.0, 1.0);
                (
                    u >= r.drop_probability,
                    uniform(rng, -r.jitter, r.jitter),
                    uniform(rng, -r.jitter, r.jitter),
                    uniform(rng, -r.yaw_jitter_deg, r.yaw_jitter_deg).to_radians(),
                )
            } else {
                (true, 0.0, 0.0, 0.0)
            };
            if !keep {
                continue;
            }
            let shift = Vec2::new(dx, dy);
            match o {
                Obstacle::Box {
                    center,
                    size,
                    yaw_deg,
                } => out.shapes.push(Shape::Box {
                    center: v(*center) + shift,
                    half: Vec2::new(0.5 * size[0], 0.5 * size[1]),
                    yaw: yaw_deg.to_radians() + dyaw,
                }),
                Obstacle::Circle { center, radius } => out.shapes.push(Shape::Circle {
                    center: v(*center) + shift,
                    radius: *radius,
                }),
                Obstacle::Polygon { points, .. } => {
                    let mut ring = clean_ring(points);
                    if dyaw != 0.0 || shift != Vec2::default() {
                        let c = centroid(&ring);
                        let (s, co) = dyaw.sin_cos();
                        for p in &mut ring {
                            *p = c + (*p - c).rotate_cs(co, s) + shift;
                        }
                    }
                    push_edges(&ring, &mut out.shapes);
                    out.polygons.push(ring);
                }
            }
        }
        let arena = self.arena_polygon();
        // A square centred on the origin is the world square, whose walls the caster
        // has built in; any other arena needs its edges as walls.
        let is_square = matches!(self.arena.size, Some([w, h]) if w == h);
        if !is_square && !arena.is_empty() {
            push_edges(&arena, &mut out.shapes);
            out.arena = arena;
        }
        out
    }

    /// The unrandomised layout's polygons and shapes (for checks and pictures).
    pub fn drawn(&self) -> DrawnScene {
        let mut plain = self.clone();
        plain.randomize = Randomize::default();
        plain.draw(&mut rand::SeedableRng::seed_from_u64(0))
    }
}

impl Obstacle {
    /// `box`, `circle` or `polygon`.
    pub fn kind(&self) -> &'static str {
        match self {
            Obstacle::Box { .. } => "box",
            Obstacle::Circle { .. } => "circle",
            Obstacle::Polygon { .. } => "polygon",
        }
    }
}

/// The ring without a closing duplicate of its first point, as vectors.
fn clean_ring(points: &[Point]) -> Vec<Vec2> {
    let mut ring: Vec<Vec2> = points.iter().map(|p| v(*p)).collect();
    if ring.len() > 1 && ring.first() == ring.last() {
        ring.pop();
    }
    ring
}

/// The edges of `ring` (closed) as segments.
pub(crate) fn push_edges(ring: &[Vec2], out: &mut Vec<Shape>) {
    for i in 0..ring.len() {
        out.push(Shape::Segment {
            a: ring[i],
            b: ring[(i + 1) % ring.len()],
        });
    }
}

/// The axis-aligned bounds `(min, max)` of a ring.
pub(crate) fn bounds(ring: &[Vec2]) -> (Vec2, Vec2) {
    ring.iter().fold(
        (
            Vec2::new(f32::INFINITY, f32::INFINITY),
            Vec2::new(f32::NEG_INFINITY, f32::NEG_INFINITY),
        ),
        |(lo, hi), p| {
            (
                Vec2::new(lo.x.min(p.x), lo.y.min(p.y)),
                Vec2::new(hi.x.max(p.x), hi.y.max(p.y)),
            )
        },
    )
}

/// Twice the signed area (positive counter-clockwise).
fn signed_area2(ring: &[Vec2]) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|i| {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            a.x as f64 * b.y as f64 - b.x as f64 * a.y as f64
        })
        .sum()
}

/// The area centroid of a simple polygon (the vertex mean if it has no area).
pub fn centroid(ring: &[Vec2]) -> Vec2 {
    let a2 = signed_area2(ring);
    let n = ring.len();
    if a2.abs() < 1e-12 {
        let s = ring.iter().fold(Vec2::default(), |s, p| s + *p);
        return s.scale(1.0 / n.max(1) as f32);
    }
    let (mut cx, mut cy) = (0.0f64, 0.0f64);
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        let c = a.x as f64 * b.y as f64 - b.x as f64 * a.y as f64;
        cx += (a.x as f64 + b.x as f64) * c;
        cy += (a.y as f64 + b.y as f64) * c;
    }
    Vec2::new((cx / (3.0 * a2)) as f32, (cy / (3.0 * a2)) as f32)
}

/// The area of a simple polygon, square metres.
pub fn polygon_area(ring: &[Vec2]) -> f64 {
    0.5 * signed_area2(ring).abs()
}

/// Distance from `p` to the ring's boundary.
pub fn ring_distance(p: Vec2, ring: &[Vec2]) -> f32 {
    (0..ring.len()).fold(f32::INFINITY, |d, i| {
        d.min(segment_distance(p, ring[i], ring[(i + 1) % ring.len()]))
    })
}

/// Whether the closed segments `[a, b]` and `[c, d]` share a point (in `f64`).
fn segments_meet(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let p = |q: Vec2| (q.x as f64, q.y as f64);
    let (a, b, c, d) = (p(a), p(b), p(c), p(d));
    let orient = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
        let v = (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0);
        if v > 0.0 {
            1
        } else if v < 0.0 {
            -1
        } else {
            0
        }
    };
    let on = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
        r.0 >= p.0.min(q.0) && r.0 <= p.0.max(q.0) && r.1 >= p.1.min(q.1) && r.1 <= p.1.max(q.1)
    };
    let (o1, o2, o3, o4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    if o1 != o2 && o3 != o4 {
        return true;
    }
    (o1 == 0 && on(a, b, c))
        || (o2 == 0 && on(a, b, d))
        || (o3 == 0 && on(c, d, a))
        || (o4 == 0 && on(c, d, b))
}

/// Whether the segments cross properly (each strictly separates the other's ends).
fn segments_cross(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let p = |q: Vec2| (q.x as f64, q.y as f64);
    let (a, b, c, d) = (p(a), p(b), p(c), p(d));
    let orient = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
        (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0)
    };
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    o1 * o2 < 0.0 && o3 * o4 < 0.0
}

/// The first pair of edges (of `a`, of `b`) that cross properly, if any.
fn rings_cross(a: &[Vec2], b: &[Vec2]) -> Option<(usize, usize)> {
    let (alo, ahi) = bounds(a);
    for i in 0..a.len() {
        let (p, q) = (a[i], a[(i + 1) % a.len()]);
        for j in 0..b.len() {
            let (r, s) = (b[j], b[(j + 1) % b.len()]);
            // Cheap rejection: the arena edge must come near the obstacle's box.
            if r.x.max(s.x) < alo.x
                || r.x.min(s.x) > ahi.x
                || r.y.max(s.y) < alo.y
                || r.y.min(s.y) > ahi.y
            {
                continue;
            }
            if segments_cross(p, q, r, s) {
                return Some((i, j));
            }
        }
    }
    None
}

/// Checks that `points` is a simple polygon (finite, at least 3 distinct vertices, no
/// repeated consecutive vertex, some area, no two edges meeting except neighbours at
/// their shared vertex) and returns its ring.
pub fn check_polygon(field: &str, points: &[Point]) -> Result<Vec<Vec2>, ConfigError> {
    let ring = clean_ring(points);
    let n = ring.len();
    if n < 3 {
        return Err(err(
            field.into(),
            format!("{n} vertices"),
            "a polygon needs at least 3 vertices",
        ));
    }
    if n > MAX_POLYGON_VERTICES {
        return Err(err(
            field.into(),
            format!("{n} vertices"),
            format!("at most {MAX_POLYGON_VERTICES} vertices"),
        ));
    }
    if let Some((i, p)) = ring
        .iter()
        .enumerate()
        .find(|(_, p)| !(p.x.is_finite() && p.y.is_finite()))
    {
        return Err(err(
            format!("{field}[{i}]"),
            fmt_point(*p),
            "coordinates must be finite",
        ));
    }
    for i in 0..n {
        if ring[i] == ring[(i + 1) % n] {
            return Err(err(
                format!("{field}[{i}]"),
                fmt_point(ring[i]),
                "repeats the next vertex",
            ));
        }
    }
    // O(n^2) over non-adjacent edge pairs, with a bounding-box rejection.
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let (c, d) = (ring[j], ring[(j + 1) % n]);
            if adjacent {
                // Neighbours share one vertex; they must not fold back onto each other.
                let (shared, x, y) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                let (u, w) = (x - shared, y - shared);
                if u.cross(w).abs() <= 1e-9 * u.length() * w.length() && u.dot(w) > 0.0 {
                    return Err(err(
                        field.into(),
                        format!("edges {i} and {j}"),
                        format!(
                            "self-intersecting: edges {i} and {j} fold back on each other at {}",
                            fmt_point(shared)
                        ),
                    ));
                }
                continue;
            }
            if a.x.max(b.x) < c.x.min(d.x)
                || c.x.max(d.x) < a.x.min(b.x)
                || a.y.max(b.y) < c.y.min(d.y)
                || c.y.max(d.y) < a.y.min(b.y)
            {
                continue;
            }
            if segments_meet(a, b, c, d) {
                return Err(err(
                    field.into(),
                    format!("edges {i} and {j}"),
                    format!(
                        "self-intersecting: edge {i} ({} -> {}) meets edge {j} ({} -> {})",
                        fmt_point(a),
                        fmt_point(b),
                        fmt_point(c),
                        fmt_point(d)
                    ),
                ));
            }
        }
    }
    if polygon_area(&ring) < 1e-6 {
        return Err(err(
            field.into(),
            "area 0",
            "the polygon has no area (its vertices are on one line)",
        ));
    }
    Ok(ring)
}

/// Obstacle `field` (`o`, with the outline [`check_obstacle`] returned) lies inside the
/// arena: a circle with its whole disc (to 1 mm), a box or polygon with every vertex
/// (touching the walls is allowed) and no edge crossing a wall.
fn check_inside_arena(
    field: String,
    o: &Obstacle,
    outline: &[Vec2],
    arena: &[Vec2],
) -> Result<(), ConfigError> {
    match *o {
        Obstacle::Circle { center, radius } => {
            let c = v(center);
            if !point_in_polygon(c, arena) || ring_distance(c, arena) < radius - 1e-3 {
                return Err(err(
                    field,
                    format!("circle at {}", fmt_point(c)),
                    "reaches outside the arena",
                ));
            }
        }
        _ => {
            // Touching the walls is allowed (a maze's walls meet the arena's).
            let out = |p: &Vec2| !point_in_polygon(*p, arena) && ring_distance(*p, arena) > 1e-3;
            if let Some(p) = outline.iter().find(|p| out(p)) {
                return Err(err(
                    field,
                    format!("{} with vertex {}", o.kind(), fmt_point(*p)),
                    format!(
                        "reaches {:.3} m outside the arena",
                        ring_distance(*p, arena)
                    ),
                ));
            }
            if let Some((a, b)) = rings_cross(outline, arena) {
                return Err(err(
                    field,
                    format!("{} edge {a} crosses arena edge {b}", o.kind()),
                    "reaches outside the arena",
                ));
            }
        }
    }
    Ok(())
}

/// Checks one obstacle's numbers and returns its outline (corners of a box, the ring of a
/// polygon, nothing for a circle).
fn check_obstacle(field: &str, o: &Obstacle) -> Result<Vec<Vec2>, ConfigError> {
    let finite = |name: &str, p: Point| -> Result<(), ConfigError> {
        if p.iter()
            .all(|c| c.is_finite() && c.abs() <= 10.0 * MAX_EXTENT)
        {
            Ok(())
        } else {
            Err(err(
                format!("{field}.{name}"),
                format!("{p:?}"),
                "must be finite coordinates",
            ))
        }
    };
    match o {
        Obstacle::Box {
            center,
            size,
            yaw_deg,
        } => {
            finite("center", *center)?;
            for (k, s) in size.iter().enumerate() {
                if !(s.is_finite() && *s > 0.0 && *s <= 2.0 * MAX_EXTENT) {
                    return Err(err(
                        format!("{field}.size[{k}]"),
                        s,
                        format!("must be in (0, {}] metres", 2.0 * MAX_EXTENT),
                    ));
                }
            }
            if !yaw_deg.is_finite() {
                return Err(err(format!("{field}.yaw_deg"), yaw_deg, "must be finite"));
            }
            let (s, c) = yaw_deg.to_radians().sin_cos();
            let (hx, hy) = (0.5 * size[0], 0.5 * size[1]);
            Ok([(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
                .iter()
                .map(|&(x, y)| v(*center) + Vec2::new(x, y).rotate_cs(c, s))
                .collect())
        }
        Obstacle::Circle { center, radius } => {
            finite("center", *center)?;
            if !(radius.is_finite() && *radius > 0.0 && *radius <= MAX_EXTENT) {
                return Err(err(
                    format!("{field}.radius"),
                    radius,
                    format!("must be in (0, {MAX_EXTENT}] metres"),
                ));
            }
            Ok(Vec::new())
        }
        Obstacle::Polygon { points, holes } => {
            let ring = check_polygon(&format!("{field}.points"), points)?;
            for (k, h) in holes.iter().enumerate() {
                let hole = check_polygon(&format!("{field}.holes[{k}]"), h)?;
                if let Some(p) = hole.iter().find(|p| !point_in_polygon(**p, &ring)) {
                    return Err(err(
                        format!("{field}.holes[{k}]"),
                        fmt_point(*p),
                        "a hole must lie inside its polygon",
                    ));
                }
            }
            Ok(ring)
        }
    }
}

/// Draws a point uniformly in one of `regions` (picked by area) or, with none, in the
/// box `[lo, hi]`.
pub(crate) fn sample_in(regions: &[Region], lo: Vec2, hi: Vec2, rng: &mut SimRng) -> Vec2 {
    if regions.is_empty() {
        return Vec2::new(uniform(rng, lo.x, hi.x), uniform(rng, lo.y, hi.y));
    }
    let area = |r: &Region| (r.max[0] - r.min[0]) * (r.max[1] - r.min[1]);
    let total: f32 = regions.iter().map(area).sum();
    let mut u = uniform(rng, 0.0, total);
    let mut pick = regions[regions.len() - 1];
    for r in regions {
        if u < area(r) {
            pick = *r;
            break;
        }
        u -= area(r);
    }
    Vec2::new(
        uniform(rng, pick.min[0], pick.max[0]),
        uniform(rng, pick.min[1], pick.max[1]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_scene() -> Scene {
        Scene {
            arena: SceneArena {
                size: Some([40.0, 40.0]),
                polygon: None,
            },
            ..Scene::default()
        }
    }

    #[test]
    fn a_square_arena_needs_no_segments_and_a_rectangle_four() {
        let s = square_scene();
        s.check().unwrap();
        assert!(s.drawn().shapes.is_empty());
        assert_eq!(s.half_size(), 20.0);
        let mut r = square_scene();
        r.arena.size = Some([60.0, 30.0]);
        let d = r.drawn();
        assert_eq!(d.shapes.len(), 4);
        assert_eq!(d.arena.len(), 4);
        assert_eq!(r.half_size(), 30.0);
    }

    #[test]
    fn closing_point_is_dropped_and_bowtie_is_refused() {
        let ring = check_polygon("p", &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.0]]).unwrap();
        assert_eq!(ring.len(), 3);
        let e = check_polygon("p", &[[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]]).unwrap_err();
        assert!(e.reason.contains("self-intersecting"), "{e}");
        // Vertices on one line fold back on themselves.
        let e = check_polygon("p", &[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).unwrap_err();
        assert!(e.reason.contains("fold back"), "{e}");
    }

    #[test]
    fn randomisation_off_leaves_the_generator_untouched() {
        let mut s = square_scene();
        s.obstacles.push(Obstacle::Circle {
            center: [1.0, 2.0],
            radius: 1.0,
        });
        let mut a: SimRng = rand::SeedableRng::seed_from_u64(5);
        let b: SimRng = rand::SeedableRng::seed_from_u64(5);
        s.draw(&mut a);
        assert_eq!(a, b);
    }
}
