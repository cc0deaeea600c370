//! A map built from what the UAV has seen: the one implementation behind the `frontier`
//! pilot (`reppo_pilots::Frontier`) and the map observation (`[map]`, a window of it in
//! every observation), so that both read the world the same way (issue 42).
//!
//! # What goes in
//! Only what a learned pilot observes: each ray's reading (void / obstacle / target and
//! the distance its sphere travelled, [`RayHit`]) at its known angle in the fan, and the
//! pose. Nothing of the layout. A ray of a sphere cast of radius `r` that reports
//! distance `d` says that the sphere's path from the UAV to `d` is free, and, when it hit
//! something, that the thing is about `r` beyond the sphere's centre. So each reading
//! marks as *seen free* the cells whose centres lie on the ray's centre line or within
//! half the cast radius of it, up to `d` (the ray's length for void); an obstacle reading
//! marks the cell at `d + r` along the ray *occupied*; a target reading records the
//! target's centre at `d + r + target.radius` along the ray (the nearest sighting is
//! kept, the closest being the most exact). The cell under the UAV is *visited* (and
//! free).
//!
//! # Rules that keep it deterministic and simple
//! * Occupied is sticky: a later free reading never clears it (a grazing contact can mark
//!   a free cell occupied; that costs a pilot a detour, never a collision).
//! * Cells outside the world's square `[-half, half]^2` are read as occupied (the world's
//!   size is a config fact, like the sensor's geometry; the walls themselves are seen).
//! * Integration is in ray order, in `f32`, with no randomness: the same readings give
//!   the same bytes.

use crate::geometry::Vec2;
use crate::sensor::{HitKind, RayHit};
use serde::{Deserialize, Serialize};

/// A cell has been seen free (a ray's sphere passed through it).
pub const FREE: u8 = 1;
/// A cell holds an obstacle (a ray's sphere touched something there).
pub const OCCUPIED: u8 = 2;
/// The UAV has been in the cell.
pub const VISITED: u8 = 4;
/// The target's centre was seen in the cell.
pub const TARGET: u8 = 8;

/// The channels of a map window ([`OccupancyMap::window`]), in order.
pub const WINDOW_CHANNELS: [&str; 4] = ["occupied", "free", "visited", "target"];

/// The map observation (`[map]` in the config; off when the section is absent, so the
/// paper's observation and every existing config are unchanged): a `window x window`
/// view of the UAV's own [`OccupancyMap`] (cells of `cell` metres, in its heading frame,
/// [`OccupancyMap::window`]) appended to every observation after the state, as
/// [`WINDOW_CHANNELS`] channel-major 0/1 numbers. Built only from the observation's own
/// readings (under sensor noise, the perturbed ones) and poses, so it holds nothing a
/// recurrent pilot could not have remembered; it does not fade.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MapObsConfig {
    /// Cells a side of the window (odd, so the UAV sits in its centre cell; 3 to 31).
    pub window: u32,
    /// Side of a map cell and of a window cell, metres (0.5 to 4).
    pub cell: f32,
}

impl Default for MapObsConfig {
    /// A 9 x 9 window of 2 m cells: 18 m a side, a little more than the paper's 13 m rays
    /// reach ahead, 324 numbers.
    fn default() -> Self {
        Self {
            window: 9,
            cell: 2.0,
        }
    }
}

impl MapObsConfig {
    /// Numbers the window adds to an observation: 4 channels of `window^2` cells.
    pub fn dim(&self) -> usize {
        WINDOW_CHANNELS.len() * (self.window as usize).pow(2)
    }

    /// Checks the fields, naming the first bad one (`map.window`, `map.cell`).
    pub fn validate(&self) -> Result<(), crate::error::ConfigError> {
        crate::error::count("map.window", self.window, 3, 31)?;
        if self.window.is_multiple_of(2) {
            return Err(crate::error::ConfigError::new(
                "map.window",
                self.window,
                "must be odd (the UAV sits in the window's centre cell)",
            ));
        }
        crate::error::within("map.cell", self.cell, 0.5, false, 4.0)
    }
}

/// Where the target was seen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetSighting {
    /// Its centre, estimated from the reading (metres, world frame).
    pub pos: Vec2,
    /// The distance the reading's sphere travelled (smaller is more exact).
    pub range: f32,
}

/// One step's readings, in the frame the map is kept in (see the module docs).
#[derive(Clone, Copy, Debug)]
pub struct Scan<'a> {
    /// The UAV's position.
    pub pos: Vec2,
    /// Its heading, radians.
    pub heading: f32,
    /// Each ray's angle from the heading, radians (`RaySensor::offsets`).
    pub offsets: &'a [f32],
    /// Each ray's reading, in the same order.
    pub hits: &'a [RayHit],
    /// The sensor's reach, metres (a void ray is free up to here).
    pub length: f32,
    /// The sphere cast's radius, metres.
    pub cast_radius: f32,
    /// The target's radius, metres (its centre lies this much beyond the contact).
    pub target_radius: f32,
}

/// What a checkpoint keeps of an [`OccupancyMap`] (a slot's map observation, resumed
/// byte-identical): its cells as one hex digit each (the flags' sum), row by row, and
/// the nearest target sighting.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapSnapshot {
    /// One hex digit per cell, `side * side` of them.
    pub cells: String,
    /// The nearest target sighting, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<TargetSighting>,
}

/// An occupancy grid over the world's square, built from scans (module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OccupancyMap {
    cell: f32,
    half: f32,
    side: usize,
    cells: Vec<u8>,
    target: Option<TargetSighting>,
}

impl OccupancyMap {
    /// An empty map of cells of `cell` metres over `[-half, half]^2` (`ceil(2 half /
    /// cell)` cells a side; at most 4096).
    ///
    /// # Panics
    /// If `cell` or `half` is not positive and finite, or the grid would be larger.
    pub fn new(half: f32, cell: f32) -> Self {
        assert!(
            cell.is_finite() && cell > 0.0 && half.is_finite() && half > 0.0,
            "OccupancyMap::new: half {half} and cell {cell} must be positive"
        );
        let side = (2.0 * half / cell).ceil() as usize;
        assert!(side <= 4096, "OccupancyMap::new: {side} cells a side");
        Self {
            cell,
            half,
            side,
            cells: vec![0; side * side],
            target: None,
        }
    }

    /// The map as a checkpoint keeps it.
    pub fn snapshot(&self) -> MapSnapshot {
        const HEX: &[u8; 16] = b"0123456789abcdef";
        MapSnapshot {
            cells: self
                .cells
                .iter()
                .map(|&c| HEX[usize::from(c & 15)] as char)
                .collect(),
            target: self.target,
        }
    }

    /// Puts the map back in the state of `snap`, or says why it cannot be this map's
    /// (another size, or a character that is not a hex digit); nothing changes then.
    pub fn restore(&mut self, snap: &MapSnapshot) -> Result<(), String> {
        if snap.cells.len() != self.cells.len() {
            return Err(format!(
                "a map of {} cells, this world's has {}",
                snap.cells.len(),
                self.cells.len()
            ));
        }
        let cells = snap
            .cells
            .chars()
            .map(|c| c.to_digit(16).map(|d| d as u8))
            .collect::<Option<Vec<u8>>>()
            .ok_or("a map cell that is not a hex digit")?;
        self.cells = cells;
        self.target = snap.target;
        Ok(())
    }

    /// Forgets everything (a new episode); the grid is kept.
    pub fn clear(&mut self) {
        self.cells.fill(0);
        self.target = None;
    }

    /// Cell size, metres.
    pub fn cell(&self) -> f32 {
        self.cell
    }

    /// Cells a side.
    pub fn side(&self) -> usize {
        self.side
    }

    /// Half the side of the square covered, metres.
    pub fn half(&self) -> f32 {
        self.half
    }

    /// Every cell's flags, row-major from the south-west corner (`index = row * side +
    /// column`, rows along `y`).
    pub fn cells(&self) -> &[u8] {
        &self.cells
    }

    /// The nearest target sighting so far.
    pub fn target(&self) -> Option<TargetSighting> {
        self.target
    }

    /// Drops the target sighting (a pilot that reached it without finding the target
    /// looks again; the next reading of the target sets a fresh one). The cells flagged
    /// [`TARGET`] stay: they are what was seen.
    pub fn forget_target(&mut self) {
        self.target = None;
    }

    /// The cell `(column, row)` holding `p`, `None` outside the square.
    pub fn cell_of(&self, p: Vec2) -> Option<(usize, usize)> {
        let x = (p.x + self.half) / self.cell;
        let y = (p.y + self.half) / self.cell;
        // Truncation is the floor at and above 0 (and a call cheaper than `floor`'s on
        // x86-64's baseline); below 0, and NaN, is outside.
        if !(x >= 0.0 && y >= 0.0) {
            return None;
        }
        let (c, r) = (x as usize, y as usize);
        (c < self.side && r < self.side).then_some((c, r))
    }

    /// The centre of cell `(column, row)`.
    pub fn centre(&self, col: usize, row: usize) -> Vec2 {
        Vec2::new(
            -self.half + (col as f32 + 0.5) * self.cell,
            -self.half + (row as f32 + 0.5) * self.cell,
        )
    }

    /// The flags of cell `(column, row)`; [`OCCUPIED`] outside the grid.
    pub fn get(&self, col: isize, row: isize) -> u8 {
        let n = self.side as isize;
        if col < 0 || row < 0 || col >= n || row >= n {
            OCCUPIED
        } else {
            self.cells[row as usize * self.side + col as usize]
        }
    }

    /// The flags at point `p`; [`OCCUPIED`] outside the square.
    pub fn at(&self, p: Vec2) -> u8 {
        match self.cell_of(p) {
            Some((c, r)) => self.cells[r * self.side + c],
            None => OCCUPIED,
        }
    }

    fn mark(&mut self, p: Vec2, flag: u8) {
        let Some((c, r)) = self.cell_of(p) else {
            return;
        };
        let v = &mut self.cells[r * self.side + c];
        if flag == OCCUPIED {
            *v = (*v & !FREE) | OCCUPIED;
        } else if flag == FREE {
            if *v & OCCUPIED == 0 {
                *v |= FREE;
            }
        } else {
            *v |= flag;
        }
    }

    /// Adds one step's readings (module docs).
    pub fn integrate(&mut self, scan: &Scan<'_>) {
        debug_assert_eq!(scan.offsets.len(), scan.hits.len());
        // Lines at the centre and at half the cast radius to each side, sampled at a
        // quarter cell, so a strip about one cast radius wide is marked free.
        let w = 0.5 * scan.cast_radius;
        let step = 0.25 * self.cell;
        for (off, hit) in scan.offsets.iter().zip(scan.hits) {
            let a = scan.heading + off;
            let dir = Vec2::new(a.cos(), a.sin());
            let side = Vec2::new(-dir.y, dir.x);
            let free_to = match hit.kind {
                HitKind::Void => scan.length,
                _ => hit.distance,
            };
            let samples = (free_to / step).floor() as usize;
            for k in 0..=samples {
                let t = (k as f32 * step).min(free_to);
                let on = scan.pos + dir.scale(t);
                self.mark(on, FREE);
                if w > 0.0 {
                    self.mark(on + side.scale(w), FREE);
                    self.mark(on - side.scale(w), FREE);
                }
            }
            match hit.kind {
                HitKind::Void => {}
                HitKind::Obstacle => self.mark(
                    scan.pos + dir.scale(hit.distance + scan.cast_radius),
                    OCCUPIED,
                ),
                HitKind::Target => {
                    let pos =
                        scan.pos + dir.scale(hit.distance + scan.cast_radius + scan.target_radius);
                    if self.target.is_none_or(|t| hit.distance < t.range) {
                        self.target = Some(TargetSighting {
                            pos,
                            range: hit.distance,
                        });
                    }
                    self.mark(pos, TARGET);
                }
            }
        }
        self.visit(scan.pos);
    }

    /// Marks the cell at `p` occupied (a planner's own knowledge that is not a ray's
    /// reading: the frontier explorer marks where its sensor went blind).
    pub fn mark_occupied(&mut self, p: Vec2) {
        self.mark(p, OCCUPIED);
    }

    /// Marks the cell under the UAV visited (and free).
    pub fn visit(&mut self, pos: Vec2) {
        self.mark(pos, FREE);
        self.mark(pos, VISITED);
    }

    /// A `k x k` window of the map around `pos` in the UAV's frame (rows ahead of it,
    /// columns to its left), each of [`WINDOW_CHANNELS`] as 0 or 1, written
    /// channel-major (`out[ch * k * k + row * k + col]`); window cells of `cell` metres
    /// sample the map at their centres. Outside the world is occupied.
    ///
    /// The heading frame, like the rays: what is ahead is always in the same numbers, so
    /// a network need not learn every rotation of the same scene.
    ///
    /// # Panics
    /// If `out` is not `4 k^2` long.
    pub fn window(&self, pos: Vec2, heading: f32, k: usize, cell: f32, out: &mut [f32]) {
        assert_eq!(out.len(), WINDOW_CHANNELS.len() * k * k, "map window size");
        let (fwd, left) = (
            Vec2::new(heading.cos(), heading.sin()),
            Vec2::new(-heading.sin(), heading.cos()),
        );
        let mid = 0.5 * k as f32;
        let kk = k * k;
        for row in 0..k {
            let ahead = (row as f32 + 0.5 - mid) * cell;
            for col in 0..k {
                let lateral = (col as f32 + 0.5 - mid) * cell;
                let v = self.at(pos + fwd.scale(ahead) + left.scale(lateral));
                let i = row * k + col;
                out[i] = f32::from(v & OCCUPIED != 0);
                out[kk + i] = f32::from(v & FREE != 0);
                out[2 * kk + i] = f32::from(v & VISITED != 0);
                out[3 * kk + i] = f32::from(v & TARGET != 0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan<'a>(pos: Vec2, heading: f32, offsets: &'a [f32], hits: &'a [RayHit]) -> Scan<'a> {
        Scan {
            pos,
            heading,
            offsets,
            hits,
            length: 13.0,
            cast_radius: 0.5,
            target_radius: 0.5,
        }
    }

    #[test]
    fn a_void_ray_frees_its_length_and_an_obstacle_ray_marks_beyond_its_sphere() {
        let mut m = OccupancyMap::new(20.0, 0.5);
        let hits = [
            RayHit {
                kind: HitKind::Void,
                distance: 13.0,
            },
            RayHit {
                kind: HitKind::Obstacle,
                distance: 4.0,
            },
        ];
        // Ray 0 east, ray 1 north.
        let offsets = [0.0, std::f32::consts::FRAC_PI_2];
        m.integrate(&scan(Vec2::new(0.0, 0.0), 0.0, &offsets, &hits));
        assert_ne!(m.at(Vec2::new(12.9, 0.1)) & FREE, 0);
        assert_eq!(m.at(Vec2::new(14.0, 0.1)) & FREE, 0, "past the ray's reach");
        assert_ne!(m.at(Vec2::new(0.1, 3.9)) & FREE, 0);
        assert_ne!(m.at(Vec2::new(0.1, 4.6)) & OCCUPIED, 0);
        assert_eq!(m.at(Vec2::new(0.1, 4.6)) & FREE, 0);
        assert_ne!(m.at(Vec2::new(0.1, 0.1)) & VISITED, 0);
        // Outside the square reads as occupied.
        assert_eq!(m.at(Vec2::new(30.0, 0.0)), OCCUPIED);
        // Occupied is sticky: a later ray through the cell does not free it.
        let across = [RayHit {
            kind: HitKind::Void,
            distance: 13.0,
        }];
        m.integrate(&scan(Vec2::new(-5.0, 4.6), 0.0, &[0.0], &across));
        assert_ne!(m.at(Vec2::new(0.1, 4.6)) & OCCUPIED, 0);
        assert_eq!(m.at(Vec2::new(0.1, 4.6)) & FREE, 0);
    }

    #[test]
    fn the_nearest_target_sighting_is_kept() {
        let mut m = OccupancyMap::new(20.0, 1.0);
        let far = [RayHit {
            kind: HitKind::Target,
            distance: 8.0,
        }];
        m.integrate(&scan(Vec2::new(0.0, 0.0), 0.0, &[0.0], &far));
        assert_eq!(m.target().unwrap().pos, Vec2::new(9.0, 0.0));
        let near = [RayHit {
            kind: HitKind::Target,
            distance: 2.0,
        }];
        m.integrate(&scan(Vec2::new(6.0, 0.5), 0.0, &[0.0], &near));
        let t = m.target().unwrap();
        assert_eq!((t.pos, t.range), (Vec2::new(9.0, 0.5), 2.0));
        m.integrate(&scan(Vec2::new(0.0, 0.0), 0.0, &[0.0], &far));
        assert_eq!(
            m.target().unwrap().range,
            2.0,
            "a farther sighting does not win"
        );
        assert_ne!(m.at(Vec2::new(9.0, 0.5)) & TARGET, 0);
        m.clear();
        assert!(m.target().is_none() && m.cells().iter().all(|&c| c == 0));
    }

    #[test]
    fn the_window_is_in_the_heading_frame() {
        let mut m = OccupancyMap::new(20.0, 1.0);
        let wall = [RayHit {
            kind: HitKind::Obstacle,
            distance: 2.5,
        }];
        // The obstacle lies 3 m north of the UAV; facing north it is straight ahead.
        m.integrate(&scan(
            Vec2::new(0.5, 0.5),
            std::f32::consts::FRAC_PI_2,
            &[0.0],
            &wall,
        ));
        let k = 9;
        let mut out = vec![0.0; 4 * k * k];
        m.window(
            Vec2::new(0.5, 0.5),
            std::f32::consts::FRAC_PI_2,
            k,
            1.0,
            &mut out,
        );
        // Window cells are centred on the UAV's (row 4, column 4): row r is r - 4 m
        // ahead, so the obstacle 3 m ahead is row 7, straight ahead column 4, and no
        // other cell is occupied.
        let occ = |out: &[f32], row: usize, col: usize| out[row * k + col];
        assert_eq!(occ(&out, 7, 4), 1.0, "{:?}", &out[..k * k]);
        assert_eq!(out[..k * k].iter().sum::<f32>(), 1.0);
        // Facing east instead, the same cell is 3 m to the left: column 4 + 3.
        m.window(Vec2::new(0.5, 0.5), 0.0, k, 1.0, &mut out);
        assert_eq!(occ(&out, 4, 7), 1.0, "{:?}", &out[..k * k]);
        // Visited is channel 2 at the centre.
        assert_eq!(out[2 * k * k + 4 * k + 4], 1.0);
    }
}
