//! A fixed number of single-env steps with seeded random actions, for counting the
//! instructions of the env's step (time on a shared machine is too noisy to tell a few
//! percent apart; instruction counts are exact):
//!
//! ```text
//! cargo build --release -p reppo-sim --example step_loop
//! valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null \
//!     target/release/examples/step_loop b 200000
//! ```
//!
//! WORLD is a built-in world (`a`, `b`, `city`, `b3d`, `city3d`) or a scene file
//! (`bench/scaling/make_pillars.py` writes the scaling benchmark's); a run of 0 steps
//! counts the world's set-up alone, to subtract. It prints a checksum of the rewards and
//! observations (equal between two builds when their steps are bit-identical) and the
//! time per step.

use rand::SeedableRng;
use reppo_sim::{ObsMode, Outcome, ScenarioKind, SimConfig, SimRng, UavEnv};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let (Some(world), Some(steps)) = (args.get(1), args.get(2)) else {
        eprintln!(
            "usage: step_loop WORLD STEPS   (WORLD: a, b, city, b3d, city3d, or a scene file)"
        );
        return ExitCode::FAILURE;
    };
    let cfg = if world.ends_with(".toml") {
        match reppo_sim::Scene::load(std::path::Path::new(world)) {
            Ok(scene) => {
                let mut cfg = SimConfig::for_scenario(ScenarioKind::Scene);
                cfg.set_scene(scene);
                cfg
            }
            Err(e) => {
                eprintln!("step_loop: {e}");
                return ExitCode::FAILURE;
            }
        }
    } else {
        match ScenarioKind::parse(world) {
            Ok(k) => SimConfig::for_scenario(k),
            Err(e) => {
                eprintln!("step_loop: {e}");
                return ExitCode::FAILURE;
            }
        }
    };
    let Ok(steps) = steps.parse::<usize>() else {
        eprintln!("step_loop: STEPS must be a whole number, got `{steps}`");
        return ExitCode::FAILURE;
    };
    let spec = cfg.spec(ObsMode::Absolute);
    let mut env = UavEnv::new(&cfg, 1);
    let mut obs = vec![0.0f32; spec.obs_dim()];
    let mut action = vec![0.0f32; spec.action_dim];
    let mut rng = SimRng::seed_from_u64(7);
    let (mut seed, mut checksum) = (2u64, 0.0f64);
    let start = std::time::Instant::now();
    for _ in 0..steps {
        for a in action.iter_mut() {
            *a = reppo_sim::rng::uniform(&mut rng, -1.0, 1.0);
        }
        let info = env.step(&action);
        env.observe(ObsMode::Absolute, &mut obs);
        checksum += f64::from(info.reward) + f64::from(obs[obs.len() - 1]);
        if info.outcome != Outcome::Running {
            seed += 1;
            env.reset(seed);
        }
    }
    let ns = start.elapsed().as_nanos() as f64 / steps.max(1) as f64;
    println!("checksum {checksum:.6}  {ns:.1} ns/step");
    ExitCode::SUCCESS
}
