//! The RE-PPO learner (paper sections 2.4 and 3): methods as data over `reppo-nn`'s
//! network bodies, rollouts on `reppo-sim`'s vectorised env, GAE, the recurrent PPO
//! update, checkpoints and evaluation.
//!
//! * [`TrainConfig`] (with [`PpoConfig`], [`Method`], [`NetSpec`]): everything that
//!   determines a run, validated field by field.
//! * [`Learner`]: rollout + update, its state in and out; no files.
//! * [`checkpoint`]: reproducible, validated `safetensors` checkpoints.
//! * [`eval`]: held-out evaluation of any [`eval::Pilot`].
//! * [`ComputeCount`]: the work a config implies (env steps, FLOPs, optimiser steps),
//!   counted without training.
//!
//! The run folder (CSV files, checkpoints on schedule, resume, report) is `reppo-run`'s.
#![warn(missing_docs)]

pub mod checkpoint;
pub mod compute;
pub mod config;
pub mod eval;
pub mod io;
pub mod learner;
pub mod loss;
pub mod metrics;
pub mod novelty;
pub mod phases;
pub mod rollout;

pub use checkpoint::{Checkpoint, CheckpointError};
pub use compute::ComputeCount;
pub use config::{
    paper_budget, Method, MethodInfo, NetSpec, PpoConfig, Precision, TrainConfig, METHODS,
};
pub use eval::{
    eval_episode_seed, evaluate, evaluate_pilot, evaluate_pilot_mixed, held_out_eval_seed,
    EvalReport, NetPilot, Pilot, WorldSummary,
};
pub use learner::{Learner, LearnerError, LearnerState, Update};
pub use metrics::{EpisodeRecord, MetricValue, UpdateMetrics};
pub use phases::PhaseTimes;
