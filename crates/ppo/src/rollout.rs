//! The rollout buffer and generalised advantage estimation.
//!
//! Everything is time-major: row `t * num_envs + i` is env `i` at step `t`. A rollout of
//! `T` steps is cut into chunks of `seq_len` steps per env; the hidden state at the start
//! of each chunk is stored so a minibatch of chunks replays the GRU from the state the
//! policy really had (zero where an episode starts).

/// Transitions of one rollout.
#[derive(Clone, Debug, Default)]
pub struct RolloutBuffer {
    /// Steps per env.
    pub t: usize,
    /// Envs.
    pub n: usize,
    /// Observation width.
    pub obs_dim: usize,
    /// Action width.
    pub action_dim: usize,
    /// Hidden width (0 without a GRU).
    pub hidden: usize,
    /// Chunk length.
    pub seq_len: usize,
    /// Observations, `T x N x obs_dim`.
    pub obs: Vec<f32>,
    /// 1 where the observation is the first of an episode.
    pub starts: Vec<f32>,
    /// Sampled (unclipped) actions, `T x N x action_dim`.
    pub actions: Vec<f32>,
    /// Log-probabilities of the actions under the rollout policy.
    pub logp: Vec<f32>,
    /// Value estimates.
    pub values: Vec<f32>,
    /// Rewards; a truncated step has `gamma * V(final observation)` added (bootstrap).
    pub rewards: Vec<f32>,
    /// 1 where the episode ended on this step (terminated or truncated).
    pub dones: Vec<f32>,
    /// Hidden state at the start of each chunk, `(T / seq_len) x N x hidden`.
    pub chunk_h: Vec<f32>,
    /// Value of the observation after the last step, per env.
    pub last_value: Vec<f32>,
    /// GAE advantages.
    pub advantages: Vec<f32>,
    /// Returns (advantages + values), the value targets.
    pub returns: Vec<f32>,
}

impl RolloutBuffer {
    /// An empty buffer for `t` steps of `n` envs of a world with contract `spec`.
    pub fn new(
        t: usize,
        n: usize,
        spec: reppo_sim::EnvSpec,
        hidden: usize,
        seq_len: usize,
    ) -> Self {
        let (obs_dim, action_dim) = (spec.obs_dim(), spec.action_dim);
        assert!(
            t.is_multiple_of(seq_len),
            "rollout length must be a multiple of the chunk length"
        );
        let rows = t * n;
        Self {
            t,
            n,
            obs_dim,
            action_dim,
            hidden,
            seq_len,
            obs: vec![0.0; rows * obs_dim],
            starts: vec![0.0; rows],
            actions: vec![0.0; rows * action_dim],
            logp: vec![0.0; rows],
            values: vec![0.0; rows],
            rewards: vec![0.0; rows],
            dones: vec![0.0; rows],
            chunk_h: vec![0.0; (t / seq_len) * n * hidden],
            last_value: vec![0.0; n],
            advantages: vec![0.0; rows],
            returns: vec![0.0; rows],
        }
    }

    /// Number of chunks per env.
    pub fn chunks(&self) -> usize {
        self.t / self.seq_len
    }

    /// Computes advantages and returns with GAE (Schulman et al. 2016):
    /// `delta_t = r_t + gamma V_{t+1} (1 - done_t) - V_t`,
    /// `A_t = delta_t + gamma lambda (1 - done_t) A_{t+1}`, `R_t = A_t + V_t`.
    ///
    /// A done step cuts the trace: a termination has nothing after it, a truncation's
    /// future is already in its reward as `gamma * V(final observation)`.
    pub fn compute_gae(&mut self, gamma: f32, lambda: f32) {
        gae(
            &self.rewards,
            &self.values,
            &self.dones,
            &self.last_value,
            self.t,
            self.n,
            gamma,
            lambda,
            &mut self.advantages,
        );
        for ((r, a), v) in self
            .returns
            .iter_mut()
            .zip(&self.advantages)
            .zip(&self.values)
        {
            *r = a + v;
        }
    }
}

/// GAE over time-major `[t x n]` arrays (see [`RolloutBuffer::compute_gae`]).
#[allow(clippy::too_many_arguments)]
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[f32],
    last_value: &[f32],
    t: usize,
    n: usize,
    gamma: f32,
    lambda: f32,
    adv: &mut [f32],
) {
    #[allow(clippy::needless_range_loop)] // `i` indexes a column of [t, n] arrays
    for i in 0..n {
        let mut last = 0.0f32;
        for s in (0..t).rev() {
            let k = s * n + i;
            let next_value = if s + 1 == t {
                last_value[i]
            } else {
                values[k + n]
            };
            let live = 1.0 - dones[k];
            let delta = rewards[k] + gamma * next_value * live - values[k];
            last = delta + gamma * lambda * live * last;
            adv[k] = last;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gae_matches_hand_computed_values() {
        // One env, 3 steps, no dones: gamma 0.5, lambda 0.5.
        let (g, l) = (0.5f32, 0.5f32);
        let r = [1.0, 0.0, 2.0];
        let v = [0.5, 1.0, 0.25];
        let last = [4.0];
        let mut adv = [0.0; 3];
        gae(&r, &v, &[0.0; 3], &last, 3, 1, g, l, &mut adv);
        let d2 = 2.0 + g * 4.0 - 0.25; // 3.75
        let d1 = 0.0 + g * 0.25 - 1.0; // -0.875
        let d0 = 1.0 + g * 1.0 - 0.5; // 1.0
        let a2 = d2;
        let a1 = d1 + g * l * a2;
        let a0 = d0 + g * l * a1;
        for (x, y) in adv.iter().zip([a0, a1, a2]) {
            assert!((x - y).abs() < 1e-6, "{adv:?}");
        }
    }

    #[test]
    fn termination_cuts_bootstrap_and_truncation_uses_its_reward() {
        // Env 0 terminates at step 1; env 1 is truncated at step 1 with the bootstrap
        // gamma * V(final) = 0.9 * 2.0 already in its reward.
        let (g, l) = (0.9f32, 0.97f32);
        let n = 2;
        let rewards = [0.0, 0.0, 1.0, 0.9 * 2.0, 0.0, 0.0];
        let values = [0.1, 0.1, 0.2, 0.2, 0.3, 0.3];
        let dones = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
        let last = [0.5, 0.5];
        let mut adv = [0.0; 6];
        gae(&rewards, &values, &dones, &last, 3, n, g, l, &mut adv);
        // Step 2 (new episodes): delta = 0 + g*0.5 - 0.3.
        let a2 = g * 0.5 - 0.3;
        assert!((adv[4] - a2).abs() < 1e-6 && (adv[5] - a2).abs() < 1e-6);
        // Step 1: terminal, no look-ahead.
        assert!((adv[2] - (1.0 - 0.2)).abs() < 1e-6);
        assert!((adv[3] - (1.8 - 0.2)).abs() < 1e-6);
        // Step 0: bootstraps from V_1 and A_1.
        let a0 = 0.0 + g * 0.2 - 0.1 + g * l * (1.0 - 0.2);
        assert!((adv[0] - a0).abs() < 1e-6);
    }
}
