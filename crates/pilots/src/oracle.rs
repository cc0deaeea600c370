//! The map-knowing oracle: the shortest path, flown under eq. 5's limits.
//!
//! At the start of an episode it plans the shortest path of a disc slightly larger than
//! the UAV (`uav.radius + margin`, so that flying the path's chords never grazes an
//! obstacle) from the start to the arrival disc, as a polyline whose arcs are split into
//! chords of at most 22.5 degrees. Each step it points at the next waypoint: if that needs
//! less than the largest turn (60 degrees), it turns exactly there and flies the rest of
//! the way or the largest step (2.8 m), whichever is shorter; otherwise it turns by the
//! largest turn on the spot (speed 0, a step without distance). It loses SPL only to the
//! margin, to the chords and to nothing else: turning on the spot costs steps, not path.
//! When no path exists even with no margin (the target is walled off), it hovers.

use reppo_ppo::Pilot;
use reppo_sim::geometry::wrap_angle;
use reppo_sim::planner::shortest_path;
use reppo_sim::{ObsMode, UavEnv, Vec2};

/// Margins tried in order when planning, metres (a narrow gap may only admit a smaller
/// one).
const MARGINS: [f32; 3] = [0.15, 0.05, 0.01];

/// The shortest-path oracle (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct AStarOracle {
    /// Per slot: the waypoints still to reach (reversed: the next is last), or `None`
    /// when the target cannot be reached.
    plans: Vec<Option<Vec<Vec2>>>,
}

impl AStarOracle {
    /// The waypoints of `env`'s episode from its start (the start excluded), planned with
    /// the first margin that admits a path.
    pub fn plan(env: &UavEnv) -> Option<Vec<Vec2>> {
        let cfg = env.config();
        let reach = cfg.uav.radius + cfg.target.radius + cfg.reward.d_min;
        MARGINS.iter().find_map(|m| {
            let p = shortest_path(
                env.layout(),
                env.start().pos,
                env.target(),
                // The grown disc must still end inside the arrival disc of the real one.
                (reach - m).max(0.05),
                cfg.uav.radius + m,
            )?;
            let mut w = p.waypoints;
            w.remove(0);
            // Finish at the target's centre, so the UAV enters the arrival disc rather
            // than stopping on its edge.
            w.push(env.target());
            w.reverse();
            Some(w)
        })
    }
}

impl Pilot for AStarOracle {
    fn check_world(&self, sim: &reppo_sim::SimConfig) -> Result<(), String> {
        crate::planar_only("astar-oracle", sim)
    }

    fn name(&self) -> String {
        "astar-oracle".into()
    }

    fn obs_mode(&self) -> ObsMode {
        ObsMode::Absolute
    }

    fn begin(&mut self, envs: &[&UavEnv]) {
        self.plans = envs.iter().map(|e| Self::plan(e)).collect();
    }

    fn act(&mut self, active: &[usize], envs: &[&UavEnv], _obs: &[f32], actions: &mut [f32]) {
        for (row, (&k, env)) in active.iter().zip(envs).enumerate() {
            let out = &mut actions[row * 2..row * 2 + 2];
            let Some(plan) = self.plans[k].as_mut() else {
                out.copy_from_slice(&[-1.0, 0.0]); // hover: nothing can reach the target
                continue;
            };
            let cfg = env.config();
            let pose = env.pose();
            // Drop waypoints already reached.
            while plan.len() > 1 && (plan[plan.len() - 1] - pose.pos).length() < 1e-3 {
                plan.pop();
            }
            let wp = plan[plan.len() - 1];
            let to = wp - pose.pos;
            let turn = wrap_angle(to.y.atan2(to.x) - pose.heading);
            let max_turn = cfg.uav.max_turn_deg.to_radians();
            let step = cfg.uav.max_speed * cfg.uav.dt;
            if turn.abs() > max_turn + 1e-6 {
                out.copy_from_slice(&[-1.0, turn.signum()]);
            } else {
                let d = to.length().min(step);
                let a1 = if max_turn > 0.0 { turn / max_turn } else { 0.0 };
                out.copy_from_slice(&[2.0 * d / step - 1.0, a1.clamp(-1.0, 1.0)]);
                if d >= to.length() && plan.len() > 1 {
                    plan.pop();
                }
            }
        }
    }
}
