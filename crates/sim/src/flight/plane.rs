//! The paper's fixed altitude: eq. 5's turn and speed, the UAV's disc swept against the
//! arena walls and the layout's shapes, one fan of rays, the state `(x, y, v, theta)`.

use super::{Flight, StateFrame, Sweep};
use crate::config::SimConfig;
use crate::geometry::{cast_arena_walls, cast_circle, wrap_angle, PreparedShape, Vec2};
use crate::layout::Layout;
use crate::rng::SimRng;
use crate::sensor::{HitKind, RayHit, RaySensor};
use crate::spec::{ObsMode, PLANAR_ACTION_DIM, PLANAR_STATE_DIM};
use std::f32::consts::PI;

/// The plane's part of an episode: the latest readings and the sweep in progress.
#[derive(Clone, Debug)]
pub struct Plane {
    hits: Vec<RayHit>,
    /// Shapes within reach of the latest query (scratch reused every step, so the hot
    /// path does not allocate).
    near: Vec<PreparedShape>,
    /// Start and unit direction of the last sweep.
    p0: Vec2,
    dir: Vec2,
    /// The nearest obstacle reading of `hits`, found while sensing.
    nearest: f32,
    /// The latest sweep's heading (its bits) and `Vec2::from_angle` of it, which the
    /// sensing after that sweep reuses (one `sin_cos` per step instead of two).
    facing: (u32, Vec2),
}

impl Plane {
    /// A plane flight for a sensor of `rays` rays.
    pub fn new(rays: usize) -> Self {
        let blank = RayHit {
            kind: HitKind::Void,
            distance: 0.0,
        };
        Self {
            hits: vec![blank; rays],
            near: Vec::new(),
            p0: Vec2::default(),
            dir: Vec2::default(),
            nearest: f32::INFINITY,
            facing: (f32::NAN.to_bits(), Vec2::default()),
        }
    }
}

impl Flight for Plane {
    #[inline]
    fn action_dim(&self) -> usize {
        PLANAR_ACTION_DIM
    }

    #[inline]
    fn state_dim(&self) -> usize {
        PLANAR_STATE_DIM
    }

    #[inline]
    fn begin(&mut self, _: &SimConfig, _: &Layout, _: u64, _: &mut SimRng) {}

    #[inline]
    fn sense(
        &mut self,
        layout: &Layout,
        sensor: &RaySensor,
        pos: Vec2,
        heading: f32,
        target: Vec2,
        target_radius: f32,
    ) {
        let reach = sensor.length + sensor.cast_radius;
        let fwd = match self.facing {
            (bits, fwd) if bits == heading.to_bits() => fwd,
            _ => Vec2::from_angle(heading),
        };
        // The readings do not depend on the order of the shapes (each ray keeps its
        // nearest hit, an obstacle before the target on a tie), so the walk may skip the
        // cells behind the fan.
        layout.gather_in_box(pos, reach, || sensor.fan_bounds(pos, fwd), &mut self.near);
        sensor.retain_in_fan_facing(pos, fwd, &mut self.near);
        self.nearest = sensor.sense_facing(
            pos,
            fwd,
            layout.half_size,
            &self.near,
            target,
            target_radius,
            &mut self.hits,
        );
    }

    #[inline]
    fn hits(&self) -> &[RayHit] {
        &self.hits
    }

    #[inline]
    fn nearest_obstacle(&self) -> f32 {
        self.nearest
    }

    #[inline]
    fn sweep(
        &mut self,
        layout: &Layout,
        pos: Vec2,
        heading: f32,
        speed: f32,
        _extra: &[f32],
        drift: Vec2,
        dt: f32,
        r: f32,
        target: Vec2,
        reach: f32,
    ) -> Sweep {
        let facing = Vec2::from_angle(heading);
        self.facing = (heading.to_bits(), facing);
        let (mut dist, mut dir) = (speed * dt, facing);
        if drift != Vec2::default() {
            // Wind: the displacement is the flown one plus the drift (without wind the
            // paper's path above, bit for bit).
            let v = dir.scale(speed) + drift;
            let l = v.length();
            if l > 0.0 {
                (dist, dir) = (l * dt, v.scale(1.0 / l));
            }
        }
        // Time of first contact along the segment: walls, then every nearby obstacle.
        layout.gather(pos, dist + r, &mut self.near);
        let mut t_col = cast_arena_walls(pos, dir, layout.half_size, r);
        for o in &self.near {
            if let Some(t) = o.cast_disc(pos, dir, r, t_col.min(dist)) {
                t_col = t_col.min(t);
            }
        }
        let t_arr = cast_circle(pos - target, dir, reach, dist);
        (self.p0, self.dir) = (pos, dir);
        Sweep { dist, t_col, t_arr }
    }

    #[inline]
    fn advance(&mut self, t: f32) -> (Vec2, f32) {
        let pos = self.p0 + self.dir.scale(t);
        (pos, (pos - self.p0).length())
    }

    #[inline]
    fn target_distance(&self, pos: Vec2, target: Vec2) -> f32 {
        (target - pos).length()
    }

    #[inline]
    fn write_state(&self, frame: &StateFrame, out: &mut [f32]) {
        let (p, s) = (frame.pose, frame.start);
        let (x, y, th) = match frame.mode {
            ObsMode::Absolute => (p.pos.x, p.pos.y, p.heading),
            ObsMode::Relative => (
                p.pos.x - s.pos.x,
                p.pos.y - s.pos.y,
                wrap_angle(p.heading - s.heading),
            ),
        };
        out[0] = x / frame.half;
        out[1] = y / frame.half;
        out[2] = p.speed / frame.max_speed;
        out[3] = th / PI;
    }

    fn near_count(&self) -> usize {
        self.near.len()
    }
}
