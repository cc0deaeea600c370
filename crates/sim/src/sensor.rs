//! The ray perception sensor: a fan of sphere casts and the paper's eq. 2 encoding.

use crate::geometry::{cast_arena_walls, cast_circle, PreparedShape, Vec2};
use crate::ray_encoding::RayEncodingKind;
use serde::{Deserialize, Serialize};

/// The ray perception sensor (ML-Agents' RayPerceptionSensor, as the paper used).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Number of rays, spread evenly over `[-half_fov_deg, +half_fov_deg]`.
    pub rays: u32,
    /// Half the fan's angle, degrees.
    pub half_fov_deg: f32,
    /// Ray length, metres; distances are reported divided by it.
    pub length: f32,
    /// Radius of each sphere cast, metres.
    pub cast_radius: f32,
    /// How each ray's reading is written into the observation: `paper` (eq. 2, the
    /// default, not written) or an encoding registered with
    /// [`crate::ray_encoding::register_ray_encoding`].
    #[serde(default, skip_serializing_if = "RayEncodingKind::is_paper")]
    pub encoding: RayEncodingKind,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            rays: 15,
            half_fov_deg: 70.0,
            length: 13.0,
            cast_radius: 0.5,
            encoding: RayEncodingKind::PAPER,
        }
    }
}

/// `nearest`, or the hit's distance when the hit is a nearer obstacle reading: what
/// `f32::min` gives for these numbers (a NaN distance is ignored by both), written as one
/// compare so it compiles to a single `minss`.
#[inline(always)]
fn nearer_obstacle(hit: RayHit, nearest: f32) -> f32 {
    if hit.kind == HitKind::Obstacle && hit.distance < nearest {
        hit.distance
    } else {
        nearest
    }
}

/// Whether the circle of radius `reach` at `q` (relative to the apex) meets the wedge
/// swept counter-clockwise from unit `u0` to unit `u1` (`reflex` when it spans more than
/// a half turn): inside it, within `reach` of a boundary ray, or of the apex.
#[inline]
pub(crate) fn wedge_meets_circle(u0: Vec2, u1: Vec2, reflex: bool, q: Vec2, reach: f32) -> bool {
    let reach2 = reach * reach;
    if q.length_sq() <= reach2 {
        return true;
    }
    let (a, b) = (u0.cross(q) >= 0.0, q.cross(u1) >= 0.0);
    let inside = if reflex { a || b } else { a && b };
    // Distance to a boundary ray: to its line when ahead of the apex (behind it, the
    // distance is |q|, already known to exceed the reach).
    let near_ray = |u: Vec2| q.dot(u) > 0.0 && u.cross(q) * u.cross(q) <= reach2;
    inside || near_ray(u0) || near_ray(u1)
}

/// What a ray hit first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HitKind {
    /// Nothing within the ray's length.
    Void,
    /// A wall, pillar, building or tree.
    Obstacle,
    /// The target ball.
    Target,
}

/// One ray's reading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RayHit {
    /// What was hit first.
    pub kind: HitKind,
    /// Distance the cast sphere travelled before touching, metres (the ray length for
    /// void). A sphere that already overlaps an obstacle at the UAV reports 0.
    pub distance: f32,
}

/// A fan of `rays` sphere casts over `[-half_fov, +half_fov]` around the heading.
///
/// Ray `k` (0-based) points at `heading + offset[k]` with offsets increasing from
/// `-half_fov` to `+half_fov` (counter-clockwise positive, so ray 0 is the rightmost
/// and ray `rays - 1` the leftmost); with an odd count the middle ray looks straight ahead.
#[derive(Clone, Debug, PartialEq)]
pub struct RaySensor {
    offsets: Vec<f32>,
    /// (cos, sin) of each offset, so a ray direction is one rotation of the heading.
    rot: Vec<(f32, f32)>,
    /// Ray length, metres.
    pub length: f32,
    /// Sphere-cast radius, metres.
    pub cast_radius: f32,
    /// How readings become observation numbers.
    encoding: crate::ray_encoding::RayEncodingKind,
    /// Numbers per ray ([`crate::ray_encoding::RayEncoding::features`]).
    features: usize,
}

impl RaySensor {
    /// The sensor described by `cfg` (validated beforehand).
    pub fn new(cfg: &SensorConfig) -> Self {
        let n = cfg.rays as usize;
        let half = cfg.half_fov_deg.to_radians();
        let offsets: Vec<f32> = (0..n)
            .map(|k| {
                if n == 1 {
                    0.0
                } else {
                    -half + 2.0 * half * k as f32 / (n - 1) as f32
                }
            })
            .collect();
        let rot = offsets.iter().map(|a| (a.cos(), a.sin())).collect();
        Self {
            offsets,
            rot,
            length: cfg.length,
            cast_radius: cfg.cast_radius,
            encoding: cfg.encoding,
            features: cfg.encoding.width(),
        }
    }

    /// Keeps, of `shapes`, those that some ray of the fan from `pos` at `heading` can
    /// hit: those whose inflated bounding circle meets the wedge between the outermost
    /// rays (with a millimetre of margin, so no shape a ray would hit is dropped and the
    /// readings are unchanged to the bit). In a dense scene this skips the shapes behind
    /// the UAV, which would otherwise be tested against every ray.
    pub fn retain_in_fan(&self, pos: Vec2, heading: f32, shapes: &mut Vec<PreparedShape>) {
        self.retain_in_fan_facing(pos, Vec2::from_angle(heading), shapes);
    }

    /// [`RaySensor::retain_in_fan`] given the heading's unit vector
    /// (`Vec2::from_angle(heading)`), which the caller may already hold.
    pub fn retain_in_fan_facing(&self, pos: Vec2, fwd: Vec2, shapes: &mut Vec<PreparedShape>) {
        if shapes.is_empty() {
            return;
        }
        let (Some(&(c0, s0)), Some(&(c1, s1))) = (self.rot.first(), self.rot.last()) else {
            return;
        };
        let (u0, u1) = (fwd.rotate_cs(c0, s0), fwd.rotate_cs(c1, s1));
        let reflex = self.offsets[self.offsets.len() - 1] - self.offsets[0] > std::f32::consts::PI;
        let r = self.cast_radius + 1e-3;
        shapes.retain(|sh| wedge_meets_circle(u0, u1, reflex, sh.center - pos, sh.bound + r));
    }

    /// A box holding every point within the cast radius of a ray cast from `pos` facing
    /// the unit `fwd`: the bounds of the fan's sector (its apex, the ends of its edge rays
    /// and the arc's extremes along the axes it spans), grown by the cast radius and a
    /// margin for rounding. A shape a ray can hit has its bounding box overlapping it.
    pub fn fan_bounds(&self, pos: Vec2, fwd: Vec2) -> (Vec2, Vec2) {
        let (Some(&(c0, s0)), Some(&(c1, s1))) = (self.rot.first(), self.rot.last()) else {
            return (pos, pos);
        };
        let (u0, u1) = (fwd.rotate_cs(c0, s0), fwd.rotate_cs(c1, s1));
        let reflex = self.offsets[self.offsets.len() - 1] - self.offsets[0] > std::f32::consts::PI;
        // An axis direction the wedge spans (counter-clockwise from `u0` to `u1`) bounds
        // the arc; a small tolerance takes one on an edge too (a larger box is safe).
        let spans = |e: Vec2| {
            let (a, b) = (u0.cross(e) >= -1e-4, e.cross(u1) >= -1e-4);
            if reflex {
                a || b
            } else {
                a && b
            }
        };
        let l = self.length;
        let (mut lo, mut hi) = (pos, pos);
        let mut take = |q: Vec2| {
            lo = Vec2::new(lo.x.min(q.x), lo.y.min(q.y));
            hi = Vec2::new(hi.x.max(q.x), hi.y.max(q.y));
        };
        take(pos + u0.scale(l));
        take(pos + u1.scale(l));
        for e in [
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(-1.0, 0.0),
            Vec2::new(0.0, -1.0),
        ] {
            if spans(e) {
                take(pos + e.scale(l));
            }
        }
        let m = self.cast_radius + 1e-3 + 1e-4 * l;
        (lo - Vec2::new(m, m), hi + Vec2::new(m, m))
    }

    /// Number of rays.
    pub fn rays(&self) -> usize {
        self.offsets.len()
    }

    /// Angle of each ray relative to the heading, radians.
    pub fn offsets(&self) -> &[f32] {
        &self.offsets
    }

    /// Casts every ray from `pos` with heading `heading` against the arena walls
    /// (`[-half_size, half_size]²`), the `obstacles` and the target disc, writing one
    /// [`RayHit`] per ray into `out`. An obstacle in front of the target hides it.
    #[allow(clippy::too_many_arguments)] // the hot path: plain arguments, no bundling struct
    pub fn sense(
        &self,
        pos: Vec2,
        heading: f32,
        half_size: f32,
        obstacles: &[PreparedShape],
        target: Vec2,
        target_radius: f32,
        out: &mut [RayHit],
    ) {
        let fwd = Vec2::from_angle(heading);
        self.sense_facing(pos, fwd, half_size, obstacles, target, target_radius, out);
    }

    /// [`RaySensor::sense`] given the heading's unit vector (`Vec2::from_angle(heading)`),
    /// which the caller may already hold; the same readings to the bit. Returns the
    /// distance of the nearest obstacle reading (infinite when no ray reads one), what the
    /// avoidance reward needs, found in the same pass.
    #[allow(clippy::too_many_arguments)] // the hot path: plain arguments, no bundling struct
    pub fn sense_facing(
        &self,
        pos: Vec2,
        fwd: Vec2,
        half_size: f32,
        obstacles: &[PreparedShape],
        target: Vec2,
        target_radius: f32,
        out: &mut [RayHit],
    ) -> f32 {
        let mut nearest = f32::INFINITY;
        // Two copies of one loop: with no obstacle near (the walls-only Scenario A) the
        // compiler drops the obstacle loop and keeps the ray's state in registers.
        if obstacles.is_empty() {
            for (hit, &(c, s)) in out.iter_mut().zip(&self.rot) {
                *hit = self.cast_ray(
                    pos,
                    fwd.rotate_cs(c, s),
                    half_size,
                    &[],
                    target,
                    target_radius,
                );
                nearest = nearer_obstacle(*hit, nearest);
            }
        } else {
            for (hit, &(c, s)) in out.iter_mut().zip(&self.rot) {
                *hit = self.cast_ray(
                    pos,
                    fwd.rotate_cs(c, s),
                    half_size,
                    obstacles,
                    target,
                    target_radius,
                );
                nearest = nearer_obstacle(*hit, nearest);
            }
        }
        nearest
    }

    /// One ray's reading along the unit direction `dir`: the walls, then the obstacles,
    /// then the target (hidden by an obstacle in front of it).
    #[inline(always)]
    fn cast_ray(
        &self,
        pos: Vec2,
        dir: Vec2,
        half_size: f32,
        obstacles: &[PreparedShape],
        target: Vec2,
        target_radius: f32,
    ) -> RayHit {
        let r = self.cast_radius;
        let mut best = self.length;
        let mut kind = HitKind::Void;
        let tw = cast_arena_walls(pos, dir, half_size, r);
        if tw <= best {
            best = tw;
            kind = HitKind::Obstacle;
        }
        for o in obstacles {
            if let Some(t) = o.cast_disc(pos, dir, r, best) {
                if t < best || kind == HitKind::Void {
                    best = t;
                    kind = HitKind::Obstacle;
                }
            }
        }
        if let Some(t) = cast_circle(pos - target, dir, target_radius + r, best) {
            if t < best || kind == HitKind::Void {
                best = t;
                kind = HitKind::Target;
            }
        }
        RayHit {
            kind,
            distance: best,
        }
    }

    /// Writes `hits` as observation numbers under the sensor's encoding
    /// (`sensor.encoding`; the paper's eq. 2 by default): [`RaySensor::features`]
    /// numbers per reading.
    pub fn encode(&self, hits: &[RayHit], out: &mut [f32]) {
        self.encoding.encoding().encode(hits, self.length, out)
    }

    /// Numbers per ray in the observation.
    pub fn features(&self) -> usize {
        self.features
    }

    /// The encoding.
    pub fn encoding(&self) -> crate::ray_encoding::RayEncodingKind {
        self.encoding
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;

    fn sensor() -> RaySensor {
        RaySensor::new(&SensorConfig::default())
    }

    /// The fan's wedge filter drops only shapes no ray can hit: readings with and
    /// without it are equal to the bit, for narrow, wide and reflex fans; and
    /// `sense_facing` reads what `sense` reads and returns the nearest obstacle reading.
    #[test]
    fn the_fan_filter_changes_no_reading() {
        use crate::rng::{uniform, SimRng};
        use rand::SeedableRng;
        let mut rng = SimRng::seed_from_u64(9);
        let (mut dropped, mut kept) = (0usize, 0usize);
        for &(rays, fov) in &[
            (15u32, 70.0f32),
            (1, 0.0),
            (7, 120.0),
            (30, 180.0),
            (4, 20.0),
        ] {
            let s = RaySensor::new(&SensorConfig {
                rays,
                half_fov_deg: fov,
                ..SensorConfig::default()
            });
            for _ in 0..3000 {
                let shapes: Vec<PreparedShape> = (0..12)
                    .map(|_| {
                        let center = Vec2::new(
                            uniform(&mut rng, -15.0, 15.0),
                            uniform(&mut rng, -15.0, 15.0),
                        );
                        if uniform(&mut rng, 0.0, 1.0) < 0.5 {
                            Shape::Circle {
                                center,
                                radius: uniform(&mut rng, 0.2, 2.0),
                            }
                        } else {
                            Shape::Segment {
                                a: center,
                                b: center
                                    + Vec2::new(
                                        uniform(&mut rng, -6.0, 6.0),
                                        uniform(&mut rng, -6.0, 6.0),
                                    ),
                            }
                        }
                        .prepare()
                    })
                    .collect();
                let pos = Vec2::new(uniform(&mut rng, -5.0, 5.0), uniform(&mut rng, -5.0, 5.0));
                let heading = uniform(&mut rng, -3.2, 3.2);
                let target = Vec2::new(
                    uniform(&mut rng, -15.0, 15.0),
                    uniform(&mut rng, -15.0, 15.0),
                );
                let blank = RayHit {
                    kind: HitKind::Void,
                    distance: 0.0,
                };
                let (mut a, mut b) = (vec![blank; rays as usize], vec![blank; rays as usize]);
                s.sense(pos, heading, 20.0, &shapes, target, 0.5, &mut a);
                let mut some = shapes.clone();
                s.retain_in_fan(pos, heading, &mut some);
                dropped += shapes.len() - some.len();
                kept += some.len();
                let fwd = Vec2::from_angle(heading);
                let nearest = s.sense_facing(pos, fwd, 20.0, &some, target, 0.5, &mut b);
                for (x, y) in a.iter().zip(&b) {
                    assert_eq!(x.kind, y.kind);
                    assert_eq!(x.distance.to_bits(), y.distance.to_bits());
                }
                // The avoidance reward's input, found while sensing: the fold the
                // reward computed over the readings before.
                let folded = b
                    .iter()
                    .filter(|h| h.kind == HitKind::Obstacle)
                    .fold(f32::INFINITY, |m, h| m.min(h.distance));
                assert_eq!(nearest.to_bits(), folded.to_bits());
            }
        }
        assert!(
            dropped > 10_000 && kept > 10_000,
            "{dropped} dropped, {kept} kept"
        );
    }

    /// The loop kept for an empty obstacle set reads what the general loop reads (given a
    /// shape no ray reaches), walls-only and with the target in view; and the nearest-
    /// obstacle compare agrees with `f32::min` (a NaN distance ignored, zeros equal).
    #[test]
    fn the_obstacle_free_loop_reads_what_the_general_loop_reads() {
        use crate::rng::{uniform, SimRng};
        use rand::SeedableRng;
        let s = sensor();
        let far = [Shape::Circle {
            center: Vec2::new(500.0, 500.0),
            radius: 1.0,
        }
        .prepare()];
        let mut rng = SimRng::seed_from_u64(3);
        let blank = RayHit {
            kind: HitKind::Void,
            distance: 0.0,
        };
        let (mut a, mut b) = (vec![blank; s.rays()], vec![blank; s.rays()]);
        let mut walls_seen = 0;
        for _ in 0..5000 {
            let pos = Vec2::new(uniform(&mut rng, -9.8, 9.8), uniform(&mut rng, -9.8, 9.8));
            let fwd = Vec2::from_angle(uniform(&mut rng, -3.2, 3.2));
            let target = Vec2::new(uniform(&mut rng, -9.0, 9.0), uniform(&mut rng, -9.0, 9.0));
            let na = s.sense_facing(pos, fwd, 10.0, &[], target, 0.5, &mut a);
            let nb = s.sense_facing(pos, fwd, 10.0, &far, target, 0.5, &mut b);
            assert_eq!(na.to_bits(), nb.to_bits());
            walls_seen += usize::from(na.is_finite());
            for (x, y) in a.iter().zip(&b) {
                assert_eq!(x.kind, y.kind);
                assert_eq!(x.distance.to_bits(), y.distance.to_bits());
            }
        }
        assert!(walls_seen > 1000, "{walls_seen}");
        for &(d, m) in &[
            (1.0f32, 2.0f32),
            (2.0, 1.0),
            (f32::NAN, 3.0),
            (0.0, -0.0),
            (-0.0, 0.0),
            (5.0, f32::INFINITY),
        ] {
            let hit = RayHit {
                kind: HitKind::Obstacle,
                distance: d,
            };
            let ours = nearer_obstacle(hit, m);
            assert!(
                ours == m.min(d) || (ours.is_nan() && m.min(d).is_nan()),
                "{d} {m}"
            );
            let target = RayHit {
                kind: HitKind::Target,
                ..hit
            };
            assert_eq!(nearer_obstacle(target, m).to_bits(), m.to_bits());
        }
    }

    #[test]
    fn fan_is_fifteen_rays_ten_degrees_apart() {
        let s = sensor();
        assert_eq!(s.rays(), 15);
        for k in 0..15 {
            let deg = s.offsets()[k].to_degrees();
            assert!((deg - (-70.0 + 10.0 * k as f32)).abs() < 1e-4);
        }
    }

    #[test]
    fn obstacle_in_front_of_target_is_reported() {
        let s = sensor();
        let pillar = Shape::Box {
            center: Vec2::new(4.0, 0.0),
            half: Vec2::new(0.5, 0.5),
            yaw: 0.0,
        }
        .prepare();
        let mut hits = [RayHit {
            kind: HitKind::Void,
            distance: 0.0,
        }; 15];
        s.sense(
            Vec2::new(0.0, 0.0),
            0.0,
            20.0,
            &[pillar],
            Vec2::new(8.0, 0.0),
            0.5,
            &mut hits,
        );
        assert_eq!(hits[7].kind, HitKind::Obstacle);
        assert!((hits[7].distance - 3.0).abs() < 1e-5);
        // Without the pillar the centre ray sees the target at 8 - 0.5 - 0.5 = 7.
        s.sense(
            Vec2::new(0.0, 0.0),
            0.0,
            20.0,
            &[],
            Vec2::new(8.0, 0.0),
            0.5,
            &mut hits,
        );
        assert_eq!(hits[7].kind, HitKind::Target);
        assert!((hits[7].distance - 7.0).abs() < 1e-5);
        // The far-side rays see nothing within 13 m in a 40 m arena.
        assert_eq!(hits[0].kind, HitKind::Void);
        assert_eq!(hits[0].distance, 13.0);
    }

    #[test]
    fn encoding_matches_eq_2() {
        let s = sensor();
        let hits = [
            RayHit {
                kind: HitKind::Void,
                distance: 13.0,
            },
            RayHit {
                kind: HitKind::Obstacle,
                distance: 6.5,
            },
            RayHit {
                kind: HitKind::Target,
                distance: 1.3,
            },
        ];
        let mut out = [9.0; 12];
        s.encode(&hits, &mut out);
        assert_eq!(
            out,
            [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.5, 0.0, 0.0, 1.0, 0.1]
        );
    }
}
