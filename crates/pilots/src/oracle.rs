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
//!
//! At free altitude (`b3d`, `city3d`) it plans the ball's path with the 3D planner
//! ([`reppo_sim::planner3`], resolution complete on 0.5 m voxels) and flies it segment by
//! segment along the straight line: each step it turns toward the next waypoint (on the
//! spot when that needs more than the largest turn, neither moving nor climbing), then
//! covers the largest fraction of the segment that both the largest step and the largest
//! climb (`space.climb_speed * dt`) allow, so it never leaves the checked segment.

use reppo_ppo::Pilot;
use reppo_sim::geometry::wrap_angle;
use reppo_sim::geometry3::Vec3;
use reppo_sim::planner::shortest_path;
use reppo_sim::planner3::{shortest_path_3d, SpaceScene, DEFAULT_CELL};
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
    /// The same at free altitude.
    plans3: Vec<Option<Vec<Vec3>>>,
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

    /// The waypoints (3D) of a free-altitude episode from its start (the start
    /// excluded), planned with the first margin that admits a path.
    pub fn plan_3d(env: &UavEnv) -> Option<Vec<Vec3>> {
        let cfg = env.config();
        let reach = cfg.uav.radius + cfg.target.radius + cfg.reward.d_min;
        let (scene, start, goal) = SpaceScene::of_episode(env)?;
        MARGINS.iter().find_map(|m| {
            let p = shortest_path_3d(
                &scene,
                start,
                goal,
                (reach - m).max(0.05),
                cfg.uav.radius + m,
                DEFAULT_CELL,
            )?;
            let mut w = p.waypoints;
            w.remove(0);
            w.push(goal);
            w.reverse();
            Some(w)
        })
    }

    /// The action `[speed, turn, climb]` that flies `env` along the straight line to the
    /// next waypoint of `plan` (popping it when this step reaches it).
    fn act_3d(env: &UavEnv, plan: &mut Vec<Vec3>, out: &mut [f32]) {
        let cfg = env.config();
        let pose = env.pose();
        let (z, _) = env.altitude().expect("a space world");
        let here = Vec3::new(pose.pos.x, pose.pos.y, z);
        while plan.len() > 1 && (plan[plan.len() - 1] - here).length() < 1e-3 {
            plan.pop();
        }
        let to = plan[plan.len() - 1] - here;
        let horizontal = to.xy().length();
        let turn = if horizontal > 1e-4 {
            wrap_angle(to.y.atan2(to.x) - pose.heading)
        } else {
            0.0
        };
        let max_turn = cfg.uav.max_turn_deg.to_radians();
        if turn.abs() > max_turn + 1e-6 {
            out.copy_from_slice(&[-1.0, turn.signum(), 0.0]);
            return;
        }
        let step = cfg.uav.max_speed * cfg.uav.dt;
        let climb = cfg.space().climb_speed * cfg.uav.dt;
        // The largest fraction of the segment this step may cover.
        let mut f = 1.0f32;
        if horizontal > step {
            f = f.min(step / horizontal);
        }
        if to.z.abs() > climb {
            f = f.min(climb / to.z.abs());
        }
        let a1 = if max_turn > 0.0 { turn / max_turn } else { 0.0 };
        let a2 = if climb > 0.0 { f * to.z / climb } else { 0.0 };
        out.copy_from_slice(&[
            2.0 * f * horizontal / step - 1.0,
            a1.clamp(-1.0, 1.0),
            a2.clamp(-1.0, 1.0),
        ]);
        if f >= 1.0 && plan.len() > 1 {
            plan.pop();
        }
    }
}

impl Pilot for AStarOracle {
    fn check_world(&self, sim: &reppo_sim::SimConfig) -> Result<(), String> {
        crate::plain_actions("astar-oracle", sim)?;
        if sim.scenario.is_space() && sim.space().climb_held {
            return Err(format!(
                "the pilot `astar-oracle` plans climbs: {} has `space.climb_held`, which its 3D planner does not know",
                sim.scenario
            ));
        }
        Ok(())
    }

    fn name(&self) -> String {
        "astar-oracle".into()
    }

    fn obs_mode(&self) -> ObsMode {
        ObsMode::Absolute
    }

    fn begin(&mut self, envs: &[&UavEnv]) {
        let space = envs.first().is_some_and(|e| e.config().scenario.is_space());
        if space {
            self.plans3 = envs.iter().map(|e| Self::plan_3d(e)).collect();
            self.plans.clear();
        } else {
            self.plans = envs.iter().map(|e| Self::plan(e)).collect();
            self.plans3.clear();
        }
    }

    fn act(&mut self, active: &[usize], envs: &[&UavEnv], _obs: &[f32], actions: &mut [f32]) {
        if !self.plans3.is_empty() {
            for (row, (&k, env)) in active.iter().zip(envs).enumerate() {
                let out = &mut actions[row * 3..row * 3 + 3];
                match self.plans3[k].as_mut() {
                    Some(plan) => Self::act_3d(env, plan, out),
                    None => out.copy_from_slice(&[-1.0, 0.0, 0.0]), // hover: unreachable
                }
            }
            return;
        }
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
