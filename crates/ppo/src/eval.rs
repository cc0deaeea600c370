//! Evaluation: a policy flown for a number of episodes on seeds never used in training.

use crate::config::Method;
use crate::policy::PolicyRunner;
use rand::SeedableRng;
use reppo_nn::ActorCritic;
use reppo_sim::{derive_seed, Outcome, SimConfig, SimRng, Trace, UavEnv, TRAIN_SEED_LIMIT};
use serde::{Deserialize, Serialize};

/// The seed of evaluation episode `k` under `eval_seed`: always >= 2^63, where training
/// seeds never are.
pub fn eval_episode_seed(eval_seed: u64, k: u64) -> u64 {
    derive_seed(eval_seed ^ 0xe7a1_5eed, k) | TRAIN_SEED_LIMIT
}

/// One evaluation episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// Its seed.
    pub seed: u64,
    /// How it ended.
    pub outcome: Outcome,
    /// Steps.
    pub length: u32,
    /// Sum of rewards.
    #[serde(rename = "return")]
    pub ret: f32,
}

/// What `eval.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Episodes run.
    pub episodes: usize,
    /// Fraction that reached the target.
    pub success_rate: f64,
    /// Fraction that hit the step limit.
    pub timeout_rate: f64,
    /// Fraction that collided.
    pub collision_rate: f64,
    /// Mean episode return.
    pub mean_return: f64,
    /// Mean episode length.
    pub mean_length: f64,
    /// Scenario evaluated in.
    pub scenario: String,
    /// Method of the policy.
    pub method: String,
    /// Evaluation seed.
    pub seed: u64,
    /// Whether actions were sampled (else the mean action).
    pub stochastic: bool,
    /// Every episode.
    pub results: Vec<EpisodeResult>,
}

/// Flies `episodes` episodes of `sim` with the policy (all at once, batched inference)
/// and summarises them.
pub fn evaluate(
    model: &ActorCritic<f32>,
    method: Method,
    sim: &SimConfig,
    episodes: usize,
    seed: u64,
    stochastic: bool,
) -> EvalReport {
    let d = sim.obs_dim();
    let mode = method.obs_mode();
    let mut envs: Vec<UavEnv> = (0..episodes)
        .map(|k| UavEnv::new(sim, eval_episode_seed(seed, k as u64)))
        .collect();
    let mut results: Vec<Option<EpisodeResult>> = vec![None; episodes];
    let mut returns = vec![0.0f32; episodes];
    let mut rng = SimRng::seed_from_u64(derive_seed(seed, 0xac7));
    // Active envs are packed into the first rows each step; hidden states move with them.
    let mut active: Vec<usize> = (0..episodes).collect();
    let h = model.hidden_size();
    let mut hidden = vec![0.0f32; episodes * h];
    while !active.is_empty() {
        let n = active.len();
        let mut runner = PolicyRunner::new(model, method, n);
        let mut obs = vec![0.0f32; n * d];
        for (row, &e) in active.iter().enumerate() {
            envs[e].observe(mode, &mut obs[row * d..(row + 1) * d]);
        }
        runner.set_hidden(
            &active
                .iter()
                .flat_map(|&e| hidden[e * h..(e + 1) * h].to_vec())
                .collect::<Vec<_>>(),
        );
        let mut actions = vec![0.0f32; n * 2];
        runner.act(
            &obs,
            &mut actions,
            if stochastic { Some(&mut rng) } else { None },
        );
        let new_h = runner.hidden().to_vec();
        let mut still = Vec::with_capacity(n);
        for (row, &e) in active.iter().enumerate() {
            hidden[e * h..(e + 1) * h].copy_from_slice(&new_h[row * h..(row + 1) * h]);
            let info = envs[e].step([actions[2 * row], actions[2 * row + 1]]);
            returns[e] += info.reward;
            if info.terminated || info.truncated {
                results[e] = Some(EpisodeResult {
                    seed: envs[e].episode_seed(),
                    outcome: info.outcome,
                    length: envs[e].steps(),
                    ret: returns[e],
                });
            } else {
                still.push(e);
            }
        }
        active = still;
    }
    summarise(
        results
            .into_iter()
            .map(|r| r.expect("every episode ends"))
            .collect(),
        sim,
        method,
        seed,
        stochastic,
    )
}

/// Flies held-out episodes `0..episodes` of `seed` with the mean action and records
/// each as a [`Trace`] (for pictures).
pub fn fly(
    model: &ActorCritic<f32>,
    method: Method,
    sim: &SimConfig,
    seed: u64,
    episodes: usize,
) -> Vec<Trace> {
    (0..episodes)
        .map(|k| {
            let mut runner = PolicyRunner::new(model, method, 1);
            let mut act = [0.0f32; 2];
            Trace::record(
                sim,
                eval_episode_seed(seed, k as u64),
                method.name(),
                method.obs_mode(),
                |obs| {
                    runner.act(obs, &mut act, None);
                    act
                },
            )
        })
        .collect()
}

/// Rates and means of a list of episodes.
pub fn summarise(
    results: Vec<EpisodeResult>,
    sim: &SimConfig,
    method: Method,
    seed: u64,
    stochastic: bool,
) -> EvalReport {
    let n = results.len().max(1) as f64;
    let rate = |o: Outcome| results.iter().filter(|r| r.outcome == o).count() as f64 / n;
    EvalReport {
        episodes: results.len(),
        success_rate: rate(Outcome::Success),
        timeout_rate: rate(Outcome::Timeout),
        collision_rate: rate(Outcome::Collision),
        mean_return: results.iter().map(|r| r.ret as f64).sum::<f64>() / n,
        mean_length: results.iter().map(|r| r.length as f64).sum::<f64>() / n,
        scenario: sim.scenario.name().into(),
        method: method.name().into(),
        seed,
        stochastic,
        results,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eval_seeds_are_disjoint_from_training_seeds() {
        for k in 0..1000 {
            assert!(eval_episode_seed(3, k) >= TRAIN_SEED_LIMIT);
        }
        assert_ne!(eval_episode_seed(3, 0), eval_episode_seed(4, 0));
    }

    #[test]
    fn rates_sum_to_one_and_runs_are_reproducible() {
        let cfg = crate::TrainConfig::default();
        let model = ActorCritic::<f32>::new(&cfg.net_config(), 1).unwrap();
        let a = evaluate(&model, Method::RePpo, &cfg.sim, 12, 5, false);
        let b = evaluate(&model, Method::RePpo, &cfg.sim, 12, 5, false);
        assert_eq!(a, b);
        assert_eq!(a.episodes, 12);
        assert!((a.success_rate + a.timeout_rate + a.collision_rate - 1.0).abs() < 1e-12);
        let s = evaluate(&model, Method::RePpo, &cfg.sim, 12, 5, true);
        assert_eq!(s.episodes, 12);
    }
}
