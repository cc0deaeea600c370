//! The reactive floor: the learner's own observation through a hand-written rule, with
//! no learning, no map and no memory.
//!
//! The rule reads the ray fan of the observation (eq. 2: per ray `(void, obstacle,
//! target, d)`) and knows only the fan's geometry:
//!
//! 1. **Target in sight**: when a ray reads the target, turn towards the nearest such
//!    ray and fly at full speed, or slower when an obstacle ray within 20 degrees of it
//!    is closer than the target.
//! 2. **Otherwise, free-space heading**: score every ray by its free distance (void counts
//!    as the full ray length) minus a small cost for turning away from the heading, and
//!    turn towards the best one; the speed follows the free distance straight ahead
//!    (stop at 0.6 m, full speed from 3.6 m).
//!
//! It wanders like a ball off the walls until the target enters the fan; with no memory
//! it can circle, which is what the learned memory is meant to fix.

use reppo_ppo::Pilot;
use reppo_sim::spec::RAY_FEATURES;
use reppo_sim::{ObsMode, UavEnv};

/// The reactive rule (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct Reactive;

impl Pilot for Reactive {
    fn name(&self) -> String {
        "reactive".into()
    }

    fn obs_mode(&self) -> ObsMode {
        ObsMode::Relative
    }

    fn begin(&mut self, _envs: &[&UavEnv]) {}

    fn check_world(&self, sim: &reppo_sim::SimConfig) -> Result<(), String> {
        crate::planar_only("reactive", sim)?;
        crate::plain_actions("reactive", sim)?;
        if !sim.sensor.encoding.is_paper() {
            return Err(format!(
                "the pilot `reactive` reads the paper's ray encoding (eq. 2); this world's sensor.encoding is `{}`",
                sim.sensor.encoding.name()
            ));
        }
        Ok(())
    }

    fn act(&mut self, _active: &[usize], envs: &[&UavEnv], obs: &[f32], actions: &mut [f32]) {
        let Some(first) = envs.first() else { return };
        let offsets = first.sensor().offsets().to_vec();
        let n = offsets.len();
        // The whole row: a world with a map observation ([map]) has more after the state.
        let d = first.spec(self.obs_mode()).obs_dim();
        let length = first.sensor().length;
        let cfg = first.config();
        let max_turn = cfg.uav.max_turn_deg.to_radians().max(1e-6);
        for (row, o) in obs.chunks_exact(d).enumerate() {
            let rays: Vec<(f32, f32, f32)> = (0..n)
                .map(|k| {
                    let r = &o[RAY_FEATURES * k..RAY_FEATURES * (k + 1)];
                    // (kind: 0 void / 1 obstacle / 2 target, metres, offset)
                    let kind = if r[2] > 0.5 {
                        2.0
                    } else if r[1] > 0.5 {
                        1.0
                    } else {
                        0.0
                    };
                    let dist = if kind == 0.0 { length } else { r[3] * length };
                    (kind, dist, offsets[k])
                })
                .collect();
            let obstacle_within = |angle: f32, width: f32| {
                rays.iter()
                    .filter(|r| r.0 == 1.0 && (r.2 - angle).abs() <= width)
                    .map(|r| r.1)
                    .fold(f32::INFINITY, f32::min)
            };
            let target = rays
                .iter()
                .filter(|r| r.0 == 2.0)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let (turn, speed) = match target {
                Some(&(_, dist, angle)) => {
                    let blocked = obstacle_within(angle, 20f32.to_radians()) < dist;
                    (angle, if blocked { 0.5 } else { 1.0 })
                }
                None => {
                    let best = rays
                        .iter()
                        .map(|r| (r.1 - 2.0 * r.2.abs(), r.2))
                        .max_by(|a, b| a.0.total_cmp(&b.0))
                        .map_or(0.0, |b| b.1);
                    let ahead = rays
                        .iter()
                        .filter(|r| (r.2 - best).abs() <= 20f32.to_radians())
                        .map(|r| r.1)
                        .fold(length, f32::min);
                    (best, ((ahead - 0.6) / 3.0).clamp(0.0, 1.0))
                }
            };
            actions[row * 2] = 2.0 * speed - 1.0;
            actions[row * 2 + 1] = (turn / max_turn).clamp(-1.0, 1.0);
        }
    }
}
