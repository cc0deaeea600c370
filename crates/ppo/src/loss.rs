//! The PPO objective for a minibatch of recurrent sequences and its exact gradient.
//!
//! Per row `k` with ratio `rho = exp(logp - logp_old)` and advantage `A` (eq. 13):
//!
//! ```text
//! L = 1/M sum_k max(-A rho, -A clip(rho, 1-eps, 1+eps))       policy loss
//!   + c_v 1/M sum_k 0.5 (V_k - R_k)^2                            value loss
//!   - c_e H(log_std)                                             entropy bonus
//! ```
//!
//! Generic over [`BodyScalar`] so the same code is checked against central finite differences
//! in f64 (`tests` below) and run in f32 for training.

use reppo_nn::{ActorCritic, BodyScalar, DiagGaussian, SeqCache};

/// A minibatch (or one shard of it): `b` sequences of `t` steps, time-major.
#[derive(Clone, Debug, Default)]
pub struct Minibatch<T> {
    /// Steps per sequence.
    pub t: usize,
    /// Sequences.
    pub b: usize,
    /// Observations `t x b x obs_dim`.
    pub obs: Vec<T>,
    /// 1 where an episode starts (hidden state zeroed before that step).
    pub starts: Vec<T>,
    /// Hidden state before the first step, `b x hidden`.
    pub h0: Vec<T>,
    /// Actions `t x b x A`.
    pub actions: Vec<T>,
    /// Log-probabilities under the rollout policy.
    pub old_logp: Vec<T>,
    /// Advantages (already normalised if configured).
    pub advantages: Vec<T>,
    /// Value targets.
    pub returns: Vec<T>,
}

/// The loss coefficients.
#[derive(Clone, Copy, Debug)]
pub struct LossCoefs {
    /// PPO clip epsilon.
    pub clip: f64,
    /// Value-loss coefficient.
    pub vf: f64,
    /// Entropy coefficient.
    pub ent: f64,
}

/// Sums over the rows of a shard (divide by the minibatch's rows for means).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LossSums {
    /// Sum of the clipped policy-loss terms.
    pub policy: f64,
    /// Sum of `0.5 (V - R)^2`.
    pub value: f64,
    /// Sum of `(rho - 1) - log rho` (the "k3" KL estimator CleanRL logs).
    pub approx_kl: f64,
    /// Rows whose ratio left `[1 - eps, 1 + eps]`.
    pub clipped: f64,
    /// Rows.
    pub rows: f64,
}

impl LossSums {
    /// Adds another shard's sums.
    pub fn add(&mut self, o: &LossSums) {
        self.policy += o.policy;
        self.value += o.value;
        self.approx_kl += o.approx_kl;
        self.clipped += o.clipped;
        self.rows += o.rows;
    }
}

/// Forward and backward of the loss on one shard: accumulates `dL/dparams` into `grads`,
/// where `L` averages over `denom` rows (the whole minibatch, so shards add up to it).
/// The entropy term is added only when `with_entropy` (by exactly one shard).
#[allow(clippy::too_many_arguments)]
pub fn loss_and_grad<T: BodyScalar>(
    model: &ActorCritic<T>,
    mb: &Minibatch<T>,
    coefs: LossCoefs,
    denom: usize,
    with_entropy: bool,
    cache: &mut SeqCache<T>,
    grads: &mut [T],
) -> LossSums {
    let (t, b) = (mb.t, mb.b);
    let a_dim = model.action_dim();
    model.forward_seq(&mb.obs, &mb.h0, &mb.starts, t, b, cache);
    let log_std: Vec<T> = model.log_std().to_vec();
    let rows = t * b;
    let inv_m = T::from_f64(1.0 / denom as f64);
    let (lo, hi) = (T::from_f64(1.0 - coefs.clip), T::from_f64(1.0 + coefs.clip));
    let vf = T::from_f64(coefs.vf);
    let mut d_mean = vec![T::ZERO; rows * a_dim];
    let mut d_value = vec![T::ZERO; rows];
    let mut d_log_std = vec![T::ZERO; a_dim];
    let mut sums = LossSums {
        rows: rows as f64,
        ..Default::default()
    };
    for k in 0..rows {
        let mean = &cache.means()[k * a_dim..(k + 1) * a_dim];
        let act = &mb.actions[k * a_dim..(k + 1) * a_dim];
        let logp = DiagGaussian::log_prob(mean, &log_std, act);
        let log_ratio = logp - mb.old_logp[k];
        let ratio = log_ratio.exp();
        let adv = mb.advantages[k];
        let clipped_ratio = if ratio < lo {
            lo
        } else if ratio > hi {
            hi
        } else {
            ratio
        };
        let pg1 = -adv * ratio;
        let pg2 = -adv * clipped_ratio;
        // max(pg1, pg2): the gradient flows only through the unclipped term when it is
        // the larger one; a clipped ratio is a constant.
        let (pg, d_logp) = if pg1 >= pg2 {
            (pg1, -adv * ratio * inv_m)
        } else {
            (pg2, T::ZERO)
        };
        sums.policy += pg.to_f64();
        if d_logp != T::ZERO {
            DiagGaussian::log_prob_grad(
                mean,
                &log_std,
                act,
                d_logp,
                &mut d_mean[k * a_dim..(k + 1) * a_dim],
                &mut d_log_std,
            );
        }
        let dv = cache.values()[k] - mb.returns[k];
        sums.value += 0.5 * (dv * dv).to_f64();
        d_value[k] = vf * dv * inv_m;
        sums.approx_kl += ((ratio - T::ONE) - log_ratio).to_f64();
        if ratio < lo || ratio > hi {
            sums.clipped += 1.0;
        }
    }
    if with_entropy && coefs.ent != 0.0 {
        DiagGaussian::entropy_grad(&log_std, T::from_f64(-coefs.ent), &mut d_log_std);
    }
    model.backward_seq(cache, &d_mean, &d_value, &d_log_std, grads);
    sums
}

/// The scalar loss of [`loss_and_grad`] from its sums (what the gradient differentiates).
pub fn total_loss(sums: &LossSums, coefs: LossCoefs, denom: usize, entropy: f64) -> f64 {
    (sums.policy + coefs.vf * sums.value) / denom as f64 - coefs.ent * entropy
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use reppo_nn::body::{mlp::MlpOptions, omi::OmiOptions};
    use reppo_nn::{BodyConfig, NetConfig};
    use reppo_sim::SimRng;

    fn tiny(body: BodyConfig) -> NetConfig {
        NetConfig {
            ray_dim: 6,
            state_dim: 2,
            map_dim: 0,
            action_dim: 2,
            body,
            actor: vec![5],
            critic: vec![4],
            init_log_std: -0.3,
            separate_critic: false,
        }
    }

    fn batch(model: &ActorCritic<f64>, t: usize, b: usize, rng: &mut SimRng) -> Minibatch<f64> {
        let d = model.obs_dim();
        let h = model.hidden_size();
        let mut mb = Minibatch {
            t,
            b,
            obs: (0..t * b * d)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect(),
            starts: vec![0.0; t * b],
            h0: (0..b * h).map(|_| rng.random_range(-0.5..0.5)).collect(),
            actions: (0..t * b * 2)
                .map(|_| rng.random_range(-1.5..1.5))
                .collect(),
            old_logp: vec![0.0; t * b],
            advantages: (0..t * b).map(|_| rng.random_range(-2.0..2.0)).collect(),
            returns: (0..t * b).map(|_| rng.random_range(-1.0..1.0)).collect(),
        };
        mb.starts[2 * b + 1] = 1.0; // an episode starts mid-sequence in sequence 1
                                    // Old log-probs near the current ones, so ratios straddle the clip range.
        let mut cache = SeqCache::default();
        model.forward_seq(&mb.obs, &mb.h0, &mb.starts, t, b, &mut cache);
        for k in 0..t * b {
            let lp = DiagGaussian::log_prob(
                &cache.means()[2 * k..2 * k + 2],
                model.log_std(),
                &mb.actions[2 * k..2 * k + 2],
            );
            let shift: f64 = if k % 3 == 0 {
                rng.random_range(0.3..0.6)
            } else {
                rng.random_range(-0.1..0.1)
            };
            mb.old_logp[k] = lp + if k % 2 == 0 { shift } else { -shift };
        }
        mb
    }

    fn loss_value(model: &ActorCritic<f64>, mb: &Minibatch<f64>, coefs: LossCoefs) -> f64 {
        let mut cache = SeqCache::default();
        let mut g = vec![0.0; model.num_params()];
        let sums = loss_and_grad(model, mb, coefs, mb.t * mb.b, true, &mut cache, &mut g);
        total_loss(
            &sums,
            coefs,
            mb.t * mb.b,
            DiagGaussian::entropy(model.log_std()),
        )
    }

    /// The whole PPO loss through a BPTT unroll against central finite differences.
    #[test]
    fn ppo_loss_gradient_matches_finite_differences() {
        for body in [
            OmiOptions {
                perception: vec![5],
                state: vec![3],
                gru: 4,
                ..Default::default()
            }
            .to_config(),
            MlpOptions { hidden: vec![6] }.to_config(),
        ] {
            let model = ActorCritic::<f64>::new(&tiny(body.clone()), 3).unwrap();
            let mut rng = SimRng::seed_from_u64(8);
            let mb = batch(&model, 5, 3, &mut rng);
            let coefs = LossCoefs {
                clip: 0.2,
                vf: 0.5,
                ent: 0.01,
            };
            let mut cache = SeqCache::default();
            let mut g = vec![0.0; model.num_params()];
            let sums = loss_and_grad(&model, &mb, coefs, 15, true, &mut cache, &mut g);
            assert!(
                sums.clipped > 0.0 && sums.clipped < 15.0,
                "both branches of the clip must be exercised"
            );
            let eps = 1e-6;
            let mut worst: f64 = 0.0;
            #[allow(clippy::needless_range_loop)]
            for i in 0..model.num_params() {
                let mut p = model.clone();
                p.params_mut()[i] += eps;
                let up = loss_value(&p, &mb, coefs);
                p.params_mut()[i] -= 2.0 * eps;
                let down = loss_value(&p, &mb, coefs);
                let fd = (up - down) / (2.0 * eps);
                let err = (fd - g[i]).abs() / (1e-6 + fd.abs().max(g[i].abs()));
                worst = worst.max(if (fd - g[i]).abs() < 1e-8 { 0.0 } else { err });
            }
            assert!(worst < 1e-4, "{body:?}: worst relative error {worst}");
        }
    }

    #[test]
    fn shards_add_up_to_the_whole_minibatch() {
        let model = ActorCritic::<f64>::new(
            &tiny(
                OmiOptions {
                    perception: vec![5],
                    state: vec![3],
                    gru: 4,
                    ..Default::default()
                }
                .to_config(),
            ),
            1,
        )
        .unwrap();
        let mut rng = SimRng::seed_from_u64(2);
        let mb = batch(&model, 4, 4, &mut rng);
        let coefs = LossCoefs {
            clip: 0.2,
            vf: 0.5,
            ent: 0.0,
        };
        let mut whole = vec![0.0; model.num_params()];
        loss_and_grad(
            &model,
            &mb,
            coefs,
            16,
            true,
            &mut SeqCache::default(),
            &mut whole,
        );
        let mut parts = vec![0.0; model.num_params()];
        for (s, cols) in [(0usize, 0..2usize), (1, 2..4)] {
            let pick = |v: &Vec<f64>, w: usize| -> Vec<f64> {
                (0..mb.t)
                    .flat_map(|t| {
                        cols.clone()
                            .flat_map(move |c| (0..w).map(move |j| (t, c, j)))
                    })
                    .map(|(t, c, j)| v[(t * mb.b + c) * w + j])
                    .collect()
            };
            let h = model.hidden_size();
            let shard = Minibatch {
                t: mb.t,
                b: 2,
                obs: pick(&mb.obs, model.obs_dim()),
                starts: pick(&mb.starts, 1),
                h0: cols
                    .clone()
                    .flat_map(|c| mb.h0[c * h..(c + 1) * h].to_vec())
                    .collect(),
                actions: pick(&mb.actions, 2),
                old_logp: pick(&mb.old_logp, 1),
                advantages: pick(&mb.advantages, 1),
                returns: pick(&mb.returns, 1),
            };
            loss_and_grad(
                &model,
                &shard,
                coefs,
                16,
                s == 0,
                &mut SeqCache::default(),
                &mut parts,
            );
        }
        for (a, b) in whole.iter().zip(&parts) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
