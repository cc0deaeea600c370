//! How the UAV moves and senses in its world's dimensions (issue 23).
//!
//! [`crate::UavEnv`] steps and observes along one path for every world: clip the action,
//! turn and set the speed (eq. 5), sweep the UAV's ball along the step's displacement,
//! stop at the first contact or arrival, sense, score. What depends on the dimension is a
//! [`Flight`]: the action's and state's widths, the sweep, the sensing, the state part of
//! the observation and the distance to the target. [`Plane`] is the paper's fixed
//! altitude; [`Space`] adds altitude and climb (`b3d`, `city3d`). A world picks one with
//! [`crate::World::free_altitude`]. A new flight is a file implementing [`Flight`], one
//! variant of `HeldFlight` and its line in `with_flight!`.
//!
//! The two keep their own geometry kernels (discs against 2D shapes, balls against
//! solids) so the plane's numbers stay bit-identical to the paper-era code (the golden
//! tests hold them).

mod plane;
mod space;

pub use plane::Plane;
pub use space::Space;

use crate::config::SimConfig;
use crate::geometry::Vec2;
use crate::geometry3::Solid;
use crate::layout::Layout;
use crate::pose::Pose;
use crate::rng::SimRng;
use crate::sensor::{RayHit, RaySensor};
use crate::spec::ObsMode;

/// Clips an action component to `[-1, 1]`; NaN counts as 0 (half speed / keep heading), so
/// a broken policy cannot put NaN into the world.
#[inline]
pub fn clip_action(a: f32) -> f32 {
    if a.is_nan() {
        0.0
    } else {
        a.clamp(-1.0, 1.0)
    }
}

/// The distances a step's sweep found along its displacement (metres, along the unit
/// direction the flight keeps until [`Flight::advance`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sweep {
    /// Length of the displacement.
    pub dist: f32,
    /// Distance to the first contact (may exceed `dist`; infinity when none in reach).
    pub t_col: f32,
    /// Distance to arrival at the target, if within `dist`.
    pub t_arr: Option<f32>,
}

/// What the state part of an observation is computed from.
#[derive(Clone, Copy, Debug)]
pub struct StateFrame {
    /// The current pose.
    pub pose: Pose,
    /// The episode's start pose (DRPAR's origin).
    pub start: Pose,
    /// Absolute (eq. 6) or start-relative (DRPAR).
    pub mode: ObsMode,
    /// Metres `x` and `y` are divided by: half the world's side (eq. 6), or
    /// `state.position_scale`.
    pub half: f32,
    /// Top speed, metres per second.
    pub max_speed: f32,
}

/// The dimension-dependent part of an episode (module docs).
pub trait Flight: std::fmt::Debug + Send + Sync {
    /// Numbers per action: speed and turn, then this flight's own (e.g. climb).
    fn action_dim(&self) -> usize;
    /// Numbers in the state part of an observation.
    fn state_dim(&self) -> usize;
    /// Starts an episode on `layout` (drawn from `layout_seed`), drawing what the flight
    /// adds to the spawn (e.g. altitudes) from `spawn_rng`.
    fn begin(&mut self, cfg: &SimConfig, layout: &Layout, layout_seed: u64, spawn_rng: &mut SimRng);
    /// Reads every ray from `pos` at `heading`.
    #[allow(clippy::too_many_arguments)]
    fn sense(
        &mut self,
        layout: &Layout,
        sensor: &RaySensor,
        pos: Vec2,
        heading: f32,
        target: Vec2,
        target_radius: f32,
    );
    /// The latest readings (every fan's, in ray order).
    fn hits(&self) -> &[RayHit];
    /// The distance of the nearest obstacle among the latest readings (infinite when none
    /// reads one): the minimum over [`Flight::hits`] in ray order, which a flight may find
    /// while sensing instead.
    #[inline]
    fn nearest_obstacle(&self) -> f32 {
        self.hits()
            .iter()
            .filter(|h| h.kind == crate::sensor::HitKind::Obstacle)
            .fold(f32::INFINITY, |m, h| m.min(h.distance))
    }
    /// Sweeps the UAV's ball (radius `r`) from `pos` at the new `heading` and `speed` for
    /// `dt`, `extra` being the action numbers past speed and turn (as given: the flight
    /// clips them with [`crate::clip_action`]); `reach` is
    /// the arrival distance from the target's centre; `drift` is a steady wind's
    /// velocity added to the flown one (zero but under `noise.wind`). Keeps the
    /// displacement for [`Flight::advance`].
    #[allow(clippy::too_many_arguments)]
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
    ) -> Sweep;
    /// Moves `t` metres along the last sweep's displacement: the new ground position and
    /// the distance moved.
    fn advance(&mut self, t: f32) -> (Vec2, f32);
    /// Distance from the UAV at ground position `pos` (at the flight's altitude) to the
    /// target's centre.
    fn target_distance(&self, pos: Vec2, target: Vec2) -> f32;
    /// Writes the state part of the observation (`out` is [`Flight::state_dim`] long).
    fn write_state(&self, frame: &StateFrame, out: &mut [f32]);
    /// Obstacles the latest sensing kept within reach and the fan's wedge.
    fn near_count(&self) -> usize;
    /// Altitude and climb speed `(z, v_z)`, at free altitude.
    fn altitude(&self) -> Option<(f32, f32)> {
        None
    }
    /// The start's and the target's altitudes, at free altitude.
    fn heights(&self) -> Option<(f32, f32)> {
        None
    }
    /// The solids standing on the layout, at free altitude.
    fn solids(&self) -> &[Solid] {
        &[]
    }
    /// Puts the UAV back at altitude `z` climbing at `vz` (a checkpoint's restore); the
    /// plane has no altitude and ignores it.
    fn set_altitude(&mut self, _z: f32, _vz: f32) {}
}

/// The flight an env holds. [`crate::UavEnv`]'s stepping path is generic over
/// [`Flight`] and entered through [`with_flight!`], one match per call, so each flight's
/// step is compiled on its own without dispatch (a boxed trait object cost the plane's
/// step 3-5% of its instructions: its calls could not be inlined).
#[derive(Clone, Debug)]
pub(crate) enum HeldFlight {
    /// The paper's fixed altitude.
    Plane(Plane),
    /// Free altitude.
    Space(Space),
}

/// Runs `$body` with `$f` bound to the flight held in `$held` (a `&HeldFlight` or a
/// `&mut HeldFlight`); the one place that lists the flights.
macro_rules! with_flight {
    ($held:expr, $f:ident => $body:expr) => {
        match $held {
            $crate::flight::HeldFlight::Plane($f) => $body,
            $crate::flight::HeldFlight::Space($f) => $body,
        }
    };
}
pub(crate) use with_flight;

impl HeldFlight {
    /// The flight of a validated `cfg`'s world: [`Space`] where the world flies at free
    /// altitude, [`Plane`] otherwise; `offsets` are the sensor's azimuths.
    pub(crate) fn for_config(cfg: &SimConfig, offsets: &[f32]) -> Self {
        if cfg.scenario.is_space() {
            HeldFlight::Space(Space::new(cfg, offsets))
        } else {
            HeldFlight::Plane(Plane::new(offsets.len()))
        }
    }
}
