//! The UAV's kinematic state, [`Pose`]: what the episode ([`crate::UavEnv`]) keeps and
//! the flights (`crate::flight`) move, in its own module so that neither imports the
//! other for it.

use crate::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// The UAV's kinematic state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position, metres.
    pub pos: Vec2,
    /// Heading, radians in `[-pi, pi)`, counter-clockwise from +x.
    pub heading: f32,
    /// Speed set by the last action, metres per second (0 at reset).
    pub speed: f32,
}
