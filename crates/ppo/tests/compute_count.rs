//! `ComputeCount` counts, from the config alone, what the learner then really does: the
//! products' FLOPs the product clock measures, the optimiser steps it takes, its network's
//! parameters. (Its own test binary: the product clock is process-wide.)

use reppo_ppo::{ComputeCount, Learner, Method, TrainConfig};
use reppo_sim::{ScenarioKind, SimConfig};

fn config(method: Method) -> TrainConfig {
    let mut cfg = TrainConfig {
        method,
        total_steps: 2 * 4 * 16,
        seed: 3,
        threads: 2,
        eval_episodes: 0,
        sim: SimConfig::for_scenario(ScenarioKind::B),
        ..TrainConfig::default()
    };
    cfg.ppo.num_envs = 4;
    cfg.ppo.num_steps = 16;
    cfg.ppo.seq_len = 8;
    // 8 sequences in minibatches of 3: the last one of each epoch is short.
    cfg.ppo.seqs_per_minibatch = 3;
    cfg.ppo.update_epochs = 2;
    cfg
}

#[test]
fn compute_count_matches_what_the_learner_does() {
    reppo_nn::product_clock::run(true);
    for method in [Method::RE_PPO, Method::PPO] {
        let cfg = config(method);
        let count = ComputeCount::of(&cfg).unwrap();
        let mut t = Learner::new(cfg).unwrap();
        while !t.finished() {
            t.update().unwrap();
        }
        let times = t.phase_times();
        assert_eq!(count.updates, 2, "{method:?}");
        assert_eq!(count.env_steps, t.global_step(), "{method:?}");
        assert_eq!(count.optimizer_steps, times.minibatches, "{method:?}");
        assert_eq!(count.optimizer_steps, 2 * 2 * 3, "{method:?}");
        assert_eq!(count.learn_flops, times.shard_product_flops, "{method:?}");
        // No episode is truncated in 32 steps (the timeout is 1000), so no bootstrap
        // inference beyond the counted passes.
        assert_eq!(
            count.inference_flops, times.inference_product_flops,
            "{method:?}"
        );
        assert_eq!(count.params, t.model().num_params() as u64, "{method:?}");
        assert_eq!(count.per_update().learn_flops * 2, count.learn_flops);
    }
}
