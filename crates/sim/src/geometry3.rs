//! Space geometry for free altitude (issue 12, in progress): vectors, the solids of a 3D
//! world and sphere casts against them.
//!
//! A sphere of radius `r` cast against a solid is a point cast against the solid grown by
//! `r` (its Minkowski sum with the ball), as in the plane (`geometry.rs`):
//!
//! * a **prism** (a box turned about the vertical axis: pillars, walls, buildings) grows
//!   into a rounded box: the union of the box grown along each axis alone, twelve edge
//!   cylinders and eight corner balls;
//! * a **vertical cylinder** (trunks, columns) grows into the union of the cylinder widened
//!   by `r`, the cylinder lengthened by `r` at both ends, and two tori at its rims (the
//!   one part without a closed form: a ray against a torus is a quartic, solved here by
//!   sphere tracing its exact distance, which never overshoots a root);
//! * a **ball** (canopies, the target) grows into a ball;
//! * the **ground** `z = 0` and the **ceiling** `z = ceiling` are planes.
//!
//! The rules at contact are the plane's: a sphere that already touches a solid reports 0
//! when it moves into it and no hit when it moves out. `tests/ray_reference_3d.rs` checks
//! every cast against `parry3d` on seeded random scenes.

use crate::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// A 3D vector in metres (x east, y north, z up) or a unit direction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vec3 {
    /// East.
    pub x: f32,
    /// North.
    pub y: f32,
    /// Up.
    pub z: f32,
}

impl Vec3 {
    /// A vector from its coordinates.
    #[inline]
    pub const fn new(x: f32, y: f32, z: f32) -> Self {
        Self { x, y, z }
    }
    /// Dot product.
    #[inline]
    pub fn dot(self, o: Self) -> f32 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Squared length.
    #[inline]
    pub fn length_sq(self) -> f32 {
        self.dot(self)
    }
    /// Length.
    #[inline]
    pub fn length(self) -> f32 {
        self.length_sq().sqrt()
    }
    /// Scaled by `s`.
    #[inline]
    pub fn scale(self, s: f32) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }
    /// The horizontal part.
    #[inline]
    pub fn xy(self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
    /// The unit vector at heading `heading` (radians from +x) and elevation `elevation`
    /// (radians above the horizontal).
    #[inline]
    pub fn from_angles(heading: f32, elevation: f32) -> Self {
        let (sh, ch) = heading.sin_cos();
        let (se, ce) = elevation.sin_cos();
        Self::new(ce * ch, ce * sh, se)
    }
}

impl std::ops::Add for Vec3 {
    type Output = Vec3;
    #[inline]
    fn add(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl std::ops::Sub for Vec3 {
    type Output = Vec3;
    #[inline]
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

/// A solid of a 3D world.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Solid {
    /// A box turned by `yaw` about the vertical axis, from height `z0` to `z1`.
    Prism {
        /// Centre of its footprint.
        center: Vec2,
        /// Half extents of its footprint along its own axes.
        half: Vec2,
        /// Rotation of its x axis from the world's, counter-clockwise, radians.
        yaw: f32,
        /// Bottom height.
        z0: f32,
        /// Top height.
        z1: f32,
    },
    /// A vertical cylinder from height `z0` to `z1`.
    Cylinder {
        /// Centre of its footprint.
        center: Vec2,
        /// Radius.
        radius: f32,
        /// Bottom height.
        z0: f32,
        /// Top height.
        z1: f32,
    },
    /// A ball.
    Ball {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
}

impl Solid {
    /// Centre of the smallest ball around the solid's axis-aligned box, and that ball's
    /// radius (for culling).
    pub fn bounding_ball(&self) -> (Vec3, f32) {
        match *self {
            Solid::Prism {
                center,
                half,
                z0,
                z1,
                ..
            } => {
                let hz = 0.5 * (z1 - z0);
                (
                    Vec3::new(center.x, center.y, 0.5 * (z0 + z1)),
                    (half.length_sq() + hz * hz).sqrt(),
                )
            }
            Solid::Cylinder {
                center,
                radius,
                z0,
                z1,
            } => {
                let hz = 0.5 * (z1 - z0);
                (
                    Vec3::new(center.x, center.y, 0.5 * (z0 + z1)),
                    (radius * radius + hz * hz).sqrt(),
                )
            }
            Solid::Ball { center, radius } => (center, radius),
        }
    }

    /// Signed distance from `p` to the solid's surface (negative inside).
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        match *self {
            Solid::Prism {
                center,
                half,
                yaw,
                z0,
                z1,
            } => {
                let (s, c) = yaw.sin_cos();
                let l = (p.xy() - center).rotate_cs(c, -s);
                let hz = 0.5 * (z1 - z0);
                box3_sdf(
                    Vec3::new(l.x, l.y, p.z - 0.5 * (z0 + z1)),
                    Vec3::new(half.x, half.y, hz),
                )
            }
            Solid::Cylinder {
                center,
                radius,
                z0,
                z1,
            } => {
                let rho = (p.xy() - center).length();
                let hz = 0.5 * (z1 - z0);
                let dx = rho - radius;
                let dz = (p.z - 0.5 * (z0 + z1)).abs() - hz;
                let (ox, oz) = (dx.max(0.0), dz.max(0.0));
                (ox * ox + oz * oz).sqrt() + dx.max(dz).min(0.0)
            }
            Solid::Ball { center, radius } => (p - center).length() - radius,
        }
    }

    /// Distance along unit `d` from `o` at which a sphere of radius `r` first touches the
    /// solid, if within `max_t` (see the module docs for the rule at contact).
    pub fn cast_sphere(&self, o: Vec3, d: Vec3, r: f32, max_t: f32) -> Option<f32> {
        self.prepare().cast_sphere(o, d, r, max_t)
    }

    /// The form the hot loop casts against: bounding ball and rotation computed once.
    pub fn prepare(&self) -> PreparedSolid {
        let (bc, br) = self.bounding_ball();
        let (sin, cos) = match *self {
            Solid::Prism { yaw, .. } => yaw.sin_cos(),
            _ => (0.0, 1.0),
        };
        let hb = match *self {
            Solid::Prism { half, .. } => half.length(),
            Solid::Cylinder { radius, .. } | Solid::Ball { radius, .. } => radius,
        };
        PreparedSolid {
            solid: *self,
            bc,
            br,
            hb,
            cos,
            sin,
        }
    }
}

/// A [`Solid`] with its bounding ball and rotation pre-computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedSolid {
    /// The solid.
    pub solid: Solid,
    /// Centre of its bounding ball.
    pub bc: Vec3,
    /// Radius of its bounding ball.
    pub br: f32,
    /// Radius of its footprint's bounding circle about `bc`'s x and y.
    pub hb: f32,
    cos: f32,
    sin: f32,
}

impl PreparedSolid {
    /// [`Solid::cast_sphere`].
    #[inline]
    pub fn cast_sphere(&self, o: Vec3, d: Vec3, r: f32, max_t: f32) -> Option<f32> {
        // Bounding-ball rejection, as in the plane.
        let rel = o - self.bc;
        let reach = self.br + r;
        let along = -rel.dot(d);
        let perp2 = (rel.length_sq() - along * along).max(0.0);
        if perp2 > reach * reach || along < -reach || along - reach > max_t {
            return None;
        }
        match self.solid {
            Solid::Prism {
                center,
                half,
                z0,
                z1,
                ..
            } => {
                // The cast's heights over [0, max_t] must meet the grown prism's.
                let (za, zb) = (o.z, o.z + d.z * max_t);
                if za.max(zb) < z0 - r || za.min(zb) > z1 + r {
                    return None;
                }
                let (s, c) = (self.sin, self.cos);
                let zc = 0.5 * (z0 + z1);
                let (l, ld) = if s == 0.0 && c == 1.0 {
                    (o.xy() - center, d.xy())
                } else {
                    ((o.xy() - center).rotate_cs(c, -s), d.xy().rotate_cs(c, -s))
                };
                cast_rounded_box3(
                    Vec3::new(l.x, l.y, o.z - zc),
                    Vec3::new(ld.x, ld.y, d.z),
                    Vec3::new(half.x, half.y, 0.5 * (z1 - z0)),
                    r,
                    max_t,
                )
            }
            Solid::Cylinder {
                center,
                radius,
                z0,
                z1,
            } => {
                let zc = 0.5 * (z0 + z1);
                cast_rounded_cylinder(
                    Vec3::new(o.x - center.x, o.y - center.y, o.z - zc),
                    d,
                    radius,
                    0.5 * (z1 - z0),
                    r,
                    max_t,
                )
            }
            Solid::Ball { center, radius } => cast_ball(o - center, d, radius + r, max_t),
        }
    }
}

/// Signed distance to the box `[-h, h]` (3D).
#[inline]
fn box3_sdf(p: Vec3, h: Vec3) -> f32 {
    let q = Vec3::new(p.x.abs() - h.x, p.y.abs() - h.y, p.z.abs() - h.z);
    let o = Vec3::new(q.x.max(0.0), q.y.max(0.0), q.z.max(0.0));
    o.length() + q.x.max(q.y).max(q.z).min(0.0)
}

/// Outward direction of the box `[-h, h]` at the point nearest to `p`.
#[inline]
fn box3_normal(p: Vec3, h: Vec3) -> Vec3 {
    let q = [p.x.abs() - h.x, p.y.abs() - h.y, p.z.abs() - h.z];
    let s = [p.x.signum(), p.y.signum(), p.z.signum()];
    if q.iter().any(|v| *v > 0.0) {
        Vec3::new(
            s[0] * q[0].max(0.0),
            s[1] * q[1].max(0.0),
            s[2] * q[2].max(0.0),
        )
    } else {
        let k = if q[0] >= q[1] && q[0] >= q[2] {
            0
        } else if q[1] >= q[2] {
            1
        } else {
            2
        };
        let mut n = [0.0; 3];
        n[k] = s[k];
        Vec3::new(n[0], n[1], n[2])
    }
}

/// First `t` in `[0, max_t]` at which `o + t d` is within `radius` of the origin (0 when
/// starting inside and moving towards the centre; none when moving away).
#[inline]
pub fn cast_ball(o: Vec3, d: Vec3, radius: f32, max_t: f32) -> Option<f32> {
    let c = o.length_sq() - radius * radius;
    let b = o.dot(d);
    if c <= 0.0 {
        return (b < 0.0 || o.length_sq() == 0.0).then_some(0.0);
    }
    if b >= 0.0 {
        return None;
    }
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    (t <= max_t).then_some(t.max(0.0))
}

/// Ray against the box `[-h, h]` (slabs): entry `t` within `max_t` (0 inside).
#[inline]
fn slab3(o: Vec3, d: Vec3, h: Vec3, max_t: f32) -> Option<f32> {
    let (mut t0, mut t1) = (0.0f32, max_t);
    for (oc, dc, hc) in [(o.x, d.x, h.x), (o.y, d.y, h.y), (o.z, d.z, h.z)] {
        if dc.abs() < 1e-12 {
            if oc.abs() > hc {
                return None;
            }
        } else {
            let inv = 1.0 / dc;
            let (mut a, mut b) = ((-hc - oc) * inv, (hc - oc) * inv);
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

/// First entry of the ray into the infinite cylinder of radius `r` around the axis
/// through `(u0, v0)` in the (u, v) plane (`ou, ov, du, dv` the ray's coordinates in that
/// plane), within `max_t`; the ray starts outside.
#[inline]
fn cylinder_entry(ou: f32, ov: f32, du: f32, dv: f32, r: f32) -> Option<f32> {
    let a = du * du + dv * dv;
    if a < 1e-12 {
        return None;
    }
    let b = ou * du + ov * dv;
    let c = ou * ou + ov * ov - r * r;
    let disc = b * b - a * c;
    if disc < 0.0 || b >= 0.0 && c > 0.0 {
        return None;
    }
    Some(((-b - disc.sqrt()) / a).max(0.0))
}

/// A sphere of radius `r` from `o` along `d` against the box of half extents `h` (its
/// own frame): the point cast against `box ⊕ ball(r)`, the union of the box grown along
/// each axis alone, twelve edge cylinders and eight corner balls.
pub fn cast_rounded_box3(o: Vec3, d: Vec3, h: Vec3, r: f32, max_t: f32) -> Option<f32> {
    let grown = Vec3::new(h.x + r, h.y + r, h.z + r);
    let inside_grown = o.x.abs() <= grown.x && o.y.abs() <= grown.y && o.z.abs() <= grown.z;
    if inside_grown && box3_sdf(o, h) <= r {
        return (d.dot(box3_normal(o, h)) < 0.0).then_some(0.0);
    }
    // A miss of the grown box (the cheap common case) is a miss of the rounded box.
    let t_outer = slab3(o, d, grown, max_t)?;
    let p = o + d.scale(t_outer);
    let outside = (p.x.abs() > h.x) as u8 + (p.y.abs() > h.y) as u8 + (p.z.abs() > h.z) as u8;
    if outside <= 1 {
        return Some(t_outer); // through a flat face of the rounded box
    }
    let mut best = f32::INFINITY;
    for g in [
        Vec3::new(h.x + r, h.y, h.z),
        Vec3::new(h.x, h.y + r, h.z),
        Vec3::new(h.x, h.y, h.z + r),
    ] {
        if let Some(t) = slab3(o, d, g, max_t) {
            best = best.min(t);
        }
    }
    let hs = [h.x, h.y, h.z];
    let os = [o.x, o.y, o.z];
    let ds = [d.x, d.y, d.z];
    // Edges along axis k at the corners (±h_i, ±h_j) of the other two axes.
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        for (si, sj) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
            let (ci, cj) = (si * hs[i], sj * hs[j]);
            if let Some(t) = cylinder_entry(os[i] - ci, os[j] - cj, ds[i], ds[j], r) {
                if t < best && t <= max_t && (os[k] + ds[k] * t).abs() <= hs[k] {
                    best = t;
                }
            }
        }
    }
    for sx in [1.0, -1.0] {
        for sy in [1.0, -1.0] {
            for sz in [1.0, -1.0] {
                let c = Vec3::new(sx * h.x, sy * h.y, sz * h.z);
                if let Some(t) = cast_ball(o - c, d, r, max_t) {
                    best = best.min(t);
                }
            }
        }
    }
    (best <= max_t).then_some(best)
}

/// A sphere of radius `r` from `o` along `d` against the vertical cylinder of radius `rc`
/// and half height `hz` centred at the origin: the point cast against the cylinder grown
/// by `r` (see the module docs).
pub fn cast_rounded_cylinder(
    o: Vec3,
    d: Vec3,
    rc: f32,
    hz: f32,
    r: f32,
    max_t: f32,
) -> Option<f32> {
    let sdf = |p: Vec3| {
        let dx = p.xy().length() - rc;
        let dz = p.z.abs() - hz;
        let (ox, oz) = (dx.max(0.0), dz.max(0.0));
        (ox * ox + oz * oz).sqrt() + dx.max(dz).min(0.0)
    };
    if sdf(o) <= r {
        // In contact: moving in when the ray points against the outward direction.
        let rho = o.xy().length();
        let dx = rho - rc;
        let dz = o.z.abs() - hz;
        let radial = if rho > 0.0 {
            o.xy().scale(1.0 / rho)
        } else {
            Vec2::new(1.0, 0.0)
        };
        let n = if dx > 0.0 || dz > 0.0 {
            let (nx, nz) = (dx.max(0.0), dz.max(0.0) * o.z.signum());
            Vec3::new(radial.x * nx, radial.y * nx, nz)
        } else if dx > dz {
            Vec3::new(radial.x, radial.y, 0.0)
        } else {
            Vec3::new(0.0, 0.0, o.z.signum())
        };
        return (d.dot(n) < 0.0).then_some(0.0);
    }
    let mut best = f32::INFINITY;
    // The side, widened by r, over the cylinder's height.
    if let Some(t) = cylinder_entry(o.x, o.y, d.x, d.y, rc + r) {
        if t <= max_t && (o.z + d.z * t).abs() <= hz {
            best = t;
        }
    }
    // The caps, lifted by r, over the cylinder's footprint.
    if d.z.abs() > 1e-12 {
        for zc in [hz + r, -hz - r] {
            let t = (zc - o.z) / d.z;
            if t >= 0.0 && t < best && t <= max_t {
                let q = o + d.scale(t);
                if q.xy().length_sq() <= rc * rc {
                    best = t;
                }
            }
        }
    }
    // The rims: tori of tube radius r around the circles of radius rc at z = ±hz, only
    // within the slab |z ∓ hz| <= r. Their distance is 1-Lipschitz along the ray, so
    // stepping by it never passes a root.
    for zr in [hz, -hz] {
        let (lo, hi) = if d.z.abs() > 1e-12 {
            let a = (zr - r - o.z) / d.z;
            let b = (zr + r - o.z) / d.z;
            (a.min(b).max(0.0), a.max(b).min(max_t).min(best))
        } else if (o.z - zr).abs() <= r {
            (0.0, max_t.min(best))
        } else {
            continue;
        };
        let torus = |t: f32| {
            let q = o + d.scale(t);
            let dr = q.xy().length() - rc;
            (dr * dr + (q.z - zr) * (q.z - zr)).sqrt() - r
        };
        let mut t = lo;
        for _ in 0..200 {
            if t > hi {
                break;
            }
            let g = torus(t);
            if g <= 1e-6 {
                best = best.min(t);
                break;
            }
            t += g.max(1e-6);
        }
    }
    (best <= max_t).then_some(best)
}

/// A sphere of radius `r` at height `z` moving with vertical component `dz` (of a unit
/// direction) between the ground `z = 0` and the ceiling: distance until it touches
/// either (0 when it touches one and moves into it; infinity when moving level).
#[inline]
pub fn cast_ground_ceiling(z: f32, dz: f32, ceiling: f32, r: f32) -> f32 {
    if dz < 0.0 {
        if z <= r {
            return 0.0;
        }
        (z - r) / -dz
    } else if dz > 0.0 {
        if z >= ceiling - r {
            return 0.0;
        }
        (ceiling - r - z) / dz
    } else {
        f32::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_values() {
        // A ball at the origin of radius 1, cast from x = -5 with r = 0.5: 3.5.
        let b = Solid::Ball {
            center: Vec3::default(),
            radius: 1.0,
        };
        let t = b.cast_sphere(
            Vec3::new(-5.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            0.5,
            13.0,
        );
        assert!((t.unwrap() - 3.5).abs() < 1e-6);
        // A 2 m pillar up to 10 m: level from x = -5 at z = 5 hits the face at 3.5.
        let p = Solid::Prism {
            center: Vec2::new(0.0, 0.0),
            half: Vec2::new(1.0, 1.0),
            yaw: 0.0,
            z0: 0.0,
            z1: 10.0,
        };
        let t = p.cast_sphere(
            Vec3::new(-5.0, 0.0, 5.0),
            Vec3::new(1.0, 0.0, 0.0),
            0.5,
            13.0,
        );
        assert!((t.unwrap() - 3.5).abs() < 1e-6);
        // Over its top (z = 10.6 > 10 + 0.5): a miss; at z = 10.3 the top edge is hit.
        assert!(p
            .cast_sphere(
                Vec3::new(-5.0, 0.0, 10.6),
                Vec3::new(1.0, 0.0, 0.0),
                0.5,
                13.0
            )
            .is_none());
        let t = p
            .cast_sphere(
                Vec3::new(-5.0, 0.0, 10.3),
                Vec3::new(1.0, 0.0, 0.0),
                0.5,
                13.0,
            )
            .unwrap();
        let expect = 4.0 - (0.25f32 - 0.09).sqrt();
        assert!((t - expect).abs() < 1e-5, "{t} vs {expect}");
        // A trunk of radius 0.3 up to 4 m: from above, straight down onto its top.
        let c = Solid::Cylinder {
            center: Vec2::new(0.0, 0.0),
            radius: 0.3,
            z0: 0.0,
            z1: 4.0,
        };
        let t = c.cast_sphere(
            Vec3::new(0.0, 0.0, 9.0),
            Vec3::new(0.0, 0.0, -1.0),
            0.5,
            13.0,
        );
        assert!((t.unwrap() - 4.5).abs() < 1e-5);
        // Ground and ceiling.
        assert_eq!(cast_ground_ceiling(3.0, -1.0, 20.0, 0.5), 2.5);
        assert_eq!(cast_ground_ceiling(3.0, 0.5, 20.0, 0.5), 33.0);
        assert_eq!(cast_ground_ceiling(0.4, -0.1, 20.0, 0.5), 0.0);
    }
}
