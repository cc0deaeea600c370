//! `ppo.min_log_std`: a floor under the policy's learned log standard deviation, held after
//! every optimiser step; off by default and then absent from `config.toml`.

use reppo_ppo::{Learner, Method, TrainConfig};
use reppo_sim::{ScenarioKind, SimConfig};

fn config(floor: Option<f64>) -> TrainConfig {
    let mut cfg = TrainConfig {
        method: Method::PPO,
        total_steps: 4 * 8 * 32,
        seed: 5,
        threads: 1,
        eval_episodes: 0,
        sim: SimConfig::for_scenario(ScenarioKind::B),
        ..TrainConfig::default()
    };
    cfg.ppo.num_envs = 8;
    cfg.ppo.num_steps = 32;
    cfg.ppo.seq_len = 8;
    cfg.ppo.seqs_per_minibatch = 8;
    cfg.ppo.learning_rate = 3e-3;
    cfg.ppo.init_log_std = 0.0;
    cfg.ppo.min_log_std = floor;
    cfg
}

fn trained_log_std(floor: Option<f64>) -> Vec<f32> {
    let mut t = Learner::new(config(floor)).unwrap();
    while !t.finished() {
        t.update().unwrap();
        if let Some(f) = floor {
            assert!(
                t.model().log_std().iter().all(|&v| v >= f as f32),
                "{:?}",
                t.model().log_std()
            );
        }
    }
    t.model().log_std().to_vec()
}

#[test]
fn min_log_std_holds_the_policy_s_spread_at_its_floor() {
    let free = trained_log_std(None);
    assert!(
        free.iter().any(|&v| v < 0.0),
        "this run's log std should fall below 0 unfloored: {free:?}"
    );
    let floored = trained_log_std(Some(0.0));
    assert!(floored.iter().all(|&v| v >= 0.0), "{floored:?}");
    assert!(
        floored.contains(&0.0),
        "the floor was never reached: {floored:?}"
    );
}

#[test]
fn min_log_std_is_optional_in_config_toml_and_range_checked() {
    let plain = TrainConfig::default().to_toml();
    assert!(!plain.contains("min_log_std"), "absent when unset");
    let cfg = TrainConfig::from_toml("[ppo]\nmin_log_std = -1.5\n").unwrap();
    assert_eq!(cfg.ppo.min_log_std, Some(-1.5));
    assert_eq!(TrainConfig::from_toml(&cfg.to_toml()).unwrap().ppo, cfg.ppo);
    let err = TrainConfig::from_toml("[ppo]\nmin_log_std = 7.0\n").unwrap_err();
    assert_eq!(err.field, "ppo.min_log_std");
}
