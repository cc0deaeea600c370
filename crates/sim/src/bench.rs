//! Throughput measurement of the vectorised environment under random actions (what
//! `reppo env bench` prints). A measurement, not a test: it never asserts on time.

use crate::config::SimConfig;
use crate::env::{ObsMode, Outcome, UavEnv};
use crate::geometry::{Shape, Vec2};
use crate::rng::{uniform, SimRng};
use crate::vec_env::VecEnv;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::time::{Duration, Instant};

/// Result of [`bench_env`].
#[derive(Clone, Debug, Serialize)]
pub struct EnvBench {
    /// Scenario name.
    pub scenario: String,
    /// Environments stepped together.
    pub envs: usize,
    /// Threads.
    pub threads: usize,
    /// Wall time measured, seconds.
    pub seconds: f64,
    /// Env steps taken (envs x vector steps).
    pub steps: u64,
    /// Env steps per second.
    pub steps_per_second: f64,
    /// Episodes finished (each costs a reset and, in B and City, a new layout).
    pub episodes: u64,
    /// Mean episode length under random actions.
    pub mean_episode_length: f64,
}

/// Steps `envs` environments of `cfg` on `threads` threads with uniform random actions
/// for about `seconds` (after a short warm-up) and reports env steps per second.
pub fn bench_env(
    cfg: &SimConfig,
    envs: usize,
    threads: usize,
    seconds: f64,
    seed: u64,
) -> Result<EnvBench, crate::VecEnvError> {
    let mut v = VecEnv::new(cfg, envs, seed, ObsMode::Relative, threads)?;
    let mut rng = SimRng::seed_from_u64(seed ^ 0xbe7c);
    let mut actions = vec![0.0f32; v.spec().action_dim * envs];
    let mut draw = |a: &mut [f32]| a.iter_mut().for_each(|x| *x = uniform(&mut rng, -1.0, 1.0));
    for _ in 0..200 {
        draw(&mut actions);
        v.step(&actions);
    }
    let budget = Duration::from_secs_f64(seconds.max(0.01));
    let t0 = Instant::now();
    let (mut vsteps, mut episodes, mut len_sum) = (0u64, 0u64, 0u64);
    while t0.elapsed() < budget {
        for _ in 0..64 {
            draw(&mut actions);
            v.step(&actions);
            for i in 0..envs {
                if v.done(i) {
                    episodes += 1;
                    len_sum += v.steps()[i].episode_steps as u64;
                }
            }
        }
        vsteps += 64;
    }
    let secs = t0.elapsed().as_secs_f64();
    let steps = vsteps * envs as u64;
    Ok(EnvBench {
        scenario: cfg.scenario.name().into(),
        envs,
        threads: v.threads(),
        seconds: secs,
        steps,
        steps_per_second: steps as f64 / secs,
        episodes,
        mean_episode_length: if episodes > 0 {
            len_sum as f64 / episodes as f64
        } else {
            0.0
        },
    })
}

/// Cost of the primitive queries, nanoseconds per call, for the cost-floor estimate.
#[derive(Clone, Debug, Serialize)]
pub struct CastCost {
    /// A disc cast that the bounding-circle test rejects.
    pub culled_ns: f64,
    /// A disc cast against a rotated box that reaches the exact test.
    pub box_cast_ns: f64,
    /// A disc cast against a circle that reaches the exact test.
    pub circle_cast_ns: f64,
}

/// How much ray-shape work a step of `cfg` asks for, measured on random-action episodes.
#[derive(Clone, Debug, Serialize)]
pub struct SensorLoad {
    /// Rays per step.
    pub rays: usize,
    /// Mean obstacles within the sensor's reach per step (each tested against every ray).
    pub shapes_in_reach: f64,
    /// Mean ray-obstacle tests per step (`rays * shapes_in_reach`), not counting the arena
    /// walls and the target, which every ray tests as well.
    pub ray_shape_tests: f64,
}

/// Measures [`SensorLoad`] over `steps` single-env random-action steps (with resets).
pub fn sensor_load(cfg: &SimConfig, steps: usize, seed: u64) -> SensorLoad {
    let mut seeds = SimRng::seed_from_u64(seed);
    let mut rng = SimRng::seed_from_u64(seed ^ 0x5e75);
    let mut env = UavEnv::new(cfg, seeds.random());
    let mut total = 0usize;
    let spec = cfg.spec(crate::ObsMode::Absolute);
    let mut a = vec![0.0f32; spec.action_dim];
    for _ in 0..steps {
        a.iter_mut().for_each(|x| *x = uniform(&mut rng, -1.0, 1.0));
        if env.step(&a).outcome != Outcome::Running {
            env.reset(seeds.random());
        }
        total += env.shapes_in_reach();
    }
    let shapes = total as f64 / steps.max(1) as f64;
    SensorLoad {
        rays: spec.rays,
        shapes_in_reach: shapes,
        ray_shape_tests: shapes * spec.rays as f64,
    }
}

/// Times the caster's primitive queries on fixed random rays.
pub fn bench_casts(iters: usize) -> CastCost {
    let b = Shape::Box {
        center: Vec2::new(5.0, 0.3),
        half: Vec2::new(1.0, 1.7),
        yaw: 0.4,
    }
    .prepare();
    let c = Shape::Circle {
        center: Vec2::new(5.0, 0.3),
        radius: 0.8,
    }
    .prepare();
    let mut rng = SimRng::seed_from_u64(1);
    let near: Vec<Vec2> = (0..256)
        .map(|_| Vec2::from_angle(uniform(&mut rng, -0.3, 0.3)))
        .collect();
    let far: Vec<Vec2> = (0..256)
        .map(|_| Vec2::from_angle(uniform(&mut rng, 1.5, 4.5)))
        .collect();
    let time = |shape: &crate::geometry::PreparedShape, dirs: &[Vec2]| {
        let t0 = Instant::now();
        let mut acc = 0.0f32;
        for i in 0..iters {
            if let Some(t) = shape.cast_disc(Vec2::new(0.0, 0.0), dirs[i & 255], 0.5, 13.0) {
                acc += t;
            }
        }
        std::hint::black_box(acc);
        t0.elapsed().as_secs_f64() * 1e9 / iters as f64
    };
    CastCost {
        culled_ns: time(&b, &far),
        box_cast_ns: time(&b, &near),
        circle_cast_ns: time(&c, &near),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ScenarioKind;

    #[test]
    fn sensor_load_counts_shapes_in_reach() {
        let cfg = SimConfig::for_scenario(ScenarioKind::B);
        let l = sensor_load(&cfg, 2_000, 3);
        // B has 4-8 pillars in a 40 m arena: some, not all, are in a 13 m sensor's reach.
        assert!(l.shapes_in_reach > 0.5 && l.shapes_in_reach < 8.0, "{l:?}");
        assert_eq!(l.rays, 15);
        assert!((l.ray_shape_tests - 15.0 * l.shapes_in_reach).abs() < 1e-9);
        assert_eq!(
            sensor_load(&cfg, 2_000, 3).shapes_in_reach,
            l.shapes_in_reach
        );
    }
}
