//! Free altitude (`b3d`, `city3d`; issue 12): the solids standing on a planar layout's
//! footprints, the UAV's altitude and climb, the 3D ray sensor and the swept-sphere
//! contact: the [`Flight`] of a world that flies at free altitude.
//!
//! * **Solids.** `b3d`: every pillar of Scenario B's layout is a prism from the ground to
//!   a height drawn in `[space.pillar_min_height, space.pillar_max_height]`. `city3d`:
//!   every building of the City's layout a prism up to a height in
//!   `[space.building_min_height, space.building_max_height]`; every tree a trunk
//!   (vertical cylinder of `space.trunk_radius`, height in `[space.trunk_min_height,
//!   space.trunk_max_height]`) under a canopy (a ball of the planar tree's radius whose
//!   bottom is at 80% of the trunk). Heights come from the layout seed's own stream.
//! * **Spawns.** The planar spawn rules place the start and the target on the ground
//!   plan (clear of every footprint); their altitudes are drawn in
//!   `[space.start_min_altitude, space.start_max_altitude]` and
//!   `[space.target_min_altitude, space.target_max_altitude]`.
//! * **Sensor.** The planar fan (`sensor.rays` over `±sensor.half_fov_deg`) at each of
//!   `space.elevations_deg`; ray `j * rays + k` is fan `j`'s ray `k`. The ground, the
//!   ceiling, the walls and every solid are obstacles; the target is a ball.
//! * **Motion.** Turn and speed as eq. 5, and `v_z = a2 * space.climb_speed` (0 with
//!   `space.climb_held`); the UAV's
//!   ball is swept along the whole displacement against everything.

use super::{Flight, StateFrame, Sweep};
use crate::config::SimConfig;
use crate::geometry::{cast_arena_walls, wrap_angle, Shape, Vec2};
use crate::geometry3::{cast_ball, cast_ground_ceiling, PreparedSolid, Solid, Vec3};
use crate::layout::Layout;
use crate::rng::{derive_seed, uniform, SimRng};
use crate::sensor::{HitKind, RayHit, RaySensor};
use crate::spec::{ObsMode, SPACE_ACTION_DIM, SPACE_STATE_DIM};
use rand::SeedableRng;
use std::f32::consts::PI;

/// Stream of the solids' heights, derived from the layout seed.
const HEIGHT_STREAM: u64 = 0x004e_1647;

/// The space part of an episode.
#[derive(Clone, Debug)]
pub struct Space {
    /// The solids of the layout.
    solids: Vec<Solid>,
    /// Ceiling height.
    ceiling: f32,
    /// The UAV's altitude.
    z: f32,
    /// Its climb speed set by the last action.
    vz: f32,
    /// The start's altitude.
    start_z: f32,
    /// The target's altitude.
    target_z: f32,
    /// The latest readings, `elevations x rays`.
    hits: Vec<RayHit>,
    /// `(cos phi, sin phi, cos e, sin e)` of each ray relative to the heading.
    rel: Vec<(f32, f32, f32, f32)>,
    /// Outermost azimuth offsets of the fans (the wedge every ray lies in).
    fan: (f32, f32),
    /// The solids, prepared for casting.
    prepared: Vec<PreparedSolid>,
    /// Solids within reach of the latest query (scratch).
    near: Vec<PreparedSolid>,
    /// `prepared[first[i]..first[i + 1]]` are the solids standing on footprint `i`.
    first: Vec<u32>,
    /// Scratch of the footprint grid query.
    idx: Vec<u32>,
    climb_speed: f32,
    /// `space.climb_held`: the climb action is ignored.
    climb_held: bool,
    /// Start and unit direction of the last sweep.
    p0: Vec3,
    dir: Vec3,
}

impl Space {
    /// The space state of a validated space-world `cfg`.
    pub fn new(cfg: &SimConfig, offsets: &[f32]) -> Self {
        let mut rel = Vec::new();
        for e in &cfg.space().elevations_deg {
            let (se, ce) = e.to_radians().sin_cos();
            for phi in offsets {
                let (s, c) = phi.sin_cos();
                rel.push((c, s, ce, se));
            }
        }
        let blank = RayHit {
            kind: HitKind::Void,
            distance: 0.0,
        };
        Self {
            solids: Vec::new(),
            ceiling: cfg.space().ceiling,
            z: 0.0,
            vz: 0.0,
            start_z: 0.0,
            target_z: 0.0,
            hits: vec![blank; rel.len()],
            rel,
            fan: (
                offsets.first().copied().unwrap_or(0.0),
                offsets.last().copied().unwrap_or(0.0),
            ),
            prepared: Vec::new(),
            near: Vec::new(),
            first: Vec::new(),
            idx: Vec::new(),
            climb_speed: cfg.space().climb_speed,
            climb_held: cfg.space().climb_held,
            p0: Vec3::new(0.0, 0.0, 0.0),
            dir: Vec3::new(1.0, 0.0, 0.0),
        }
    }

    /// Raises the solids of `layout` (drawn from `layout_seed`) and draws the start and
    /// target altitudes from `spawn_rng`.
    fn build(
        &mut self,
        cfg: &SimConfig,
        layout: &Layout,
        layout_seed: u64,
        spawn_rng: &mut SimRng,
    ) {
        let sp = cfg.space();
        let mut rng = SimRng::seed_from_u64(derive_seed(layout_seed, HEIGHT_STREAM));
        self.solids.clear();
        self.first.clear();
        for s in &layout.shapes {
            self.first.push(self.solids.len() as u32);
            match *s {
                Shape::Box { center, half, yaw } => {
                    let (lo, hi) = cfg.scenario.world().box_heights(sp);
                    let h = uniform(&mut rng, lo, hi);
                    self.solids.push(Solid::Prism {
                        center,
                        half,
                        yaw,
                        z0: 0.0,
                        z1: h,
                    });
                }
                Shape::Circle { center, radius } => {
                    let h = uniform(&mut rng, sp.trunk_min_height, sp.trunk_max_height);
                    self.solids.push(Solid::Cylinder {
                        center,
                        radius: sp.trunk_radius.min(radius),
                        z0: 0.0,
                        z1: h,
                    });
                    self.solids.push(Solid::Ball {
                        center: Vec3::new(center.x, center.y, 0.8 * h + radius),
                        radius,
                    });
                }
                Shape::Segment { .. } => {}
            }
        }
        self.first.push(self.solids.len() as u32);
        self.prepared.clear();
        self.prepared.extend(self.solids.iter().map(Solid::prepare));
        self.start_z = uniform(spawn_rng, sp.start_min_altitude, sp.start_max_altitude);
        self.target_z = uniform(spawn_rng, sp.target_min_altitude, sp.target_max_altitude);
        self.z = self.start_z;
        self.vz = 0.0;
    }

    /// Fills the scratch list with the solids whose bounding ball comes within `reach`
    /// of `p`.
    /// Footprints come from the layout's grid; their solids are kept when their
    /// bounding ball is in reach.
    fn gather(&mut self, layout: &Layout, p: Vec3, reach: f32) {
        self.near.clear();
        layout.gather_indices(p.xy(), reach, &mut self.idx);
        for &i in &self.idx {
            let (a, b) = (
                self.first[i as usize] as usize,
                self.first[i as usize + 1] as usize,
            );
            for s in &self.prepared[a..b] {
                let lim = s.br + reach;
                if (s.bc - p).length_sq() <= lim * lim {
                    self.near.push(*s);
                }
            }
        }
    }

    /// Keeps the gathered solids whose footprint, grown by the cast radius, meets the
    /// wedge between the outermost azimuths (every ray's horizontal part lies in it; see
    /// [`crate::RaySensor::retain_in_fan`], whose test this is).
    fn retain_in_fan(&mut self, pos: Vec2, heading: f32, cast_r: f32) {
        let fwd = Vec2::from_angle(heading);
        let (a0, a1) = self.fan;
        let (u0, u1) = (
            fwd.rotate_cs(a0.cos(), a0.sin()),
            fwd.rotate_cs(a1.cos(), a1.sin()),
        );
        let reflex = a1 - a0 > std::f32::consts::PI;
        let r = cast_r + 1e-3;
        self.near.retain(|s| {
            crate::sensor::wedge_meets_circle(u0, u1, reflex, s.bc.xy() - pos, s.hb + r)
        });
    }

    /// First contact of the UAV's ball (radius `r`) moving from `p` along unit `d`:
    /// walls, ground, ceiling and solids; infinity when none within `max_t`.
    fn contact(&mut self, layout: &Layout, p: Vec3, d: Vec3, r: f32, max_t: f32) -> f32 {
        let half = layout.half_size;
        let mut t = wall_cast(p, d, half, r).min(cast_ground_ceiling(p.z, d.z, self.ceiling, r));
        self.gather(layout, p, max_t + r);
        for s in &self.near {
            if let Some(u) = s.cast_sphere(p, d, r, t.min(max_t)) {
                t = t.min(u);
            }
        }
        t
    }

    /// Reads every ray from `pos` (with altitude `self.z`) at `heading`.
    #[allow(clippy::too_many_arguments)]
    fn sense_at(
        &mut self,
        layout: &Layout,
        pos: Vec2,
        heading: f32,
        length: f32,
        cast_r: f32,
        target: Vec2,
        target_r: f32,
    ) {
        let half = layout.half_size;
        let p = Vec3::new(pos.x, pos.y, self.z);
        self.gather(layout, p, length + cast_r);
        self.retain_in_fan(pos, heading, cast_r);
        let fwd = Vec2::from_angle(heading);
        let tc = Vec3::new(target.x, target.y, self.target_z);
        for (hit, &(c, s, ce, se)) in self.hits.iter_mut().zip(&self.rel) {
            let u = fwd.rotate_cs(c, s);
            let d = Vec3::new(ce * u.x, ce * u.y, se);
            let mut best = length;
            let mut kind = HitKind::Void;
            let walls = if ce > 1e-6 {
                cast_arena_walls(pos, u, half, cast_r) / ce
            } else {
                f32::INFINITY
            };
            let tw = walls.min(cast_ground_ceiling(p.z, d.z, self.ceiling, cast_r));
            if tw <= best {
                best = tw;
                kind = HitKind::Obstacle;
            }
            for s in &self.near {
                if let Some(t) = s.cast_sphere(p, d, cast_r, best) {
                    if t < best || kind == HitKind::Void {
                        best = t;
                        kind = HitKind::Obstacle;
                    }
                }
            }
            if let Some(t) = cast_ball(p - tc, d, target_r + cast_r, best) {
                if t < best || kind == HitKind::Void {
                    best = t;
                    kind = HitKind::Target;
                }
            }
            *hit = RayHit {
                kind,
                distance: best,
            };
        }
    }

    /// Moves the UAV from `(pos, z)` by `speed` along `heading` and `a2 * climb_speed`
    /// up for `dt`: the contact and arrival distances along the unit displacement, kept
    /// with its start for [`Flight::advance`].
    #[allow(clippy::too_many_arguments)]
    fn sweep_ball(
        &mut self,
        layout: &Layout,
        pos: Vec2,
        heading: f32,
        speed: f32,
        a2: f32,
        drift: Vec2,
        dt: f32,
        r: f32,
        target: Vec2,
        reach: f32,
    ) -> Sweep {
        self.vz = if self.climb_held {
            0.0
        } else {
            a2 * self.climb_speed
        };
        let mut disp = Vec3::new(
            speed * heading.cos() * dt,
            speed * heading.sin() * dt,
            self.vz * dt,
        );
        if drift != Vec2::default() {
            disp = Vec3::new(disp.x + drift.x * dt, disp.y + drift.y * dt, disp.z);
        }
        let dist = disp.length();
        self.p0 = Vec3::new(pos.x, pos.y, self.z);
        if dist <= 0.0 {
            self.dir = Vec3::new(1.0, 0.0, 0.0);
            return Sweep {
                dist: 0.0,
                t_col: f32::INFINITY,
                t_arr: None,
            };
        }
        self.dir = disp.scale(1.0 / dist);
        let t_col = self.contact(layout, self.p0, self.dir, r, dist);
        let tc = Vec3::new(target.x, target.y, self.target_z);
        let t_arr = cast_ball(self.p0 - tc, self.dir, reach, dist);
        Sweep { dist, t_col, t_arr }
    }
}

impl Flight for Space {
    fn action_dim(&self) -> usize {
        SPACE_ACTION_DIM
    }

    fn state_dim(&self) -> usize {
        SPACE_STATE_DIM
    }

    fn begin(
        &mut self,
        cfg: &SimConfig,
        layout: &Layout,
        layout_seed: u64,
        spawn_rng: &mut SimRng,
    ) {
        self.build(cfg, layout, layout_seed, spawn_rng);
    }

    fn sense(
        &mut self,
        layout: &Layout,
        sensor: &RaySensor,
        pos: Vec2,
        heading: f32,
        target: Vec2,
        target_radius: f32,
    ) {
        self.sense_at(
            layout,
            pos,
            heading,
            sensor.length,
            sensor.cast_radius,
            target,
            target_radius,
        );
    }

    fn hits(&self) -> &[RayHit] {
        &self.hits
    }

    fn sweep(
        &mut self,
        layout: &Layout,
        pos: Vec2,
        heading: f32,
        speed: f32,
        extra: &[f32],
        drift: Vec2,
        dt: f32,
        r: f32,
        target: Vec2,
        reach: f32,
    ) -> Sweep {
        let climb = super::clip_action(extra[0]);
        self.sweep_ball(
            layout, pos, heading, speed, climb, drift, dt, r, target, reach,
        )
    }

    fn advance(&mut self, t: f32) -> (Vec2, f32) {
        let (p0, z0) = (self.p0.xy(), self.z);
        let q = self.p0 + self.dir.scale(t);
        self.z = q.z;
        let pos = Vec2::new(q.x, q.y);
        (pos, (pos - p0).length().hypot(q.z - z0))
    }

    fn target_distance(&self, pos: Vec2, target: Vec2) -> f32 {
        let t = Vec3::new(target.x, target.y, self.target_z);
        (t - Vec3::new(pos.x, pos.y, self.z)).length()
    }

    /// `(x/H, y/H, z/Z, v/C, theta/pi, v_z/C_z)` with `Z` the ceiling; relative to the
    /// start's `x, y, z, theta` in [`ObsMode::Relative`].
    fn write_state(&self, frame: &StateFrame, out: &mut [f32]) {
        let (p, s) = (frame.pose, frame.start);
        let (x, y, z, th) = match frame.mode {
            ObsMode::Absolute => (p.pos.x, p.pos.y, self.z, p.heading),
            ObsMode::Relative => (
                p.pos.x - s.pos.x,
                p.pos.y - s.pos.y,
                self.z - self.start_z,
                wrap_angle(p.heading - s.heading),
            ),
        };
        out[0] = x / frame.half;
        out[1] = y / frame.half;
        out[2] = z / self.ceiling;
        out[3] = p.speed / frame.max_speed;
        out[4] = th / PI;
        // Held, `v_z` is 0 (and `C_z` may be 0: no division).
        out[5] = if self.climb_held {
            0.0
        } else {
            self.vz / self.climb_speed
        };
    }

    fn near_count(&self) -> usize {
        self.near.len()
    }

    fn altitude(&self) -> Option<(f32, f32)> {
        Some((self.z, self.vz))
    }

    fn heights(&self) -> Option<(f32, f32)> {
        Some((self.start_z, self.target_z))
    }

    fn solids(&self) -> &[Solid] {
        &self.solids
    }

    fn set_altitude(&mut self, z: f32, vz: f32) {
        self.z = z;
        self.vz = vz;
    }
}

/// A ball of radius `r` at `p` moving along unit `d` inside the walls of the square
/// `[-half, half]²` (infinitely tall): distance until it touches one.
fn wall_cast(p: Vec3, d: Vec3, half: f32, r: f32) -> f32 {
    let h = d.xy();
    let l = h.length();
    if l <= 1e-9 {
        return f32::INFINITY;
    }
    cast_arena_walls(p.xy(), h.scale(1.0 / l), half, r) / l
}
