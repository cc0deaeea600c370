//! The RE-PPO learner (paper sections 2.4 and 3): methods as networks over `reppo-nn`,
//! rollouts on `reppo-sim`'s vectorised env, GAE, the recurrent PPO update,
//! checkpoints, training and evaluation.
#![warn(missing_docs)]

pub mod config;
pub mod io;
pub mod loss;
pub mod rollout;

pub use config::{Method, PpoConfig, TrainConfig};
pub mod checkpoint;
pub mod eval;
pub mod policy;
pub mod train;

pub use eval::{evaluate, EvalReport};
pub use train::{Trainer, UpdateStats};
