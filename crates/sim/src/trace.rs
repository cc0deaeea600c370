//! A flown episode as plain data: the scene and every step, in a documented JSON schema
//! (`reppo env trace` writes it; a researcher loads it in Python with `json.load`).
//!
//! Schema `reppo-trace/1` (all lengths in metres, angles in radians, counter-clockwise
//! from +x; a point is `{"x": .., "y": ..}`):
//!
//! ```text
//! {
//!   "schema": "reppo-trace/1",
//!   "config": { ...the full simulator config... },
//!   "episode_seed": "u64",                  // a decimal string (a JSON number above 2^53
//!                                          // loses digits in JavaScript); older traces'
//!                                          // plain numbers are still read
//!   "policy": "random" | ...,
//!   "scene": {
//!     "scenario": "a" | "b" | "city" | "scene",
//!     "half_size": f32,                      // the world is [-half_size, half_size]^2
//!     "walls": [shape, ...],                 // the four border walls as 1 m thick boxes
//!     "obstacles": [shape, ...],             // {"kind":"box","center","half","yaw"}
//!                                            // or {"kind":"circle","center","radius"}
//!                                            // or {"kind":"segment","a","b"} (scenes)
//!     "polygons": [[point, ...], ...],       // scenes only: solid polygon obstacles
//!     "arena": [point, ...],                 // scenes only: a non-square arena's walls
//!     "target": {"center": point, "radius": f32},
//!     "uav_radius": f32,
//!     "sensor": {"rays": n, "offsets": [f32; n], "length": f32, "cast_radius": f32},
//!     "start": {"pos": point, "heading": f32, "speed": f32}
//!   },
//!   "scene.space": {"ceiling", "solids": [{"kind": "prism"|"cylinder"|"ball", ...}],
//!                   "start_z", "target_z"},   // space worlds only (b3d, city3d)
//!   "initial": {"pose": pose, "hits": [{"kind": "void"|"obstacle"|"target", "distance": f32}], "obs": [f32; 4n+4]},
//!   "steps": [{
//!     "t": 1-based step index,
//!     "action": [a0, a1],                    // as given by the policy (before clipping)
//!     "pose": pose after the step,
//!     "hits": [...], "rays": [f32; 4n],      // eq. 2 encoding after the step
//!     "obs": [f32; 4n+4],                    // full observation (absolute state, eq. 6)
//!     "reward": f32,
//!     "components": {"avoidance": f32, "step": f32, "navigation": f32},
//!     "terminated": bool, "truncated": bool,
//!     "outcome": "running" | "success" | "collision" | "timeout"
//!   }, ...],
//!   "summary": {"outcome": ..., "length": steps, "return": f32}
//! }
//! ```

use crate::config::{ScenarioKind, SimConfig};
use crate::env::{ObsMode, Outcome, Pose, RewardComponents, UavEnv};
use crate::episode::{AutoReset, Slot};
use crate::geometry::{Shape, Vec2};
use crate::sensor::RayHit;
use serde::{Deserialize, Serialize};

/// Schema identifier written into every trace.
pub const TRACE_SCHEMA: &str = "reppo-trace/1";

/// A `u64` seed in JSON as a decimal string, e.g. `"18446744073709551557"`.
///
/// A browser (or any reader that parses JSON numbers as doubles) keeps only 53 bits of a
/// number, so `18446744073709551557` would come back as `18446744073709552000` and replay
/// another episode (or none); a string survives every reader. Reading accepts both the
/// string and a plain non-negative integer (traces written before the change), never a
/// fraction or a sign.
pub mod seed_string {
    use serde::de::{self, Visitor};
    use serde::{Deserializer, Serializer};
    use std::fmt;

    /// Writes `seed` as its decimal string.
    pub fn serialize<S: Serializer>(seed: &u64, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(seed)
    }

    /// Reads a seed from a decimal string or a non-negative integer.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
        d.deserialize_any(SeedVisitor)
    }

    struct SeedVisitor;

    impl Visitor<'_> for SeedVisitor {
        type Value = u64;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a seed: a decimal string of an integer in [0, 2^64) (or that integer)")
        }

        fn visit_u64<E: de::Error>(self, v: u64) -> Result<u64, E> {
            Ok(v)
        }

        fn visit_i64<E: de::Error>(self, v: i64) -> Result<u64, E> {
            u64::try_from(v).map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
        }

        fn visit_str<E: de::Error>(self, v: &str) -> Result<u64, E> {
            let digits = !v.is_empty() && v.bytes().all(|b| b.is_ascii_digit());
            digits
                .then(|| v.parse().ok())
                .flatten()
                .ok_or_else(|| E::invalid_value(de::Unexpected::Str(v), &self))
        }
    }
}

/// The target ball.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetDesc {
    /// Centre.
    pub center: Vec2,
    /// Radius.
    pub radius: f32,
}

/// The sensor's geometry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorDesc {
    /// Number of rays.
    pub rays: usize,
    /// Ray angles relative to the heading, radians, in observation order.
    pub offsets: Vec<f32>,
    /// Ray length.
    pub length: f32,
    /// Sphere-cast radius.
    pub cast_radius: f32,
    /// Each ray's elevation, radians (space worlds only: `offsets` then holds every
    /// fan's azimuths in ray order).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub elevations: Vec<f32>,
}

/// The third dimension of a space world's scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpaceDesc {
    /// Ceiling height (the ground is z = 0).
    pub ceiling: f32,
    /// The solids (prisms, vertical cylinders, balls).
    pub solids: Vec<crate::geometry3::Solid>,
    /// The start's altitude.
    pub start_z: f32,
    /// The target's altitude.
    pub target_z: f32,
}

/// Everything static about an episode: what a picture or an analysis needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneDesc {
    /// Scenario.
    pub scenario: ScenarioKind,
    /// Half the world's side.
    pub half_size: f32,
    /// Border walls as boxes 1 m thick just outside the world square.
    pub walls: Vec<Shape>,
    /// Obstacles inside (in a scene also the segments of its polygons and arena).
    pub obstacles: Vec<Shape>,
    /// A scene's polygon obstacles (outer rings, solid; absent elsewhere).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub polygons: Vec<Vec<Vec2>>,
    /// A scene's arena polygon when it is not the world square (absent elsewhere).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub arena: Vec<Vec2>,
    /// The target.
    pub target: TargetDesc,
    /// UAV disc radius.
    pub uav_radius: f32,
    /// Sensor geometry.
    pub sensor: SensorDesc,
    /// The episode's start pose.
    pub start: Pose,
    /// Space worlds: heights, solids, start and target altitudes (absent in the plane).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub space: Option<SpaceDesc>,
}

impl SceneDesc {
    /// The scene of `env`'s current episode.
    pub fn of(env: &UavEnv) -> Self {
        let h = env.layout().half_size;
        let t = 0.5;
        let walls = vec![
            Shape::Box {
                center: Vec2::new(h + t, 0.0),
                half: Vec2::new(t, h + 2.0 * t),
                yaw: 0.0,
            },
            Shape::Box {
                center: Vec2::new(-h - t, 0.0),
                half: Vec2::new(t, h + 2.0 * t),
                yaw: 0.0,
            },
            Shape::Box {
                center: Vec2::new(0.0, h + t),
                half: Vec2::new(h + 2.0 * t, t),
                yaw: 0.0,
            },
            Shape::Box {
                center: Vec2::new(0.0, -h - t),
                half: Vec2::new(h + 2.0 * t, t),
                yaw: 0.0,
            },
        ];
        let cfg = env.config();
        SceneDesc {
            scenario: cfg.scenario,
            half_size: h,
            walls,
            obstacles: env.layout().shapes.clone(),
            polygons: env.layout().polygons.clone(),
            arena: env.layout().arena.clone(),
            target: TargetDesc {
                center: env.target(),
                radius: cfg.target.radius,
            },
            uav_radius: cfg.uav.radius,
            sensor: sensor_desc(env),
            start: env.start(),
            space: env.space_heights().map(|(start_z, target_z)| SpaceDesc {
                ceiling: cfg.space().ceiling,
                solids: env.solids().to_vec(),
                start_z,
                target_z,
            }),
        }
    }
}

/// The sensor's geometry; a space world's rays are every fan's, in ray order.
fn sensor_desc(env: &UavEnv) -> SensorDesc {
    let s = env.sensor();
    let cfg = env.config();
    if !cfg.scenario.is_space() {
        return SensorDesc {
            rays: s.rays(),
            offsets: s.offsets().to_vec(),
            length: s.length,
            cast_radius: s.cast_radius,
            elevations: Vec::new(),
        };
    }
    let fans = &cfg.space().elevations_deg;
    SensorDesc {
        rays: s.rays() * fans.len(),
        offsets: fans
            .iter()
            .flat_map(|_| s.offsets().iter().copied())
            .collect(),
        length: s.length,
        cast_radius: s.cast_radius,
        elevations: fans
            .iter()
            .flat_map(|e| std::iter::repeat_n(e.to_radians(), s.rays()))
            .collect(),
    }
}

/// The UAV as seen at one instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Pose.
    pub pose: Pose,
    /// Altitude and climb speed `[z, v_z]` (space worlds only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub altitude: Option<[f32; 2]>,
    /// Ray readings.
    pub hits: Vec<RayHit>,
    /// Observation (absolute state).
    pub obs: Vec<f32>,
}

/// One step of a trace.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// 1-based step index.
    pub t: u32,
    /// Action as the policy gave it (the world clips it to `[-1, 1]`).
    pub action: Vec<f32>,
    /// Pose after the step.
    pub pose: Pose,
    /// Altitude and climb speed `[z, v_z]` after the step (space worlds only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub altitude: Option<[f32; 2]>,
    /// Ray readings after the step.
    pub hits: Vec<RayHit>,
    /// The readings as the policy sees them (`sensor.encoding`; eq. 2 by default).
    pub rays: Vec<f32>,
    /// Full observation after the step (absolute state).
    pub obs: Vec<f32>,
    /// Reward.
    pub reward: f32,
    /// Its components.
    pub components: RewardComponents,
    /// Success or collision.
    pub terminated: bool,
    /// Timeout.
    pub truncated: bool,
    /// Outcome.
    pub outcome: Outcome,
}

/// Totals of a traced episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceSummary {
    /// How it ended.
    pub outcome: Outcome,
    /// Steps.
    pub length: u32,
    /// Sum of rewards.
    #[serde(rename = "return")]
    pub ret: f32,
}

/// A whole flown episode (schema in the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Always [`TRACE_SCHEMA`].
    pub schema: String,
    /// The simulator config.
    pub config: SimConfig,
    /// Seed of the episode, written as a decimal string (see [`seed_string`]).
    #[serde(with = "seed_string")]
    pub episode_seed: u64,
    /// Name of the policy that flew it.
    pub policy: String,
    /// The static scene.
    pub scene: SceneDesc,
    /// The state before the first step.
    pub initial: Snapshot,
    /// Every step.
    pub steps: Vec<StepRecord>,
    /// Totals.
    pub summary: TraceSummary,
}

impl Trace {
    /// The episode of `episode_seed` at its start, with no step flown (a picture of a
    /// scene, e.g. a space world's side view).
    pub fn at_start(cfg: &SimConfig, episode_seed: u64) -> Trace {
        let env = UavEnv::new(cfg, episode_seed);
        let mut obs = vec![0.0; cfg.spec(ObsMode::Absolute).obs_dim()];
        env.observe(ObsMode::Absolute, &mut obs);
        Trace {
            schema: TRACE_SCHEMA.into(),
            config: cfg.clone(),
            episode_seed,
            policy: "none".into(),
            scene: SceneDesc::of(&env),
            initial: Snapshot {
                pose: env.pose(),
                altitude: env.altitude().map(|(z, v)| [z, v]),
                hits: env.hits().to_vec(),
                obs,
            },
            steps: Vec::new(),
            summary: TraceSummary {
                outcome: Outcome::Running,
                length: 0,
                ret: 0.0,
            },
        }
    }

    /// Flies the episode of `episode_seed` with `policy` (called with the world and the
    /// observation in `mode`, returning an action) until it ends, recording every step.
    pub fn record(
        cfg: &SimConfig,
        episode_seed: u64,
        policy_name: &str,
        mode: ObsMode,
        mut policy: impl FnMut(&UavEnv, &[f32]) -> Vec<f32>,
    ) -> Trace {
        let mut slot = Slot::with_episode(cfg, episode_seed);
        let spec = cfg.spec(ObsMode::Absolute);
        let (d, ray_dim) = (spec.obs_dim(), spec.ray_dim());
        let mut obs = vec![0.0; d];
        let mut abs_obs = vec![0.0; d];
        let mut unused = vec![0.0; d];
        slot.env().observe(ObsMode::Absolute, &mut abs_obs);
        let initial = Snapshot {
            pose: slot.env().pose(),
            altitude: slot.env().altitude().map(|(z, v)| [z, v]),
            hits: slot.env().hits().to_vec(),
            obs: abs_obs.clone(),
        };
        let scene = SceneDesc::of(slot.env());
        slot.env().observe(mode, &mut obs);
        let mut steps = Vec::new();
        loop {
            let action = policy(slot.env(), &obs);
            let info = slot.step(&action, AutoReset::Never, mode, &mut obs, &mut unused);
            let env = slot.env();
            env.observe(ObsMode::Absolute, &mut abs_obs);
            steps.push(StepRecord {
                t: env.steps(),
                action,
                pose: env.pose(),
                altitude: env.altitude().map(|(z, v)| [z, v]),
                hits: env.hits().to_vec(),
                rays: abs_obs[..ray_dim].to_vec(),
                obs: abs_obs.clone(),
                reward: info.reward,
                components: info.components,
                terminated: info.terminated,
                truncated: info.truncated,
                outcome: info.outcome,
            });
            if info.ended() {
                return Trace {
                    schema: TRACE_SCHEMA.into(),
                    config: cfg.clone(),
                    episode_seed,
                    policy: policy_name.into(),
                    scene,
                    initial,
                    summary: TraceSummary {
                        outcome: info.outcome,
                        length: env.steps(),
                        ret: info.episode_return,
                    },
                    steps,
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 2^64 - 59, the largest prime below 2^64: as a JavaScript number it reads back as
    /// 18446744073709552000.
    const BIG: u64 = 18_446_744_073_709_551_557;

    #[test]
    fn trace_keeps_seeds_above_2_pow_53_exact_as_strings_and_reads_old_numeric_seeds() {
        let cfg = SimConfig::for_scenario(ScenarioKind::A);
        let t = Trace::at_start(&cfg, BIG);
        let v = serde_json::to_value(&t).unwrap();
        assert_eq!(v["episode_seed"], serde_json::json!("18446744073709551557"));
        let back: Trace = serde_json::from_value(v.clone()).unwrap();
        assert_eq!(back, t);
        // A trace written before seeds were strings: the same seed as a JSON number.
        let mut old = v;
        for (seed, number) in [(BIG, serde_json::json!(BIG)), (7, serde_json::json!(7))] {
            old["episode_seed"] = number;
            let back: Trace = serde_json::from_value(old.clone()).unwrap();
            assert_eq!(back.episode_seed, seed);
        }
        for bad in [
            serde_json::json!("-1"),
            serde_json::json!("+7"),
            serde_json::json!(" 7"),
            serde_json::json!(""),
            serde_json::json!("18446744073709551616"),
            serde_json::json!(-1),
            serde_json::json!(1.5),
            serde_json::json!(null),
        ] {
            old["episode_seed"] = bad.clone();
            let e = serde_json::from_value::<Trace>(old.clone()).unwrap_err();
            assert!(e.to_string().contains("seed"), "{bad}: {e}");
        }
    }
}
