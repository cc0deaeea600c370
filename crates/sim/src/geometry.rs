//! Planar geometry: vectors, obstacle shapes, signed distances and disc casts.
//!
//! The UAV flies at a fixed altitude, so the world is the horizontal plane and every
//! 3D query of the paper (a sphere cast, a sphere-vs-pillar contact) is exactly a
//! 2D query against shapes inflated by the moving disc's radius. Casting a disc of
//! radius `r` against a shape is casting a point against the shape's Minkowski sum
//! with a disc of radius `r`, which for boxes is a rounded rectangle. These closed
//! forms are what makes the sensor fast; `tests/ray_reference.rs` checks them against
//! `parry2d` on random scenes.

use serde::{Deserialize, Serialize};

/// A 2D vector in metres (or a unit direction).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vec2 {
    /// East coordinate.
    pub x: f32,
    /// North coordinate.
    pub y: f32,
}

impl Vec2 {
    /// A vector from its coordinates.
    #[inline]
    pub const fn new(x: f32, y: f32) -> Self {
        Self { x, y }
    }
    /// The unit vector at angle `a` (radians, counter-clockwise from +x).
    #[inline]
    pub fn from_angle(a: f32) -> Self {
        let (s, c) = a.sin_cos();
        Self { x: c, y: s }
    }
    /// Dot product.
    #[inline]
    pub fn dot(self, o: Self) -> f32 {
        self.x * o.x + self.y * o.y
    }
    /// 2D cross product (z of the 3D cross product).
    #[inline]
    pub fn cross(self, o: Self) -> f32 {
        self.x * o.y - self.y * o.x
    }
    /// Euclidean length.
    #[inline]
    pub fn length(self) -> f32 {
        self.dot(self).sqrt()
    }
    /// Squared length.
    #[inline]
    pub fn length_sq(self) -> f32 {
        self.dot(self)
    }
    /// Scales by `s`.
    #[inline]
    pub fn scale(self, s: f32) -> Self {
        Self::new(self.x * s, self.y * s)
    }
    /// Rotates by the angle whose cosine and sine are given.
    #[inline]
    pub fn rotate_cs(self, c: f32, s: f32) -> Self {
        Self::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }
}

impl std::ops::Add for Vec2 {
    type Output = Vec2;
    #[inline]
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl std::ops::Sub for Vec2 {
    type Output = Vec2;
    #[inline]
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

/// Wraps an angle into `[-pi, pi)`.
#[inline]
pub fn wrap_angle(a: f32) -> f32 {
    use std::f32::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    // rem_euclid can return TAU itself for tiny negative inputs after rounding.
    if w >= PI {
        w - TAU
    } else {
        w
    }
}

/// An obstacle: an oriented box (walls of buildings, pillars), a circle (trees) or a
/// segment (an edge of a scene's polygon obstacle or of its arena wall).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Shape {
    /// A box with half extents `half` rotated by `yaw` (radians) about its centre.
    Box {
        /// Centre in world coordinates.
        center: Vec2,
        /// Half extents along the box's own x and y axes.
        half: Vec2,
        /// Rotation of the box's x axis from the world's, counter-clockwise.
        yaw: f32,
    },
    /// A disc (a tree trunk and crown seen from above).
    Circle {
        /// Centre in world coordinates.
        center: Vec2,
        /// Radius in metres.
        radius: f32,
    },
    /// A wall of no thickness from `a` to `b` (cast as a box of zero height, so a disc
    /// cast against it is a point cast against a capsule).
    Segment {
        /// One end.
        a: Vec2,
        /// The other end.
        b: Vec2,
    },
}

impl Shape {
    /// Centre of the shape.
    pub fn center(&self) -> Vec2 {
        match *self {
            Shape::Box { center, .. } | Shape::Circle { center, .. } => center,
            Shape::Segment { a, b } => (a + b).scale(0.5),
        }
    }

    /// Radius of the smallest centred circle that contains the shape.
    pub fn bounding_radius(&self) -> f32 {
        match *self {
            Shape::Box { half, .. } => half.length(),
            Shape::Circle { radius, .. } => radius,
            Shape::Segment { a, b } => 0.5 * (b - a).length(),
        }
    }

    /// Axis-aligned bounding box `(min, max)`.
    pub fn aabb(&self) -> (Vec2, Vec2) {
        match *self {
            Shape::Box { center, half, yaw } => {
                let (s, c) = yaw.sin_cos();
                let ex = c.abs() * half.x + s.abs() * half.y;
                let ey = s.abs() * half.x + c.abs() * half.y;
                (
                    Vec2::new(center.x - ex, center.y - ey),
                    Vec2::new(center.x + ex, center.y + ey),
                )
            }
            Shape::Circle { center, radius } => (
                Vec2::new(center.x - radius, center.y - radius),
                Vec2::new(center.x + radius, center.y + radius),
            ),
            Shape::Segment { a, b } => (
                Vec2::new(a.x.min(b.x), a.y.min(b.y)),
                Vec2::new(a.x.max(b.x), a.y.max(b.y)),
            ),
        }
    }

    /// Signed distance from `p` to the shape's surface (negative inside).
    pub fn signed_distance(&self, p: Vec2) -> f32 {
        match *self {
            Shape::Box { center, half, yaw } => {
                let (s, c) = yaw.sin_cos();
                let local = (p - center).rotate_cs(c, -s);
                box_sdf(local, half)
            }
            Shape::Circle { center, radius } => (p - center).length() - radius,
            Shape::Segment { a, b } => segment_distance(p, a, b),
        }
    }

    /// The pre-computed form used by the caster.
    pub fn prepare(&self) -> PreparedShape {
        match *self {
            Shape::Box { center, half, yaw } => {
                let (s, c) = yaw.sin_cos();
                PreparedShape {
                    center,
                    half,
                    cos: c,
                    sin: s,
                    is_box: true,
                    bound: half.length(),
                }
            }
            Shape::Circle { center, radius } => PreparedShape {
                center,
                half: Vec2::new(radius, radius),
                cos: 1.0,
                sin: 0.0,
                is_box: false,
                bound: radius,
            },
            Shape::Segment { a, b } => {
                let d = b - a;
                let len = d.length();
                let (c, s) = if len > 0.0 {
                    (d.x / len, d.y / len)
                } else {
                    (1.0, 0.0)
                };
                PreparedShape {
                    center: (a + b).scale(0.5),
                    half: Vec2::new(0.5 * len, 0.0),
                    cos: c,
                    sin: s,
                    is_box: true,
                    bound: 0.5 * len,
                }
            }
        }
    }
}

/// Distance from `p` to the segment `[a, b]`.
#[inline]
pub fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let l2 = ab.length_sq();
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab.scale(t))).length()
}

/// Whether `p` lies inside the simple polygon `poly` (crossing number; points exactly
/// on the boundary may go either way).
pub fn point_in_polygon(p: Vec2, poly: &[Vec2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// Signed distance to an axis-aligned box of half extents `h` centred at the origin.
#[inline]
fn box_sdf(p: Vec2, h: Vec2) -> f32 {
    let qx = p.x.abs() - h.x;
    let qy = p.y.abs() - h.y;
    let ox = qx.max(0.0);
    let oy = qy.max(0.0);
    (ox * ox + oy * oy).sqrt() + qx.max(qy).min(0.0)
}

/// Outward normal of the box `[-h, h]` at the point nearest to `p` (the gradient of
/// its signed distance).
#[inline]
fn box_normal(p: Vec2, h: Vec2) -> Vec2 {
    let qx = p.x.abs() - h.x;
    let qy = p.y.abs() - h.y;
    let sx = if p.x < 0.0 { -1.0 } else { 1.0 };
    let sy = if p.y < 0.0 { -1.0 } else { 1.0 };
    if qx > 0.0 || qy > 0.0 {
        Vec2::new(sx * qx.max(0.0), sy * qy.max(0.0))
    } else if qx > qy {
        Vec2::new(sx, 0.0)
    } else {
        Vec2::new(0.0, sy)
    }
}

/// A shape with its rotation pre-computed, laid out for the hot casting loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedShape {
    /// Centre in world coordinates.
    pub center: Vec2,
    /// Half extents for a box; `(radius, radius)` for a circle.
    pub half: Vec2,
    /// Cosine of the yaw.
    pub cos: f32,
    /// Sine of the yaw.
    pub sin: f32,
    /// Whether this is a box (else a circle of radius `half.x`).
    pub is_box: bool,
    /// Bounding-circle radius (before inflation).
    pub bound: f32,
}

impl PreparedShape {
    /// Signed distance from `p` to the surface.
    #[inline]
    pub fn signed_distance(&self, p: Vec2) -> f32 {
        let d = p - self.center;
        if self.is_box {
            box_sdf(d.rotate_cs(self.cos, -self.sin), self.half)
        } else {
            d.length() - self.half.x
        }
    }

    /// Distance along the unit direction `dir` from `origin` at which a disc of radius
    /// `r` first touches the shape, if that happens within `max_t`.
    ///
    /// A disc that already touches or overlaps the shape at `origin` reports 0 when
    /// `dir` points into the shape and no hit when it points out of it (parry's
    /// `stop_at_penetration = false`): a sensor sphere grazing a wall still sees the
    /// free directions, and a UAV touching a wall is in contact only if it moves into it.
    #[inline]
    pub fn cast_disc(&self, origin: Vec2, dir: Vec2, r: f32, max_t: f32) -> Option<f32> {
        let rel = origin - self.center;
        // Bounding-circle rejection: two multiply-adds and a compare for the common miss.
        let reach = self.bound + r;
        let along = -rel.dot(dir);
        let perp = rel.cross(dir);
        if perp.abs() > reach || along < -reach || along - reach > max_t {
            return None;
        }
        if self.is_box {
            let o = rel.rotate_cs(self.cos, -self.sin);
            let d = dir.rotate_cs(self.cos, -self.sin);
            cast_rounded_box(o, d, self.half, r, max_t)
        } else {
            cast_circle(rel, dir, self.half.x + r, max_t)
        }
    }
}

/// First `t` in `[0, max_t]` at which `o + t d` (|d| = 1) is within `radius` of the origin.
///
/// Starting inside, the result is 0 when moving towards the centre and `None` when
/// moving away (the rule of [`PreparedShape::cast_disc`]).
#[inline]
pub fn cast_circle(o: Vec2, d: Vec2, radius: f32, max_t: f32) -> Option<f32> {
    let c = o.length_sq() - radius * radius;
    let b = o.dot(d);
    if c <= 0.0 {
        return (b < 0.0 || o.length_sq() == 0.0).then_some(0.0);
    }
    if b >= 0.0 {
        return None; // outside and moving away
    }
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    (t <= max_t).then_some(t.max(0.0))
}

/// Ray `o + t d` against the axis-aligned box `[-h, h]` (slab test); entry `t` if the
/// ray enters within `max_t`, 0 if `o` is inside.
#[inline]
fn slab(o: Vec2, d: Vec2, h: Vec2, max_t: f32) -> Option<f32> {
    let mut t0 = 0.0f32;
    let mut t1 = max_t;
    for (oc, dc, hc) in [(o.x, d.x, h.x), (o.y, d.y, h.y)] {
        if dc.abs() < 1e-12 {
            if oc.abs() > hc {
                return None;
            }
        } else {
            let inv = 1.0 / dc;
            let mut a = (-hc - oc) * inv;
            let mut b = (hc - oc) * inv;
            if a > b {
                std::mem::swap(&mut a, &mut b);
            }
            t0 = t0.max(a);
            t1 = t1.min(b);
            if t0 > t1 {
                return None;
            }
        }
    }
    Some(t0)
}

/// A disc of radius `r` cast from `o` along `d` against the axis-aligned box of half
/// extents `h`: the point cast against the rounded rectangle `box ⊕ disc(r)`, which is
/// the union of two crossed rectangles and four corner circles.
#[inline]
pub fn cast_rounded_box(o: Vec2, d: Vec2, h: Vec2, r: f32, max_t: f32) -> Option<f32> {
    if box_sdf(o, h) <= r {
        // Already in contact: a hit at 0 when moving into the box, none when moving
        // out (for a convex shape the disc then never touches it again).
        return (d.dot(box_normal(o, h)) < 0.0).then_some(0.0);
    }
    // Entry into the outer rectangle; a miss there is a miss of the rounded box.
    let t_outer = slab(o, d, Vec2::new(h.x + r, h.y + r), max_t)?;
    let p = Vec2::new(o.x + d.x * t_outer, o.y + d.y * t_outer);
    if p.x.abs() <= h.x || p.y.abs() <= h.y {
        // Entered through a flat face, which is part of the rounded box.
        return Some(t_outer);
    }
    // Entered through a corner square: the first hit is on one of the corner circles or
    // on a flat face reached after crossing the corner square.
    let mut best = f32::INFINITY;
    if let Some(t) = slab(o, d, Vec2::new(h.x + r, h.y), max_t) {
        best = best.min(t);
    }
    if let Some(t) = slab(o, d, Vec2::new(h.x, h.y + r), max_t) {
        best = best.min(t);
    }
    // Only the corner whose square was entered, and the corners the ray can still reach,
    // matter; testing all four is cheap and obviously correct.
    for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
        let c = Vec2::new(sx * h.x, sy * h.y);
        if let Some(t) = cast_circle(o - c, d, r, max_t) {
            best = best.min(t);
        }
    }
    (best <= max_t).then_some(best)
}

/// A disc of radius `r` at `o` moving along `d` inside the square arena `[-half, half]²`
/// bounded by walls: distance until it touches a wall (0 if it already does).
#[inline]
pub fn cast_arena_walls(o: Vec2, d: Vec2, half: f32, r: f32) -> f32 {
    let lim = half - r;
    let mut t = f32::INFINITY;
    for (oc, dc) in [(o.x, d.x), (o.y, d.y)] {
        if oc.abs() >= lim {
            // In contact: moving further out is a hit at 0; along or away is not.
            if oc * dc > 0.0 {
                return 0.0;
            }
        }
        if dc > 0.0 {
            t = t.min(((lim - oc) / dc).max(0.0));
        } else if dc < 0.0 {
            t = t.min(((-lim - oc) / dc).max(0.0));
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_half_open_range() {
        use std::f32::consts::PI;
        for i in -100..100 {
            let a = i as f32 * 0.37;
            let w = wrap_angle(a);
            assert!((-PI..PI).contains(&w), "{a} -> {w}");
            assert!(
                ((a - w) / std::f32::consts::TAU).fract().abs() < 1e-3
                    || ((a - w) / std::f32::consts::TAU).fract().abs() > 0.999
            );
        }
        assert_eq!(wrap_angle(PI), -PI);
    }

    #[test]
    fn circle_cast_hand_values() {
        // From (-5, 0) along +x against radius 1 at the origin: hits at t = 4.
        let t = cast_circle(Vec2::new(-5.0, 0.0), Vec2::new(1.0, 0.0), 1.0, 10.0).unwrap();
        assert!((t - 4.0).abs() < 1e-6);
        assert!(cast_circle(Vec2::new(-5.0, 0.0), Vec2::new(-1.0, 0.0), 1.0, 10.0).is_none());
        assert!(cast_circle(Vec2::new(-5.0, 0.0), Vec2::new(1.0, 0.0), 1.0, 3.9).is_none());
        assert_eq!(
            cast_circle(Vec2::new(0.5, 0.0), Vec2::new(-1.0, 0.0), 1.0, 1.0),
            Some(0.0)
        );
        assert_eq!(
            cast_circle(Vec2::new(0.5, 0.0), Vec2::new(1.0, 0.0), 1.0, 1.0),
            None
        );
    }

    #[test]
    fn rounded_box_cast_hits_face_and_corner() {
        let h = Vec2::new(1.0, 2.0);
        // Face: from (-5, 0) along +x with r = 0.5: touches at x = -1.5, t = 3.5.
        let t = cast_rounded_box(Vec2::new(-5.0, 0.0), Vec2::new(1.0, 0.0), h, 0.5, 13.0).unwrap();
        assert!((t - 3.5).abs() < 1e-6);
        // Corner: along +x at y = 2.3 (inside corner band 2 < y < 2.5): circle at (-1, 2) r 0.5.
        let t = cast_rounded_box(Vec2::new(-5.0, 2.3), Vec2::new(1.0, 0.0), h, 0.5, 13.0).unwrap();
        let expect = 4.0 - (0.25f32 - 0.09).sqrt();
        assert!((t - expect).abs() < 1e-5, "{t} vs {expect}");
        // Just past the rounded corner: miss.
        assert!(
            cast_rounded_box(Vec2::new(-5.0, 2.51), Vec2::new(1.0, 0.0), h, 0.5, 13.0).is_none()
        );
    }

    #[test]
    fn arena_wall_cast() {
        let t = cast_arena_walls(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), 20.0, 0.5);
        assert!((t - 19.5).abs() < 1e-6);
        let d = Vec2::from_angle(std::f32::consts::FRAC_PI_4);
        let t = cast_arena_walls(Vec2::new(0.0, 0.0), d, 20.0, 0.0);
        assert!((t - 20.0 * 2f32.sqrt()).abs() < 1e-4);
        assert_eq!(
            cast_arena_walls(Vec2::new(19.8, 0.0), Vec2::new(1.0, 0.0), 20.0, 0.5),
            0.0
        );
        // Touching the east wall but moving west: the west wall is the first contact.
        let t = cast_arena_walls(Vec2::new(19.8, 0.0), Vec2::new(-1.0, 0.0), 20.0, 0.5);
        assert!((t - 39.3).abs() < 1e-4, "{t}");
    }

    #[test]
    fn starting_in_contact_hits_only_when_moving_in() {
        let h = Vec2::new(1.0, 1.0);
        let o = Vec2::new(-1.3, 0.2); // 0.3 from the west face, r = 0.5 overlaps
        assert_eq!(
            cast_rounded_box(o, Vec2::new(1.0, 0.0), h, 0.5, 13.0),
            Some(0.0)
        );
        assert_eq!(
            cast_rounded_box(o, Vec2::new(-1.0, 0.0), h, 0.5, 13.0),
            None
        );
        assert_eq!(cast_rounded_box(o, Vec2::new(0.0, 1.0), h, 0.5, 13.0), None);
        assert_eq!(
            cast_circle(Vec2::new(0.9, 0.0), Vec2::new(-1.0, 0.0), 1.0, 5.0),
            Some(0.0)
        );
        assert_eq!(
            cast_circle(Vec2::new(0.9, 0.0), Vec2::new(1.0, 0.0), 1.0, 5.0),
            None
        );
    }
}
