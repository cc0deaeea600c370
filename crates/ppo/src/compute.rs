//! What a training run computes, counted from its config alone (issue 43, item 3).
//!
//! Wall-clock on a shared host swings by 30% and more, so a search that fixes a compute
//! budget needs a unit that does not: this module counts, without training, the work a
//! run's config implies — env steps, the matrix products' FLOPs of the rollout's inference
//! and of the epochs' forward and backward passes, the optimiser steps and the parameters
//! each of them touches. A cost model (`bench/fast`) turns the counts into seconds with
//! coefficients fitted once against a quiet machine's clock; the counts themselves are a
//! pure function of the config.

use reppo_nn::{ActorCritic, NetError};

use crate::TrainConfig;

/// The work of one run, counted from its config (see the module's doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ComputeCount {
    /// Updates the run takes (`total_steps` rounded up to whole updates).
    pub updates: u64,
    /// Env steps of the run (whole updates).
    pub env_steps: u64,
    /// FLOPs (`2 m k n` per product) of the rollouts' inference: one forward pass per
    /// step and one after each rollout, over every env (bootstraps of truncated
    /// episodes, a few per rollout, not counted).
    pub inference_flops: u64,
    /// FLOPs of the epochs' forward and backward passes over every rollout row.
    pub learn_flops: u64,
    /// Optimiser steps (minibatches over all epochs and updates): each sums the shards'
    /// gradients, takes the clipping norm and an Adam step over every parameter.
    pub optimizer_steps: u64,
    /// The network's parameters.
    pub params: u64,
}

impl ComputeCount {
    /// Counts the work `cfg` implies (an error only for a network that cannot be built).
    pub fn of(cfg: &TrainConfig) -> Result<Self, NetError> {
        // The flops are the built network's own accounting (the same numbers
        // `reppo bench train --phases` prints); building it costs milliseconds.
        let model = ActorCritic::<f32>::new(&cfg.net_config(), 0)?;
        let p = &cfg.ppo;
        let updates = cfg.total_updates();
        let rows = p.num_envs * p.num_steps;
        let inference = (p.num_steps as u64 + 1) * model.forward_flops(p.num_envs);
        let learn =
            p.update_epochs as u64 * (model.forward_flops(rows) + model.backward_flops(rows));
        // The learner's minibatches: every env's chunks of `seq_len` steps, taken
        // `seqs_per_minibatch` at a time (the last one may be short).
        let sequences = (p.num_envs * (p.num_steps / p.seq_len)) as u64;
        let minibatches = sequences.div_ceil(p.seqs_per_minibatch as u64);
        Ok(ComputeCount {
            updates,
            env_steps: cfg.planned_steps(),
            inference_flops: updates * inference,
            learn_flops: updates * learn,
            optimizer_steps: updates * p.update_epochs as u64 * minibatches,
            params: model.num_params() as u64,
        })
    }

    /// The counts of one update (a run of one update's steps).
    pub fn per_update(&self) -> ComputeCount {
        let u = self.updates.max(1);
        ComputeCount {
            updates: 1,
            env_steps: self.env_steps / u,
            inference_flops: self.inference_flops / u,
            learn_flops: self.learn_flops / u,
            optimizer_steps: self.optimizer_steps / u,
            params: self.params,
        }
    }
}
