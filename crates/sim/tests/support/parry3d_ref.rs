//! The 3D solids as parry3d shapes: the reference of `tests/ray_reference_3d.rs`,
//! `tests/space.rs` and `benches/caster3d.rs` (included by `#[path]`).

use parry3d::math::{Pose as PPose, Vector as PVec};
use parry3d::shape::{Ball, Cuboid, Cylinder, Shape};
use reppo_sim::geometry3::Solid;

/// `s` as a parry pose and shape (parry's cylinder stands on its y axis: turned onto z).
pub fn parry_of(s: &Solid) -> (PPose, Box<dyn Shape>) {
    match *s {
        Solid::Prism {
            center,
            half,
            yaw,
            z0,
            z1,
        } => (
            PPose::new(
                PVec::new(center.x, center.y, 0.5 * (z0 + z1)),
                PVec::new(0.0, 0.0, yaw),
            ),
            Box::new(Cuboid::new(PVec::new(half.x, half.y, 0.5 * (z1 - z0)))),
        ),
        Solid::Cylinder {
            center,
            radius,
            z0,
            z1,
        } => (
            PPose::new(
                PVec::new(center.x, center.y, 0.5 * (z0 + z1)),
                PVec::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0),
            ),
            Box::new(Cylinder::new(0.5 * (z1 - z0), radius)),
        ),
        Solid::Ball { center, radius } => (
            PPose::new(PVec::new(center.x, center.y, center.z), PVec::ZERO),
            Box::new(Ball::new(radius)),
        ),
    }
}
