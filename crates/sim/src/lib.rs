//! The RE-PPO UAV world (paper sections 2.1-2.3, 3.3, 4.1; every rule, default and
//! equation is in `docs/ENVIRONMENT.md`).
//!
//! A UAV at fixed altitude is a disc in the plane. Each step it turns and moves under
//! eq. 5, senses with a fan of sphere-cast rays (eq. 2) and is scored by eqs. 22-25.
//! Worlds (Scenario A, B, City, scenes, free altitude) are types behind [`World`]; their
//! layouts and spawns are pure functions of an episode seed.
//!
//! * [`SimConfig`]: every number, with the documented defaults, strict TOML.
//! * [`UavEnv`]: one episode; [`VecEnv`]: N of them into contiguous buffers on threads;
//!   [`WorldMix`]: a weighted list of worlds each episode draws from.
//! * [`RaySensor`], [`Layout`], [`geometry`]: the world's parts.
//! * [`Trace`]: a flown episode as data.
//!
//! This crate knows nothing of neural networks or pictures.
#![warn(missing_docs)]

pub mod bench;
pub mod config;
pub mod env;
pub mod episode;
mod error;
pub mod explore;
mod feasible;
pub mod flight;
pub mod geometry;
pub mod geometry3;
pub mod layout;
pub mod map;
pub mod mixture;
pub mod noise;
pub mod planner;
pub mod planner3;
mod pose;
pub mod ray_encoding;
pub mod rng;
pub mod scene;
pub mod sensor;
pub mod spec;
pub mod trace;
pub mod vec_env;
pub mod world;

pub use config::{ConfigError, RewardSet, ScenarioKind, SimConfig, StateConfig};
pub use env::{clip_action, ObsMode, Outcome, Pose, RewardComponents, StepInfo, UavEnv};
pub use episode::{AutoReset, Slot, SlotSnapshot, SlotStep, TRAIN_SEED_LIMIT};
pub use geometry::{Shape, Vec2};
pub use layout::{Layout, LayoutError};
pub use mixture::{Curriculum, CurriculumState, MixEntry, WorldMix, MAX_MIX_WORLDS};
pub use ray_encoding::{
    register_ray_encoding, registered_ray_encodings, RayEncoding, RayEncodingKind,
};
pub use reppo_pool::{available_cores, Pool};
pub use rng::{derive_seed, SimRng};
pub use scene::Scene;
pub use sensor::{HitKind, RayHit, RaySensor};
pub use spec::{EnvSpec, SpecMismatch, REWARD_TERMS};
pub use trace::{SceneDesc, Trace};
pub use vec_env::{VecEnv, VecEnvError, VecEnvSnapshot, MAX_ENVS};
pub use world::{register_world, registered_worlds, RegisterWorldError, World, WorldParam};
