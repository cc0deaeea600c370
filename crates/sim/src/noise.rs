//! Domain randomisation and robustness (issue 25, item 3): noise on what the UAV senses
//! and does, and a steady wind. All off by default (and then not written into configs),
//! so the paper's world is unchanged to the bit.
//!
//! Every draw comes from a stream derived from the episode seed and the step index, never
//! from a generator carried along, so an episode stays a pure function of its seed and a
//! restored episode continues exactly.
//!
//! * **Distance noise** (`distance_sd`, metres): each ray's *observed* distance gets
//!   Gaussian noise and is clipped to `[0, sensor.length]`; a void ray stays void.
//! * **Dropout** (`dropout`, a probability): each ray independently reads void in the
//!   observation.
//! * **Actuation noise** (`action_sd`, in action units): Gaussian noise on every action
//!   component before it is clipped to `[-1, 1]`.
//! * **Wind** (`wind`, m/s): each episode draws a speed uniformly in `[0, wind]` and a
//!   direction uniformly; the UAV drifts with it (the step's displacement is the flown
//!   one plus the wind's), into obstacles as well.
//!
//! The rewards are the world's: the avoidance term reads the true distances, not the
//! noisy observation.

use crate::error::{within, ConfigError};
use crate::geometry::Vec2;
use crate::rng::{derive_seed, standard_normal, uniform, SimRng};
use crate::sensor::{HitKind, RayHit};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// The `[noise]` section (module docs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseConfig {
    /// Standard deviation of the noise on each observed ray distance, metres.
    pub distance_sd: f32,
    /// Probability that a ray reads void in the observation.
    pub dropout: f32,
    /// Standard deviation of the noise on each action component, action units.
    pub action_sd: f32,
    /// Largest steady wind speed, metres per second.
    pub wind: f32,
}

/// Stream indices under the episode seed (apart from the layout's and spawn's).
const SENSOR_STREAM: u64 = 0x6e01;
const ACTION_STREAM: u64 = 0x6e02;
const WIND_STREAM: u64 = 0x6e03;

/// The names of the `[noise]` fields, in order (for `reppo eval --noise` and errors).
pub const NOISE_FIELDS: [&str; 4] = ["distance_sd", "dropout", "action_sd", "wind"];

impl NoiseConfig {
    /// Whether every option is off (the paper's world).
    pub fn is_off(&self) -> bool {
        *self == Self::default()
    }

    /// Whether the observation is perturbed.
    pub fn senses(&self) -> bool {
        self.distance_sd > 0.0 || self.dropout > 0.0
    }

    /// Checks the ranges, naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        within("noise.distance_sd", self.distance_sd, 0.0, false, 100.0)?;
        within("noise.dropout", self.dropout, 0.0, false, 1.0)?;
        within("noise.action_sd", self.action_sd, 0.0, false, 10.0)?;
        within("noise.wind", self.wind, 0.0, false, 100.0)
    }

    /// Sets the field `name` (one of [`NOISE_FIELDS`]) to `value`.
    pub fn set(&mut self, name: &str, value: f32) -> Result<(), ConfigError> {
        let slot = match name {
            "distance_sd" => &mut self.distance_sd,
            "dropout" => &mut self.dropout,
            "action_sd" => &mut self.action_sd,
            "wind" => &mut self.wind,
            _ => {
                return Err(ConfigError::new(
                    &format!("noise.{name}"),
                    value,
                    format!(
                        "no such noise option (options: {})",
                        NOISE_FIELDS.join(", ")
                    ),
                ))
            }
        };
        *slot = value;
        self.validate()
    }

    /// The episode's steady wind velocity, m/s (zero when `wind` is off).
    pub fn wind_of(&self, episode_seed: u64) -> Vec2 {
        if self.wind <= 0.0 {
            return Vec2::default();
        }
        let mut rng = SimRng::seed_from_u64(derive_seed(episode_seed, WIND_STREAM));
        let speed = uniform(&mut rng, 0.0, self.wind);
        let dir = uniform(&mut rng, -std::f32::consts::PI, std::f32::consts::PI);
        Vec2::from_angle(dir).scale(speed)
    }

    /// Adds the actuation noise of step `step` of the episode to `action` (unclipped:
    /// the env clips afterwards).
    pub fn perturb_action(&self, episode_seed: u64, step: u32, action: &mut [f32]) {
        let mut rng = step_rng(episode_seed, ACTION_STREAM, step);
        for a in action {
            *a += self.action_sd * standard_normal(&mut rng);
        }
    }

    /// The observed readings after step `step` (0: at reset): `truth` with distance
    /// noise and dropout, written into `out`.
    pub fn perturb_hits(
        &self,
        episode_seed: u64,
        step: u32,
        length: f32,
        truth: &[RayHit],
        out: &mut Vec<RayHit>,
    ) {
        let mut rng = step_rng(episode_seed, SENSOR_STREAM, step);
        out.clear();
        out.extend(truth.iter().map(|h| {
            // Both draws always happen, so one ray's outcome never shifts another's.
            let noise = self.distance_sd * standard_normal(&mut rng);
            let drop = uniform(&mut rng, 0.0, 1.0) < self.dropout;
            if drop {
                RayHit {
                    kind: HitKind::Void,
                    distance: length,
                }
            } else if h.kind == HitKind::Void {
                *h
            } else {
                RayHit {
                    kind: h.kind,
                    distance: (h.distance + noise).clamp(0.0, length),
                }
            }
        }));
    }
}

fn step_rng(episode_seed: u64, stream: u64, step: u32) -> SimRng {
    SimRng::seed_from_u64(derive_seed(
        derive_seed(episode_seed, stream),
        u64::from(step),
    ))
}
