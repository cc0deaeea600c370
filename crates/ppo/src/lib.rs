//! The RE-PPO learner (paper sections 2.4 and 3): methods as networks over `reppo-nn`,
//! rollouts on `reppo-sim`'s vectorised env, GAE, the recurrent PPO update,
//! checkpoints, training and evaluation.
#![warn(missing_docs)]

pub mod io;
