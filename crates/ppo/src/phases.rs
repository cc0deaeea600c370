//! Where an update's wall time goes (issue 22's accounting, `reppo bench train --phases`).
//!
//! The learner adds each phase's elapsed time as it runs; nothing here feeds back into
//! training, so results are the same with or without anyone reading it.

use serde::Serialize;
use std::time::{Duration, Instant};

/// Wall time of the learner's phases, summed over every update since it was built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PhaseTimes {
    /// Updates timed.
    pub updates: u64,
    /// Minibatch steps timed (updates x epochs x minibatches).
    pub minibatches: u64,
    /// The network's inference steps of the rollouts (every env's action and value, the
    /// bootstrap values of truncated episodes and of the step after each rollout).
    pub rollout_inference: Duration,
    /// `VecEnv::step` in the rollouts (the envs on the learner's threads).
    pub env_step: Duration,
    /// The rest of the rollouts: sampling actions, log-probabilities, rewards and
    /// episode bookkeeping, copies into the buffer.
    pub rollout_other: Duration,
    /// Generalised advantage estimation.
    pub gae: Duration,
    /// Shuffling, advantage moments and copying each shard's minibatch out of the buffer.
    pub gather: Duration,
    /// The shards' forward passes, losses and backward passes (in parallel on the
    /// learner's threads: the wall time of all of them).
    pub shards: Duration,
    /// Summing the shards' gradients and loss sums in their fixed order.
    pub reduce: Duration,
    /// The global gradient norm and its clipping.
    pub clip: Duration,
    /// Adam and the log-std clamp.
    pub adam: Duration,
    /// Of the rollouts' inference, the time inside matrix products, summed over the
    /// threads that ran them (zero unless `reppo_nn::product_clock` ran).
    pub inference_products: Duration,
    /// The FLOPs of those products (`2 m k n` each; bootstrap steps included).
    pub inference_product_flops: u64,
    /// Of the shards' phase, the time inside matrix products, summed over the threads
    /// that ran them (zero unless `reppo_nn::product_clock` ran).
    pub shard_products: Duration,
    /// The FLOPs of those products (`2 m k n` each).
    pub shard_product_flops: u64,
}

impl PhaseTimes {
    /// Total timed wall time.
    pub fn total(&self) -> Duration {
        self.rollout() + self.learn() + self.gae
    }

    /// The rollouts' time.
    pub fn rollout(&self) -> Duration {
        self.rollout_inference + self.env_step + self.rollout_other
    }

    /// The epochs' time (gather, shards, reduction, clipping, Adam).
    pub fn learn(&self) -> Duration {
        self.gather + self.shards + self.reduce + self.clip + self.adam
    }

    /// The phases by name, in the order an update runs them.
    pub fn named(&self) -> [(&'static str, Duration); 9] {
        [
            ("rollout: inference", self.rollout_inference),
            ("rollout: env step", self.env_step),
            ("rollout: other", self.rollout_other),
            ("GAE", self.gae),
            ("learn: gather", self.gather),
            ("learn: shards fwd+bwd", self.shards),
            ("learn: reduce", self.reduce),
            ("learn: clip", self.clip),
            ("learn: Adam", self.adam),
        ]
    }
}

/// Runs `f` and adds its wall time to `slot`: each step of an update is one call, so the
/// algorithm reads top to bottom with the stopwatch outside it (issue 41: it had been
/// threaded through thirteen `t = lap(t, ..)` calls).
#[inline]
pub(crate) fn timed<R>(slot: &mut Duration, f: impl FnOnce() -> R) -> R {
    let t0 = Instant::now();
    let out = f();
    *slot += t0.elapsed();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parts_add_up_to_the_total() {
        let ms = Duration::from_millis;
        let t = PhaseTimes {
            rollout_inference: ms(1),
            env_step: ms(2),
            rollout_other: ms(3),
            gae: ms(4),
            gather: ms(5),
            shards: ms(6),
            reduce: ms(7),
            clip: ms(8),
            adam: ms(9),
            ..Default::default()
        };
        assert_eq!(t.rollout(), ms(6));
        assert_eq!(t.learn(), ms(35));
        assert_eq!(t.total(), ms(45));
        let named: Duration = t.named().iter().map(|(_, d)| *d).sum();
        assert_eq!(named, t.total());
    }
}
