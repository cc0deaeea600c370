//! A pilot written outside the crates, as ARCHITECTURE.md's "a pilot" guide says: one
//! `impl Pilot`, and the evaluation, its statistics and the world check work for it as
//! for the built-in ones.

use reppo_ppo::{evaluate_pilot, Pilot};
use reppo_sim::{ObsMode, Outcome, ScenarioKind, SimConfig, UavEnv};

/// Full speed, straight ahead: it never turns, so in Scenario A it hits a wall or an
/// obstacle, or meets the target by chance.
struct StraightAhead;

impl Pilot for StraightAhead {
    fn name(&self) -> String {
        "straight-ahead".into()
    }
    fn obs_mode(&self) -> ObsMode {
        ObsMode::Absolute
    }
    fn begin(&mut self, _envs: &[&UavEnv]) {}
    fn act(&mut self, active: &[usize], _envs: &[&UavEnv], _obs: &[f32], actions: &mut [f32]) {
        for k in 0..active.len() {
            actions[2 * k] = 1.0;
            actions[2 * k + 1] = 0.0;
        }
    }
    fn check_world(&self, sim: &SimConfig) -> Result<(), String> {
        if sim.scenario.is_space() {
            return Err("straight-ahead has no climb action".into());
        }
        Ok(())
    }
}

#[test]
fn a_pilot_from_outside_the_crates_is_evaluated_like_the_built_in_ones() {
    let sim = SimConfig::for_scenario(ScenarioKind::A);
    let mut p = StraightAhead;
    p.check_world(&sim).unwrap();
    let r = evaluate_pilot(&mut p, &sim, 20, 1001, false);
    assert_eq!(r.episodes, 20);
    assert_eq!(r.method, "straight-ahead");
    let total = r.success_rate + r.collision_rate + r.timeout_rate;
    assert!((total - 1.0).abs() < 1e-9, "{total}");
    // Straight at full speed, it ends every episode long before the step limit.
    assert_eq!(r.timeout_rate, 0.0);
    assert!(r.collision_rate > 0.5, "{}", r.collision_rate);
    assert!(r.results.iter().all(|e| e.outcome != Outcome::Running));
    // Same seed, same episodes: the evaluation is a pure function of its inputs.
    assert_eq!(r, evaluate_pilot(&mut p, &sim, 20, 1001, false));
    assert!(p
        .check_world(&SimConfig::for_scenario(ScenarioKind::B3d))
        .is_err());
}
