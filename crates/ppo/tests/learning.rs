//! The fast learning test: a small easy task that PPO must learn in seconds to a success
//! rate far above a random policy's. A broken gradient, sign or GAE fails it.

use rand::{Rng, SeedableRng};
use reppo_ppo::eval::{eval_episode_seed, evaluate};
use reppo_ppo::{Learner, Method, TrainConfig};
use reppo_sim::{ScenarioKind, SimConfig, SimRng, UavEnv};

fn easy_task() -> SimConfig {
    let mut sim = SimConfig::for_scenario(ScenarioKind::A);
    sim.arena.size = 16.0;
    sim.episode.max_steps = 150;
    sim
}

fn random_success(sim: &SimConfig, episodes: usize) -> f64 {
    let mut rng = SimRng::seed_from_u64(1);
    let mut wins = 0;
    for k in 0..episodes {
        let mut env = UavEnv::new(sim, eval_episode_seed(7, k as u64));
        loop {
            let info = env.step(&[rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]);
            if info.terminated || info.truncated {
                wins += (info.outcome == reppo_sim::Outcome::Success) as usize;
                break;
            }
        }
    }
    wins as f64 / episodes as f64
}

#[test]
fn ppo_learns_an_easy_arena_in_seconds() {
    let sim = easy_task();
    let random = random_success(&sim, 200);
    for method in [Method::RE_PPO, Method::PPO] {
        let cfg = TrainConfig {
            method,
            total_steps: 24_576,
            seed: 5,
            eval_episodes: 0,
            sim: sim.clone(),
            ..TrainConfig::default()
        };
        let mut t = Learner::new(cfg).unwrap();
        while !t.finished() {
            t.update().unwrap();
        }
        let r = evaluate(
            t.model(),
            method.name(),
            method.obs_mode(),
            &sim,
            200,
            7,
            false,
        );
        eprintln!(
            "{method}: success {:.2} (random policy {:.2})",
            r.success_rate, random
        );
        assert!(
            r.success_rate > 0.5 && r.success_rate > random + 0.3,
            "{method}: learned {:.2}, random {:.2}",
            r.success_rate,
            random
        );
    }
}
