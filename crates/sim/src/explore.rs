//! Planning over what the UAV has seen: the one implementation behind the `frontier`
//! pilot (`reppo_pilots::Frontier`) and the guide observation (`[guide]`, the waypoint
//! that pilot would fly to next, in every observation), so that a learned pilot reads
//! the same plan the classical explorer flies (issue 42).
//!
//! [`Planner`] works on an [`OccupancyMap`]: a cell is *traversable* when it was seen
//! free and no occupied cell (nor the world's edge) lies within the UAV's radius plus a
//! margin; a *frontier* is a traversable cell with an unknown four-neighbour. Paths are
//! 8-connected without corner cutting (costs 10 straight, 14 diagonal), the nearest
//! frontier is the nearest by path length (Dijkstra), a path to a known cell is A*, and a
//! path is flown towards its farthest cell in straight traversable sight ([`Planner::aim`]).
//!
//! [`Guide`] is the observation's side: a map of its own (its cells need not be the map
//! window's), rebuilt from the same readings, and each step the waypoint of the rule in
//! [`Guide::update`], a pure function of that map and the pose: deterministic, and
//! restored with the map alone.

use crate::geometry::{wrap_angle, Vec2};
use crate::map::{OccupancyMap, Scan, FREE, OCCUPIED, VISITED};
use crate::sensor::HitKind;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A grid cell `(column, row)`.
pub type Cell = (usize, usize);

/// How far from the UAV, metres, a search that found nothing may cross the margin on
/// seen-free cells ([`Planner::neighbours`] with `escape`): a little more than the
/// margin's reach.
pub const ESCAPE: f32 = 1.5;

/// The inflated obstacles of an [`OccupancyMap`] and the searches over them.
#[derive(Clone, Debug)]
pub struct Planner {
    /// Cells within the inflated radius of an occupied cell (or of the world's edge).
    blocked: Vec<bool>,
    /// Occupied cells whose disc is in `blocked`.
    stamped: Vec<bool>,
    /// The radius `blocked` was stamped with (`None`: nothing stamped yet).
    radius: Option<f32>,
    /// The margin of the world's edge alone, for `edge_radius`: where `blocked` starts.
    edge: Vec<bool>,
    edge_radius: Option<f32>,
    side: usize,
    /// The searches' buffers, kept between calls (not part of the planner's state).
    scratch: Scratch,
}

impl PartialEq for Planner {
    fn eq(&self, other: &Self) -> bool {
        (&self.blocked, &self.stamped, self.radius, self.side)
            == (&other.blocked, &other.stamped, other.radius, other.side)
    }
}

/// The buffers of [`Planner::nearest_frontier`] and [`Planner::path`]: per cell its best
/// cost and parent so far, valid where `seen` holds this search's generation, so a new
/// search clears nothing.
///
/// These two searches are `pathfinding`'s `dijkstra_partial` and `astar` (4.17) over flat
/// arrays: the same relaxation rule (a cell's cost replaced only by a smaller one), the
/// same `std` binary heap ordered by the same keys (Dijkstra: the cost alone; A*: the
/// estimate, then the larger cost first), fed in the same order, so they pop the cells in
/// the same order and return the same paths, ties included (tested against `pathfinding`
/// on random maps). The frontier pilot's episodes are unchanged by the move; the guide's
/// searches, run every step of training, cost no allocation and no hashing.
#[derive(Clone, Debug, Default)]
struct Scratch {
    generation: u32,
    seen: Vec<u32>,
    cost: Vec<u32>,
    parent: Vec<u32>,
    heap: BinaryHeap<Entry>,
    open: BinaryHeap<Estimate>,
}

impl Scratch {
    /// A new search over `n` cells.
    fn begin(&mut self, n: usize) {
        if self.seen.len() != n {
            self.seen = vec![0; n];
            self.cost = vec![0; n];
            self.parent = vec![0; n];
            self.generation = 0;
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.seen.fill(0);
            self.generation = 1;
        }
        self.heap.clear();
        self.open.clear();
    }

    /// `pathfinding`'s `relax`: records `parent` and `cost` for cell `i` when it is new or
    /// the cost is smaller; whether it did.
    fn relax(&mut self, i: u32, parent: u32, cost: u32) -> bool {
        let k = i as usize;
        if self.seen[k] != self.generation {
            self.seen[k] = self.generation;
        } else if self.cost[k] <= cost {
            return false;
        }
        self.cost[k] = cost;
        self.parent[k] = parent;
        true
    }

    /// The cells from the search's start to cell `i`.
    fn path_to(&self, mut i: u32, cell: impl Fn(u32) -> Cell) -> Vec<Cell> {
        let mut path = Vec::new();
        while i != u32::MAX {
            path.push(cell(i));
            i = self.parent[i as usize];
        }
        path.reverse();
        path
    }
}

/// A Dijkstra heap entry: the smallest cost pops first; equal costs are equal.
#[derive(Clone, Copy, Debug)]
struct Entry {
    cost: u32,
    at: u32,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cost == other.cost
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.cost.cmp(&self.cost)
    }
}

/// An A* heap entry: the smallest estimate pops first, then the larger cost.
#[derive(Clone, Copy, Debug)]
struct Estimate {
    estimate: u32,
    cost: u32,
    at: u32,
}

impl PartialEq for Estimate {
    fn eq(&self, other: &Self) -> bool {
        self.estimate == other.estimate && self.cost == other.cost
    }
}
impl Eq for Estimate {}
impl PartialOrd for Estimate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Estimate {
    fn cmp(&self, other: &Self) -> Ordering {
        match other.estimate.cmp(&self.estimate) {
            Ordering::Equal => self.cost.cmp(&other.cost),
            s => s,
        }
    }
}

impl Planner {
    /// A planner for maps of `map`'s grid, nothing blocked until [`Planner::refresh`].
    pub fn new(map: &OccupancyMap) -> Self {
        let n = map.side() * map.side();
        Self {
            blocked: vec![false; n],
            stamped: vec![false; n],
            radius: None,
            edge: vec![false; n],
            edge_radius: None,
            side: map.side(),
            scratch: Scratch::default(),
        }
    }

    /// Brings the inflated obstacles up to date with the map: `radius` metres around each
    /// occupied cell and beyond the world's edge. Occupied is sticky in the map and a
    /// union of discs does not depend on their order, so only the cells occupied since
    /// the last call are stamped: the same cells as stamping them all.
    pub fn refresh(&mut self, map: &OccupancyMap, radius: f32) {
        let n = self.side;
        self.stamp(map, radius, (0, n), (0, n));
    }

    /// [`Planner::refresh`] looking only at the cells within `reach` metres of `centre`
    /// (a square): for a caller that knows no cell farther away became occupied since
    /// the last refresh (a scan from `centre` marks nothing beyond the rays' length plus
    /// the cast's radius). Falls back on the whole grid when nothing was stamped yet.
    pub fn refresh_near(&mut self, map: &OccupancyMap, radius: f32, centre: Vec2, reach: f32) {
        if self.radius != Some(radius) {
            return self.refresh(map, radius);
        }
        let cell = map.cell();
        let n = self.side as isize;
        let span = |v: f32| {
            let lo = ((v - reach + map.half()) / cell).floor() as isize;
            let hi = ((v + reach + map.half()) / cell).floor() as isize + 1;
            (lo.clamp(0, n) as usize, hi.clamp(0, n) as usize)
        };
        self.stamp(map, radius, span(centre.x), span(centre.y));
    }

    /// Stamps the discs of the occupied cells not yet stamped in columns `cols` and rows
    /// `rows` (half-open ranges); starts from the world's edge when the radius is new.
    fn stamp(
        &mut self,
        map: &OccupancyMap,
        radius: f32,
        cols: (usize, usize),
        rows: (usize, usize),
    ) {
        debug_assert_eq!(map.side(), self.side);
        let side = self.side as isize;
        let cell = map.cell();
        let reach = (radius / cell).ceil() as isize;
        let r2 = (radius / cell) * (radius / cell);
        let mark = |c: isize, r: isize, blocked: &mut Vec<bool>| {
            for dr in -reach..=reach {
                for dc in -reach..=reach {
                    if ((dr * dr + dc * dc) as f32) > r2 {
                        continue;
                    }
                    let (cc, rr) = (c + dc, r + dr);
                    if cc >= 0 && rr >= 0 && cc < side && rr < side {
                        blocked[(rr * side + cc) as usize] = true;
                    }
                }
            }
        };
        if self.radius != Some(radius) {
            // The world's edge is a wall too: its margin, computed once per radius.
            if self.edge_radius != Some(radius) {
                self.edge.fill(false);
                for k in 0..side {
                    for (c, r) in [(k, -1), (k, side), (-1, k), (side, k)] {
                        mark(c, r, &mut self.edge);
                    }
                }
                self.edge_radius = Some(radius);
            }
            self.blocked.copy_from_slice(&self.edge);
            self.stamped.fill(false);
            self.radius = Some(radius);
            return self.stamp(map, radius, (0, self.side), (0, self.side));
        }
        let cells = map.cells();
        for r in rows.0..rows.1 {
            for c in cols.0..cols.1 {
                let i = r * self.side + c;
                if cells[i] & OCCUPIED != 0 && !self.stamped[i] {
                    self.stamped[i] = true;
                    mark(c as isize, r as isize, &mut self.blocked);
                }
            }
        }
    }

    /// Forgets every stamp (the map was cleared or replaced); the grid is kept.
    pub fn clear(&mut self) {
        self.radius = None;
    }

    /// Seen free and outside every inflated obstacle.
    pub fn traversable(&self, map: &OccupancyMap, (c, r): Cell) -> bool {
        let i = r * self.side + c;
        map.cells()[i] & FREE != 0 && !self.blocked[i]
    }

    /// Inside the grid and neither seen free nor occupied.
    pub fn unknown(map: &OccupancyMap, c: isize, r: isize) -> bool {
        let n = map.side() as isize;
        c >= 0 && r >= 0 && c < n && r < n && map.get(c, r) & (FREE | OCCUPIED) == 0
    }

    /// Traversable, with an unknown four-neighbour.
    pub fn is_frontier(&self, map: &OccupancyMap, cell: Cell) -> bool {
        let (c, r) = (cell.0 as isize, cell.1 as isize);
        self.traversable(map, cell)
            && [(1, 0), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .any(|(dc, dr)| Self::unknown(map, c + dc, r + dr))
    }

    /// The traversable 8-neighbours of `cell` with their costs (10 straight, 14
    /// diagonal; a diagonal needs both of its sides). `start` and `end` count as
    /// traversable, so a UAV inside an inflated margin can still leave it and a goal
    /// inside one (the target's cell) can be entered; with `escape`, so do the seen-free
    /// cells within [`ESCAPE`] metres of `start` along each axis (a square), except the
    /// world's outermost cells: a UAV boxed in by the margins of what it has just seen
    /// can still leave, at the risk of grazing what it saw.
    pub fn neighbours(
        &self,
        map: &OccupancyMap,
        cell: Cell,
        start: Cell,
        end: Option<Cell>,
        escape: bool,
    ) -> impl Iterator<Item = (Cell, u32)> {
        let n = self.side as isize;
        let reach = (ESCAPE / map.cell()) as usize;
        let ok = |c: isize, r: isize| {
            c >= 0 && r >= 0 && c < n && r < n && {
                let cell = (c as usize, r as usize);
                cell == start
                    || Some(cell) == end
                    || self.traversable(map, cell)
                    || (escape
                        && cell.0.abs_diff(start.0).max(cell.1.abs_diff(start.1)) <= reach
                        && (1..n as usize - 1).contains(&cell.0)
                        && (1..n as usize - 1).contains(&cell.1)
                        && map.cells()[cell.1 * self.side + cell.0] & (FREE | OCCUPIED) == FREE)
            }
        };
        let (c, r) = (cell.0 as isize, cell.1 as isize);
        // A fixed array, not a `Vec`: searches call this once per cell they expand.
        let mut out = [((0, 0), 0); 8];
        let mut len = 0;
        for (dc, dr) in [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ] {
            if !ok(c + dc, r + dr) {
                continue;
            }
            let diagonal = dc != 0 && dr != 0;
            if diagonal && !(ok(c + dc, r) && ok(c, r + dr)) {
                continue;
            }
            out[len] = (
                ((c + dc) as usize, (r + dr) as usize),
                if diagonal { 14 } else { 10 },
            );
            len += 1;
        }
        out.into_iter().take(len)
    }

    /// The nearest frontier other than `start` for which `skip` is false, by path length
    /// (Dijkstra), and the path to it (from `start`, both ends included).
    pub fn nearest_frontier(
        &mut self,
        map: &OccupancyMap,
        start: Cell,
        escape: bool,
        skip: impl Fn(Cell) -> bool,
    ) -> Option<Vec<Cell>> {
        let mut s = std::mem::take(&mut self.scratch);
        let side = self.side;
        let at = |c: Cell| (c.1 * side + c.0) as u32;
        let cell = |i: u32| (i as usize % side, i as usize / side);
        s.begin(side * side);
        s.relax(at(start), u32::MAX, 0);
        s.heap.push(Entry {
            cost: 0,
            at: at(start),
        });
        let mut found = None;
        while let Some(Entry { cost, at: i }) = s.heap.pop() {
            let node = cell(i);
            if node != start && self.is_frontier(map, node) && !skip(node) {
                found = Some(i);
                break;
            }
            if cost > s.cost[i as usize] {
                continue;
            }
            for (next, step) in self.neighbours(map, node, start, None, escape) {
                let (j, c) = (at(next), cost + step);
                if s.relax(j, i, c) {
                    s.heap.push(Entry { cost: c, at: j });
                }
            }
        }
        let path = found.map(|i| s.path_to(i, cell));
        self.scratch = s;
        path
    }

    /// The shortest path from `start` to `end` (A*, both ends included).
    pub fn path(
        &mut self,
        map: &OccupancyMap,
        start: Cell,
        end: Cell,
        escape: bool,
    ) -> Option<Vec<Cell>> {
        let mut s = std::mem::take(&mut self.scratch);
        let side = self.side;
        let at = |c: Cell| (c.1 * side + c.0) as u32;
        let cell = |i: u32| (i as usize % side, i as usize / side);
        let h = |(c, r): Cell| {
            let (dc, dr) = (c.abs_diff(end.0) as u32, r.abs_diff(end.1) as u32);
            10 * dc.max(dr) + 4 * dc.min(dr)
        };
        s.begin(side * side);
        s.relax(at(start), u32::MAX, 0);
        s.open.push(Estimate {
            estimate: 0,
            cost: 0,
            at: at(start),
        });
        let mut found = None;
        while let Some(Estimate { cost, at: i, .. }) = s.open.pop() {
            let node = cell(i);
            if node == end {
                found = Some(i);
                break;
            }
            if cost > s.cost[i as usize] {
                continue;
            }
            for (next, step) in self.neighbours(map, node, start, Some(end), escape) {
                let (j, c) = (at(next), cost + step);
                if s.relax(j, i, c) {
                    s.open.push(Estimate {
                        estimate: c + h(next),
                        cost: c,
                        at: j,
                    });
                }
            }
        }
        let path = found.map(|i| s.path_to(i, cell));
        self.scratch = s;
        path
    }

    /// Whether the straight segment from `a` to `b` stays in traversable cells (or the
    /// cells of `a` and `b`), sampled at a quarter cell.
    pub fn clear_line(&self, map: &OccupancyMap, a: Vec2, b: Vec2) -> bool {
        let (ca, cb) = (map.cell_of(a), map.cell_of(b));
        let d = (b - a).length();
        let samples = (d / (0.25 * map.cell())).ceil() as usize;
        (0..=samples).all(|k| {
            let p = a + (b - a).scale(k as f32 / samples.max(1) as f32);
            match map.cell_of(p) {
                Some(c) => Some(c) == ca || Some(c) == cb || self.traversable(map, c),
                None => false,
            }
        })
    }

    /// The farthest cell centre of `path` in straight traversable sight of `pos` (its
    /// second cell at least; `pos` for a path of one cell).
    pub fn aim(&self, map: &OccupancyMap, pos: Vec2, path: &[Cell]) -> Vec2 {
        let mut best = path.get(1).map(|&(c, r)| map.centre(c, r)).unwrap_or(pos);
        for &(c, r) in path.iter().skip(2) {
            let p = map.centre(c, r);
            if self.clear_line(map, pos, p) {
                best = p;
            } else {
                break;
            }
        }
        best
    }
}

/// Numbers the guide adds to an observation ([`Guide::features`]).
pub const GUIDE_DIM: usize = 5;

/// The names of the guide's numbers, in order.
pub const GUIDE_FEATURES: [&str; GUIDE_DIM] = [
    "has waypoint",
    "cos bearing",
    "sin bearing",
    "distance / ray length",
    "waypoint is the target",
];

/// The guide observation (`[guide]` in the config; off when absent, so the paper's
/// observation and every existing config are unchanged): the waypoint the frontier
/// explorer's plan flies to next, from the UAV's own map, as [`GUIDE_DIM`] numbers after
/// the state (and the map window, with `[map]`). A planner over the observation's own
/// readings: it knows nothing a pilot could not have remembered.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuideConfig {
    /// Side of the guide's map cells, metres (0.25 to 2; the frontier pilot's 0.5).
    pub cell: f32,
    /// Clearance planned beyond the UAV's radius, metres (0 to 2; the frontier
    /// pilot's 0.35).
    pub margin: f32,
    /// Whether the env adds the guide's follower action ([`Guide::follower_action`]) to
    /// every action it is given before clipping: a learned pilot then acts as a residual
    /// on the plan (off, and not written, by default: the action is used as given).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub follow: bool,
    /// With `follow`, the largest residual: each number of the action is clipped to
    /// `[-1, 1]` and multiplied by this (`0 < s <= 1`) before the follower's action is
    /// added. Below 1 a residual cannot cancel the follower's turn on the spot (its turn is
    /// +-1 there), so the plan keeps moving the UAV. Absent (the default, and not
    /// written), the action is added as given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residual_scale: Option<f32>,
}

impl Default for GuideConfig {
    /// The frontier pilot's grid and clearance.
    fn default() -> Self {
        Self {
            cell: 0.5,
            margin: 0.35,
            follow: false,
            residual_scale: None,
        }
    }
}

impl GuideConfig {
    /// Checks the fields, naming the first bad one (`guide.cell`, `guide.margin`,
    /// `guide.residual_scale`, which needs `guide.follow`).
    pub fn validate(&self) -> Result<(), crate::error::ConfigError> {
        crate::error::within("guide.cell", self.cell, 0.25, false, 2.0)?;
        crate::error::within("guide.margin", self.margin, 0.0, false, 2.0)?;
        if let Some(s) = self.residual_scale {
            crate::error::within("guide.residual_scale", s, 0.0, true, 1.0)?;
            if !self.follow {
                return Err(crate::error::ConfigError::new(
                    "guide.residual_scale",
                    s,
                    "scales the residual on the follower: it needs guide.follow = true",
                ));
            }
        }
        Ok(())
    }

    /// The action the env flies with `follow`: the residual `action` (scaled by
    /// `residual_scale` when set) plus the follower's `base`.
    pub fn followed(&self, action: [f32; 2], base: [f32; 2]) -> [f32; 2] {
        let r = |a: f32| match self.residual_scale {
            Some(s) => s * crate::flight::clip_action(a),
            None => a,
        };
        [r(action[0]) + base[0], r(action[1]) + base[1]]
    }
}

/// One episode's guide: its map, the planner over it, and this step's numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Guide {
    map: OccupancyMap,
    planner: Planner,
    radius: f32,
    /// Whether the last scan's rays saw the target (then the waypoint is straight at it).
    in_sight: bool,
    features: [f32; GUIDE_DIM],
}

impl Guide {
    /// An empty guide over `[-half, half]^2` for a UAV of `uav_radius` metres.
    pub fn new(cfg: &GuideConfig, half: f32, uav_radius: f32) -> Self {
        let map = OccupancyMap::new(half, cfg.cell);
        let planner = Planner::new(&map);
        Self {
            map,
            planner,
            radius: uav_radius + cfg.margin,
            in_sight: false,
            features: [0.0; GUIDE_DIM],
        }
    }

    /// Whether this guide was made for these settings (a new episode may keep it).
    pub fn fits(&self, cfg: &GuideConfig, half: f32, uav_radius: f32) -> bool {
        self.map.half() == half
            && self.map.cell() == cfg.cell
            && self.radius == uav_radius + cfg.margin
    }

    /// Forgets everything (a new episode).
    pub fn clear(&mut self) {
        self.map.clear();
        self.planner.clear();
        self.in_sight = false;
        self.features = [0.0; GUIDE_DIM];
    }

    /// The guide's own map.
    pub fn map(&self) -> &OccupancyMap {
        &self.map
    }

    /// Puts the map back (checkpoint restore) and recomputes the waypoint for the UAV at
    /// `pos` facing `heading` with rays of `length` metres, after an [`Guide::update`]
    /// with the scan of that pose (which says whether the target is in sight).
    pub fn restore(
        &mut self,
        snap: &crate::map::MapSnapshot,
        pos: Vec2,
        heading: f32,
        length: f32,
    ) -> Result<(), String> {
        self.map.restore(snap)?;
        self.planner.clear();
        self.planner.refresh(&self.map, self.radius);
        self.plan(pos, heading, length);
        Ok(())
    }

    /// Adds a scan to the map and plans the waypoint from the scan's pose.
    pub fn update(&mut self, scan: &Scan<'_>) {
        self.map.integrate(scan);
        self.in_sight = scan.hits.iter().any(|h| h.kind == HitKind::Target);
        // A scan marks nothing beyond its rays' length plus the cast's radius.
        let reach = scan.length + scan.cast_radius + 2.0 * self.map.cell();
        self.planner
            .refresh_near(&self.map, self.radius, scan.pos, reach);
        self.plan(scan.pos, scan.heading, scan.length);
    }

    /// The action that flies this step's waypoint (`(speed, turn)` in `[-1, 1]`, eq. 5's
    /// units): turn towards it, on the spot when the turn is beyond `max_turn` radians,
    /// else fly the rest of the way or the largest step (`step` metres), whichever is
    /// shorter; with no waypoint, turn on the spot to the left to look for one. The rule
    /// `crates/sim/tests/guide_observation.rs` flies to the target in 95-100% of episodes.
    pub fn follower_action(&self, max_turn: f32, step: f32, length: f32) -> [f32; 2] {
        let g = &self.features;
        if g[0] == 0.0 {
            return [-1.0, 1.0];
        }
        let turn = g[2].atan2(g[1]);
        if turn.abs() > max_turn || step <= 0.0 || max_turn <= 0.0 {
            return [-1.0, turn.signum()];
        }
        let dist = (g[3] * length).min(step);
        [2.0 * dist / step - 1.0, turn / max_turn]
    }

    /// This step's numbers ([`GUIDE_FEATURES`]): all 0 when there is no waypoint.
    pub fn features(&self) -> &[f32; GUIDE_DIM] {
        &self.features
    }

    /// The rule: to the target if the map holds a sighting, straight while a ray sees it
    /// now (the frontier pilot's step 2), else along the A* path's farthest cell in sight
    /// (straight when no path is known); else towards the nearest frontier not yet visited
    /// (a visited frontier's unknown side lies outside the fan), the search repeated
    /// across the margin near the UAV when the first finds none (the frontier pilot's
    /// escape). No waypoint when neither exists.
    fn plan(&mut self, pos: Vec2, heading: f32, length: f32) {
        self.features = [0.0; GUIDE_DIM];
        let Some(here) = self.map.cell_of(pos) else {
            return;
        };
        let map = &self.map;
        let waypoint = if let Some(t) = map.target() {
            let path = match map.cell_of(t.pos) {
                Some(cell) if !self.in_sight => self.planner.path(map, here, cell, false),
                _ => None,
            };
            let to = match path {
                Some(path) if path.len() > 2 => self.planner.aim(map, pos, &path),
                _ => t.pos,
            };
            Some((to, 1.0))
        } else {
            let visited = |(c, r): Cell| map.cells()[r * map.side() + c] & VISITED != 0;
            let mut found = None;
            for escape in [false, true] {
                found = self.planner.nearest_frontier(map, here, escape, visited);
                if found.is_some() {
                    break;
                }
            }
            found.map(|path| (self.planner.aim(map, pos, &path), 0.0))
        };
        if let Some((to, is_target)) = waypoint {
            let d = to - pos;
            let bearing = wrap_angle(d.y.atan2(d.x) - heading);
            self.features = [
                1.0,
                bearing.cos(),
                bearing.sin(),
                (d.length() / length.max(1e-6)).min(1.0),
                is_target,
            ];
        }
    }
}
