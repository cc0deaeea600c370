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
use pathfinding::directed::astar::astar;
use pathfinding::directed::dijkstra::{build_path, dijkstra_partial};
use serde::{Deserialize, Serialize};

/// A grid cell `(column, row)`.
pub type Cell = (usize, usize);

/// How far from the UAV, metres, a search that found nothing may cross the margin on
/// seen-free cells ([`Planner::neighbours`] with `escape`): a little more than the
/// margin's reach.
pub const ESCAPE: f32 = 1.5;

/// The inflated obstacles of an [`OccupancyMap`] and the searches over them.
#[derive(Clone, Debug, PartialEq)]
pub struct Planner {
    /// Cells within the inflated radius of an occupied cell (or of the world's edge).
    blocked: Vec<bool>,
    /// Occupied cells when `blocked` was last computed.
    occupied: usize,
    side: usize,
}

impl Planner {
    /// A planner for maps of `map`'s grid, nothing blocked until [`Planner::refresh`].
    pub fn new(map: &OccupancyMap) -> Self {
        Self {
            blocked: vec![false; map.side() * map.side()],
            occupied: 0,
            side: map.side(),
        }
    }

    /// Recomputes the inflated obstacles (`radius` metres around each occupied cell and
    /// beyond the world's edge) when the map's occupied cells changed. Occupied is sticky
    /// in the map, so the count says whether they did.
    pub fn refresh(&mut self, map: &OccupancyMap, radius: f32) {
        debug_assert_eq!(map.side(), self.side);
        let occupied = map.cells().iter().filter(|&&c| c & OCCUPIED != 0).count();
        if occupied == self.occupied && occupied > 0 {
            return;
        }
        self.occupied = occupied;
        let side = self.side as isize;
        let cell = map.cell();
        let reach = (radius / cell).ceil() as isize;
        let r2 = (radius / cell) * (radius / cell);
        self.blocked.fill(false);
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
        for (i, &v) in map.cells().iter().enumerate() {
            if v & OCCUPIED != 0 {
                let (c, r) = ((i as isize) % side, (i as isize) / side);
                mark(c, r, &mut self.blocked);
            }
        }
        // The world's edge is a wall too.
        for k in 0..side {
            for (c, r) in [(k, -1), (k, side), (-1, k), (side, k)] {
                mark(c, r, &mut self.blocked);
            }
        }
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
    ) -> Vec<(Cell, u32)> {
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
        let mut out = Vec::with_capacity(8);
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
            out.push((
                ((c + dc) as usize, (r + dr) as usize),
                if diagonal { 14 } else { 10 },
            ));
        }
        out
    }

    /// The nearest frontier other than `start` for which `skip` is false, by path length
    /// (Dijkstra), and the path to it (from `start`, both ends included).
    pub fn nearest_frontier(
        &self,
        map: &OccupancyMap,
        start: Cell,
        escape: bool,
        skip: impl Fn(Cell) -> bool,
    ) -> Option<Vec<Cell>> {
        let (parents, found) = dijkstra_partial(
            &start,
            |&c| self.neighbours(map, c, start, None, escape),
            |&c| c != start && self.is_frontier(map, c) && !skip(c),
        );
        found.map(|end| build_path(&end, &parents))
    }

    /// The shortest path from `start` to `end` (A*, both ends included).
    pub fn path(
        &self,
        map: &OccupancyMap,
        start: Cell,
        end: Cell,
        escape: bool,
    ) -> Option<Vec<Cell>> {
        let h = |&(c, r): &Cell| {
            let (dc, dr) = (c.abs_diff(end.0) as u32, r.abs_diff(end.1) as u32);
            10 * dc.max(dr) + 4 * dc.min(dr)
        };
        astar(
            &start,
            |&c| self.neighbours(map, c, start, Some(end), escape),
            h,
            |&c| c == end,
        )
        .map(|(p, _)| p)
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
}

impl Default for GuideConfig {
    /// The frontier pilot's grid and clearance.
    fn default() -> Self {
        Self {
            cell: 0.5,
            margin: 0.35,
        }
    }
}

impl GuideConfig {
    /// Checks the fields, naming the first bad one (`guide.cell`, `guide.margin`).
    pub fn validate(&self) -> Result<(), crate::error::ConfigError> {
        crate::error::within("guide.cell", self.cell, 0.25, false, 2.0)?;
        crate::error::within("guide.margin", self.margin, 0.0, false, 2.0)
    }
}

/// One episode's guide: its map, the planner over it, and this step's numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Guide {
    map: OccupancyMap,
    planner: Planner,
    radius: f32,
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
        self.planner = Planner::new(&self.map);
        self.features = [0.0; GUIDE_DIM];
    }

    /// The guide's own map.
    pub fn map(&self) -> &OccupancyMap {
        &self.map
    }

    /// Puts the map back (checkpoint restore) and recomputes the waypoint for the UAV at
    /// `pos` facing `heading` with rays of `length` metres.
    pub fn restore(
        &mut self,
        snap: &crate::map::MapSnapshot,
        pos: Vec2,
        heading: f32,
        length: f32,
    ) -> Result<(), String> {
        self.map.restore(snap)?;
        self.planner = Planner::new(&self.map);
        self.plan(pos, heading, length);
        Ok(())
    }

    /// Adds a scan to the map and plans the waypoint from the scan's pose.
    pub fn update(&mut self, scan: &Scan<'_>) {
        self.map.integrate(scan);
        self.plan(scan.pos, scan.heading, scan.length);
    }

    /// This step's numbers ([`GUIDE_FEATURES`]): all 0 when there is no waypoint.
    pub fn features(&self) -> &[f32; GUIDE_DIM] {
        &self.features
    }

    /// The rule: to a target sighting if the map holds one (along the A* path's farthest
    /// cell in sight, or straight when no path is known); else towards the nearest
    /// frontier not yet visited (a visited frontier's unknown side lies outside the
    /// fan), the search repeated across the margin near the UAV when the first finds
    /// none (the frontier pilot's escape). No waypoint when neither exists.
    fn plan(&mut self, pos: Vec2, heading: f32, length: f32) {
        self.planner.refresh(&self.map, self.radius);
        self.features = [0.0; GUIDE_DIM];
        let Some(here) = self.map.cell_of(pos) else {
            return;
        };
        let (map, planner) = (&self.map, &self.planner);
        let waypoint = if let Some(t) = map.target() {
            let to = map
                .cell_of(t.pos)
                .and_then(|cell| planner.path(map, here, cell, false))
                .filter(|path| path.len() > 2)
                .map_or(t.pos, |path| planner.aim(map, pos, &path));
            Some((to, 1.0))
        } else {
            let visited = |(c, r): Cell| map.cells()[r * map.side() + c] & VISITED != 0;
            [false, true]
                .into_iter()
                .find_map(|escape| planner.nearest_frontier(map, here, escape, visited))
                .map(|path| (planner.aim(map, pos, &path), 0.0))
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
