//! One UAV episode: reset from a seed, step under eq. 5, detect contact along the swept
//! segment, and score the step with eqs. 22-25.

use crate::config::{ScenarioKind, SimConfig};
use crate::geometry::{cast_arena_walls, cast_circle, wrap_angle, PreparedShape, Vec2};
use crate::layout::Layout;
use crate::rng::{derive_seed, uniform, SimRng};
use crate::sensor::{HitKind, RayHit, RaySensor};
use crate::spec::{
    EnvSpec, PLANAR_ACTION_DIM, PLANAR_STATE_DIM, SPACE_ACTION_DIM, SPACE_STATE_DIM,
};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// How an episode stands after a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum Outcome {
    /// Still flying.
    #[default]
    Running = 0,
    /// Reached the target (terminal).
    Success = 1,
    /// Touched an obstacle (terminal).
    Collision = 2,
    /// Reached the step limit (a truncation, not a termination).
    Timeout = 3,
}

impl Outcome {
    /// Every outcome, in the order of their codes (`Outcome as u8`).
    pub const ALL: [Outcome; 4] = [
        Outcome::Running,
        Outcome::Success,
        Outcome::Collision,
        Outcome::Timeout,
    ];

    /// Lowercase name as written in CSV and JSON files.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Running => "running",
            Outcome::Success => "success",
            Outcome::Collision => "collision",
            Outcome::Timeout => "timeout",
        }
    }
    /// The outcome of a [`Outcome::name`].
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|o| o.name() == name)
    }
}

/// The three step-wise rewards of one step, each already multiplied by its lambda and
/// zero when the configured [`crate::RewardSet`] leaves it out, so they sum to the reward.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RewardComponents {
    /// Eq. 22: `lambda1 * min(min_i d_i - L, 0)`, or `-lambda1 * L` on collision.
    pub avoidance: f32,
    /// Eq. 23: `-lambda2`.
    pub step: f32,
    /// Eq. 24: `lambda3` on arrival.
    pub navigation: f32,
    /// Beyond the paper: the progressive term `gamma * Phi(s') - Phi(s)` (zero unless
    /// the reward set has `P`; see `RewardConfig::lambda4`).
    #[serde(default)]
    pub progress: f32,
}

impl RewardComponents {
    /// The terms in the order of [`crate::spec::REWARD_TERMS`].
    pub fn terms(&self) -> [f32; 4] {
        [self.avoidance, self.step, self.navigation, self.progress]
    }

    /// Eq. 25: the sum (with the progressive term when it is on).
    pub fn total(&self) -> f32 {
        let paper = self.avoidance + self.step + self.navigation;
        // Added only when present, so the paper's sums stay bit-identical.
        if self.progress != 0.0 {
            paper + self.progress
        } else {
            paper
        }
    }
}

/// The UAV's kinematic state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position, metres.
    pub pos: Vec2,
    /// Heading, radians in `[-pi, pi)`, counter-clockwise from +x.
    pub heading: f32,
    /// Speed set by the last action, metres per second (0 at reset).
    pub speed: f32,
}

/// What one step produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// Eq. 25's reward.
    pub reward: f32,
    /// Its components.
    pub components: RewardComponents,
    /// Success or collision: do not bootstrap.
    pub terminated: bool,
    /// Step limit reached without termination: bootstrap from the final observation.
    pub truncated: bool,
    /// How the episode stands.
    pub outcome: Outcome,
    /// Distance the UAV's centre moved in this step, metres.
    pub moved: f32,
}

pub use crate::spec::ObsMode;

/// Clips an action component to `[-1, 1]`; NaN counts as 0 (half speed / keep heading), so
/// a broken policy cannot put NaN into the world.
#[inline]
pub fn clip_action(a: f32) -> f32 {
    if a.is_nan() {
        0.0
    } else {
        a.clamp(-1.0, 1.0)
    }
}

/// One UAV world with its current episode.
#[derive(Clone, Debug)]
pub struct UavEnv {
    cfg: SimConfig,
    sensor: RaySensor,
    layout: Layout,
    /// The layout is the world's fixed one (a scene without randomisation), already
    /// built from `cfg`, which never changes: resets skip redrawing it, and comparing a
    /// scene of thousands of shapes with the one it was built from (issue 22: 41% of a
    /// step at 10,000 pillars).
    fixed_layout_built: bool,
    target: Vec2,
    start: Pose,
    pose: Pose,
    steps: u32,
    episode_seed: u64,
    hits: Vec<RayHit>,
    // Scratch reused every step so the hot path does not allocate.
    near: Vec<PreparedShape>,
    max_turn: f32,
    /// Free altitude (`b3d`, `city3d`): the solids, altitude, climb and 3D readings.
    space: Option<Box<crate::space::Space>>,
}

/// Sub-stream indices for [`derive_seed`]: an episode seed drives its layout and spawn
/// through unrelated streams.
const LAYOUT_STREAM: u64 = 1;
const SPAWN_STREAM: u64 = 2;

impl UavEnv {
    /// A world for a validated `cfg`, reset to the episode of `episode_seed`.
    ///
    /// # Panics
    /// If `cfg`'s spawn rules cannot place a start and a target in any layout, which never
    /// happens for a config that passed [`SimConfig::check_feasible`] (every front end
    /// checks a user's config so before making an env).
    pub fn new(cfg: &SimConfig, episode_seed: u64) -> Self {
        let n = cfg.sensor.rays as usize;
        let mut env = Self {
            cfg: cfg.clone(),
            sensor: RaySensor::new(&cfg.sensor),
            layout: Layout::default(),
            fixed_layout_built: false,
            target: Vec2::default(),
            start: Pose::default(),
            pose: Pose::default(),
            steps: 0,
            episode_seed,
            hits: vec![
                RayHit {
                    kind: HitKind::Void,
                    distance: 0.0
                };
                n
            ],
            near: Vec::new(),
            max_turn: cfg.uav.max_turn_deg.to_radians(),
            space: None,
        };
        if cfg.scenario.is_space() {
            env.space = Some(Box::new(crate::space::Space::new(
                cfg,
                env.sensor.offsets(),
            )));
        }
        env.reset(episode_seed);
        env
    }

    /// Draws the layout of `layout_seed` (kept when the world's layout is fixed and
    /// built); whether it could be drawn.
    fn draw_layout(&mut self, layout_seed: u64) -> bool {
        if self.fixed_layout_built {
            return true;
        }
        let ok = self.layout.regenerate(&self.cfg, layout_seed).is_ok();
        self.fixed_layout_built = ok && self.cfg.scenario.world().layout_is_fixed(&self.cfg);
        ok
    }

    /// Starts the episode of `episode_seed`: its layout (unless the config fixes a layout
    /// seed), start, target and heading are pure functions of it.
    pub fn reset(&mut self, episode_seed: u64) {
        self.episode_seed = episode_seed;
        let mut spawn_rng = SimRng::seed_from_u64(derive_seed(episode_seed, SPAWN_STREAM));
        // A layout whose spawn fails (validation makes this rare) is redrawn from a
        // derived seed, so the episode stays a pure function of its seed.
        let mut placed = None;
        let mut used_seed = 0;
        for attempt in 0..64u64 {
            let layout_seed = match self.cfg.layout_seed {
                Some(s) if attempt == 0 => s,
                Some(s) => derive_seed(s, attempt),
                None => derive_seed(episode_seed, LAYOUT_STREAM + 16 * attempt),
            };
            if !self.draw_layout(layout_seed) {
                continue;
            }
            if let Ok(p) = self.layout.sample_spawn(&self.cfg, &mut spawn_rng) {
                placed = Some(p);
                used_seed = layout_seed;
                break;
            }
        }
        if placed.is_none() {
            // Past 64 derived layouts, the ones `SimConfig::check_feasible` placed a spawn
            // in, drawn as it drew them: a config that passed it always starts here.
            for seed in 0..8u64 {
                let layout_seed = self.cfg.layout_seed.unwrap_or(seed);
                let mut rng = SimRng::seed_from_u64(layout_seed ^ 0x5eed);
                if self.draw_layout(layout_seed) {
                    if let Ok(p) = self.layout.sample_spawn(&self.cfg, &mut rng) {
                        placed = Some(p);
                        used_seed = layout_seed;
                        break;
                    }
                }
            }
        }
        let (start, target) = placed.expect(
            "a config that passed SimConfig::check_feasible always places a spawn; this one was not checked",
        );
        let mut heading = uniform(&mut spawn_rng, -PI, PI);
        // The world may fix the heading (a scene's fixed pair).
        if let Some(h) = self
            .cfg
            .scenario
            .world()
            .spawn_heading(&self.cfg, start, target)
        {
            heading = h;
        }
        self.target = target;
        self.start = Pose {
            pos: start,
            heading,
            speed: 0.0,
        };
        self.pose = self.start;
        self.steps = 0;
        if let Some(sp) = &mut self.space {
            sp.build(&self.cfg, &self.layout, used_seed, &mut spawn_rng);
        }
        self.sense();
    }

    fn sense(&mut self) {
        if let Some(sp) = &mut self.space {
            sp.sense(
                &self.layout,
                self.pose.pos,
                self.pose.heading,
                self.sensor.length,
                self.sensor.cast_radius,
                self.target,
                self.cfg.target.radius,
            );
            return;
        }
        let reach = self.sensor.length + self.sensor.cast_radius;
        self.layout.gather(self.pose.pos, reach, &mut self.near);
        self.sensor
            .retain_in_fan(self.pose.pos, self.pose.heading, &mut self.near);
        self.sensor.sense(
            self.pose.pos,
            self.pose.heading,
            self.layout.half_size,
            &self.near,
            self.target,
            self.cfg.target.radius,
            &mut self.hits,
        );
    }

    /// Applies `action` (eq. 5: turn, then move at the new speed for `dt`), detects
    /// collision and arrival along the whole swept segment, senses, and scores the step.
    /// Calling it after the episode ended is allowed and keeps scoring the final pose;
    /// callers normally reset first.
    ///
    /// # Panics
    /// If `action` does not hold [`PLANAR_ACTION_DIM`] numbers (a caller's bug: the
    /// vector env and the learner check widths against [`UavEnv::spec`] up front).
    pub fn step(&mut self, action: &[f32]) -> StepInfo {
        if self.space.is_some() {
            return self.step_space(action);
        }
        assert_eq!(
            action.len(),
            PLANAR_ACTION_DIM,
            "UavEnv::step takes {PLANAR_ACTION_DIM} action numbers"
        );
        let a0 = clip_action(action[0]);
        let a1 = clip_action(action[1]);
        let eta = 0.5 * (a0 + 1.0);
        let heading = wrap_angle(self.pose.heading + a1 * self.max_turn);
        let speed = eta * self.cfg.uav.max_speed;
        let dist = speed * self.cfg.uav.dt;
        let dir = Vec2::from_angle(heading);
        let r = self.cfg.uav.radius;
        let p0 = self.pose.pos;

        // Time of first contact along the segment: walls, then every nearby obstacle.
        self.layout.gather(p0, dist + r, &mut self.near);
        let mut t_col = cast_arena_walls(p0, dir, self.layout.half_size, r);
        for o in &self.near {
            if let Some(t) = o.cast_disc(p0, dir, r, t_col.min(dist)) {
                t_col = t_col.min(t);
            }
        }
        let reach = r + self.cfg.target.radius + self.cfg.reward.d_min;
        let t_arr = cast_circle(p0 - self.target, dir, reach, dist);

        let outcome = match t_arr {
            Some(ta) if ta <= t_col => {
                self.pose.pos = p0 + dir.scale(ta);
                Outcome::Success
            }
            _ if t_col <= dist => {
                self.pose.pos = p0 + dir.scale(t_col);
                Outcome::Collision
            }
            _ => {
                self.pose.pos = p0 + dir.scale(dist);
                Outcome::Running
            }
        };
        self.pose.heading = heading;
        self.pose.speed = speed;
        self.steps += 1;
        self.sense();

        let dists = self.cfg.reward.set.progress.then(|| {
            (
                (self.target - p0).length(),
                (self.target - self.pose.pos).length(),
            )
        });
        self.score(outcome, dists, (self.pose.pos - p0).length())
    }

    /// [`UavEnv::step`] at free altitude: eq. 5 and the climb, the ball swept along the
    /// whole displacement, the 3D readings, the same rewards.
    fn step_space(&mut self, action: &[f32]) -> StepInfo {
        assert_eq!(
            action.len(),
            SPACE_ACTION_DIM,
            "UavEnv::step takes {SPACE_ACTION_DIM} action numbers in a space world"
        );
        let a0 = clip_action(action[0]);
        let a1 = clip_action(action[1]);
        let a2 = clip_action(action[2]);
        let eta = 0.5 * (a0 + 1.0);
        let heading = wrap_angle(self.pose.heading + a1 * self.max_turn);
        let speed = eta * self.cfg.uav.max_speed;
        let r = self.cfg.uav.radius;
        let reach = r + self.cfg.target.radius + self.cfg.reward.d_min;
        let (p0, z0) = (self.pose.pos, self.space.as_ref().map_or(0.0, |s| s.z));
        let sp = self.space.as_mut().expect("a space world");
        let sw = sp.sweep(
            &self.layout,
            p0,
            heading,
            speed,
            a2,
            self.cfg.uav.dt,
            r,
            self.target,
            reach,
        );
        let (t, outcome) = match sw.t_arr {
            Some(ta) if ta <= sw.t_col => (ta, Outcome::Success),
            _ if sw.t_col <= sw.dist => (sw.t_col, Outcome::Collision),
            _ => (sw.dist, Outcome::Running),
        };
        let q = sw.p0 + sw.dir.scale(t);
        sp.z = q.z;
        self.pose.pos = Vec2::new(q.x, q.y);
        self.pose.heading = heading;
        self.pose.speed = speed;
        self.steps += 1;
        self.sense();
        let target = crate::geometry3::Vec3::new(
            self.target.x,
            self.target.y,
            self.space.as_ref().map_or(0.0, |s| s.target_z),
        );
        let dist3 = |p: Vec2, z: f32| (target - crate::geometry3::Vec3::new(p.x, p.y, z)).length();
        let dists = self
            .cfg
            .reward
            .set
            .progress
            .then(|| (dist3(p0, z0), dist3(self.pose.pos, q.z)));
        self.score(
            outcome,
            dists,
            (self.pose.pos - p0).length().hypot(q.z - z0),
        )
    }

    /// The rewards of a step (eqs. 22-25 and the progressive term) from its outcome, the
    /// distances to the target before and after it (needed by the progressive term
    /// only), and how far the UAV moved.
    fn score(&self, outcome: Outcome, dists: Option<(f32, f32)>, moved: f32) -> StepInfo {
        let rw = &self.cfg.reward;
        let set = rw.set;
        let avoidance = if outcome == Outcome::Collision {
            -rw.lambda1 * rw.safe_distance
        } else {
            let nearest = self
                .hits()
                .iter()
                .filter(|h| h.kind == HitKind::Obstacle)
                .fold(f32::INFINITY, |m, h| m.min(h.distance));
            if nearest.is_finite() {
                rw.lambda1 * (nearest - rw.safe_distance).min(0.0)
            } else {
                0.0
            }
        };
        let progress = match dists {
            // Potential-based shaping: Phi = -lambda4 * distance, 0 after the episode ends.
            Some((before, after)) => {
                let next = match outcome {
                    Outcome::Success | Outcome::Collision => 0.0,
                    _ => -rw.lambda4 * after,
                };
                rw.progress_gamma * next - (-rw.lambda4 * before)
            }
            None => 0.0,
        };
        let components = RewardComponents {
            avoidance: if set.avoidance { avoidance } else { 0.0 },
            step: if set.step { -rw.lambda2 } else { 0.0 },
            navigation: if set.navigation && outcome == Outcome::Success {
                rw.lambda3
            } else {
                0.0
            },
            progress,
        };
        let terminated = matches!(outcome, Outcome::Success | Outcome::Collision);
        let truncated = !terminated && self.steps >= self.cfg.episode.max_steps;
        StepInfo {
            reward: components.total(),
            components,
            terminated,
            truncated,
            outcome: if truncated { Outcome::Timeout } else { outcome },
            moved,
        }
    }

    /// The observation and action contract of this world in `mode`.
    pub fn spec(&self, mode: ObsMode) -> EnvSpec {
        self.cfg.spec(mode)
    }

    /// Writes the observation (eq. 6, or DRPAR's relative state) into `out`, which holds
    /// exactly [`EnvSpec::obs_dim`] numbers:
    ///
    /// * `out[4k..4k+4]` for ray `k` (see [`RaySensor`] for the order): eq. 2's
    ///   `(void, obstacle, target, d)` with `d` the distance over the ray length;
    /// * `out[4n..4n+4]`: `(x / H, y / H, v / C, theta / pi)` with `H` half the world's
    ///   side and `C` the top speed; in [`ObsMode::Relative`] `x, y, theta` are replaced
    ///   by `x - x0`, `y - y0`, `wrap(theta - theta0)` of the episode's start.
    ///
    /// # Panics
    /// If `out` is not [`EnvSpec::obs_dim`] long.
    pub fn observe(&self, mode: ObsMode, out: &mut [f32]) {
        if let Some(sp) = &self.space {
            return self.observe_space(sp, mode, out);
        }
        let n = self.hits.len();
        let f = self.sensor.features();
        assert_eq!(
            out.len(),
            f * n + PLANAR_STATE_DIM,
            "UavEnv::observe writes one whole observation"
        );
        self.sensor.encode(&self.hits, &mut out[..f * n]);
        let h = self.layout.half_size;
        let p = self.pose;
        let (x, y, th) = match mode {
            ObsMode::Absolute => (p.pos.x, p.pos.y, p.heading),
            ObsMode::Relative => (
                p.pos.x - self.start.pos.x,
                p.pos.y - self.start.pos.y,
                wrap_angle(p.heading - self.start.heading),
            ),
        };
        let o = &mut out[f * n..];
        o[0] = x / h;
        o[1] = y / h;
        o[2] = p.speed / self.cfg.uav.max_speed;
        o[3] = th / PI;
    }

    /// The space observation: the readings of every fan, then `(x/H, y/H, z/Z, v/C,
    /// theta/pi, v_z/C_z)` with `Z` the ceiling; relative to the start's `x, y, z, theta`
    /// in [`ObsMode::Relative`].
    fn observe_space(&self, sp: &crate::space::Space, mode: ObsMode, out: &mut [f32]) {
        let n = sp.hits.len();
        let f = self.sensor.features();
        assert_eq!(
            out.len(),
            f * n + SPACE_STATE_DIM,
            "UavEnv::observe writes one whole observation"
        );
        self.sensor.encode(&sp.hits, &mut out[..f * n]);
        let h = self.layout.half_size;
        let p = self.pose;
        let (x, y, z, th) = match mode {
            ObsMode::Absolute => (p.pos.x, p.pos.y, sp.z, p.heading),
            ObsMode::Relative => (
                p.pos.x - self.start.pos.x,
                p.pos.y - self.start.pos.y,
                sp.z - sp.start_z,
                wrap_angle(p.heading - self.start.heading),
            ),
        };
        let o = &mut out[f * n..];
        o[0] = x / h;
        o[1] = y / h;
        o[2] = z / sp.ceiling;
        o[3] = p.speed / self.cfg.uav.max_speed;
        o[4] = th / PI;
        o[5] = sp.climb_fraction();
    }

    /// Altitude and climb speed `(z, v_z)` in a space world.
    pub fn altitude(&self) -> Option<(f32, f32)> {
        self.space.as_ref().map(|s| (s.z, s.vz))
    }

    /// The target's altitude and the start's in a space world.
    pub fn space_heights(&self) -> Option<(f32, f32)> {
        self.space.as_ref().map(|s| (s.start_z, s.target_z))
    }

    /// The solids of a space world's layout.
    pub fn solids(&self) -> &[crate::geometry3::Solid] {
        self.space.as_ref().map_or(&[], |s| &s.solids)
    }

    /// Puts a space world's UAV back at altitude `z` climbing at `vz` (checkpoint
    /// restore, after [`UavEnv::restore_progress`]).
    pub fn restore_altitude(&mut self, z: f32, vz: f32) {
        if let Some(sp) = &mut self.space {
            sp.z = z;
            sp.vz = vz;
        }
        self.sense();
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }
    /// The current episode's layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }
    /// The target's centre.
    pub fn target(&self) -> Vec2 {
        self.target
    }
    /// The episode's start pose.
    pub fn start(&self) -> Pose {
        self.start
    }
    /// Obstacles the latest sensing found within the sensor's reach and its fan's wedge
    /// (each of them is tested against every ray; arena walls and the target are tested
    /// separately).
    pub fn shapes_in_reach(&self) -> usize {
        match &self.space {
            Some(sp) => sp.near_count(),
            None => self.near.len(),
        }
    }

    /// The current pose.
    pub fn pose(&self) -> Pose {
        self.pose
    }
    /// Steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }
    /// The seed of the current episode.
    pub fn episode_seed(&self) -> u64 {
        self.episode_seed
    }
    /// The latest ray readings (after reset or the last step; every fan's in a space
    /// world).
    pub fn hits(&self) -> &[RayHit] {
        match &self.space {
            Some(sp) => &sp.hits,
            None => &self.hits,
        }
    }
    /// The sensor.
    pub fn sensor(&self) -> &RaySensor {
        &self.sensor
    }
    /// The scenario.
    pub fn scenario(&self) -> ScenarioKind {
        self.cfg.scenario
    }

    /// Puts the running episode back at `pose` after `steps` steps (checkpoint restore);
    /// the start, target and layout are those of the episode's seed.
    pub fn restore_progress(&mut self, pose: Pose, steps: u32) {
        self.pose = pose;
        self.steps = steps;
        self.sense();
    }

    /// Places the UAV and target by hand (tests and figures). The layout is kept.
    pub fn set_state(&mut self, start: Pose, target: Vec2) {
        self.start = start;
        self.pose = start;
        self.target = target;
        self.steps = 0;
        self.sense();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RewardSet;

    fn env_a() -> UavEnv {
        UavEnv::new(&SimConfig::for_scenario(ScenarioKind::A), 1)
    }

    #[test]
    fn eq5_turns_then_moves() {
        let mut env = env_a();
        env.set_state(
            Pose {
                pos: Vec2::new(0.0, 0.0),
                heading: 0.0,
                speed: 0.0,
            },
            Vec2::new(15.0, 15.0),
        );
        // Full speed, full left turn (+60 degrees): moves 2.8 m along 60 degrees.
        env.step(&[1.0, 1.0]);
        let p = env.pose();
        assert!((p.heading - PI / 3.0).abs() < 1e-6);
        assert!((p.speed - 2.8).abs() < 1e-6);
        assert!((p.pos.x - 1.4).abs() < 1e-5 && (p.pos.y - 2.8 * (PI / 3.0).sin()).abs() < 1e-5);
        // Hover: a0 = -1 gives speed 0; out-of-range actions are clipped.
        env.step(&[-5.0, 0.0]);
        assert_eq!(env.pose().speed, 0.0);
        assert!((env.pose().pos.x - 1.4).abs() < 1e-5);
    }

    #[test]
    fn reward_components_match_hand_values() {
        let mut env = env_a();
        // 0.8 m from the east wall's inner surface once moved: the centre ray's sphere
        // (r 0.5) touches the wall after 0.8 - 0.5 = 0.3 m... place at x = 19.2 heading +x.
        env.set_state(
            Pose {
                pos: Vec2::new(16.4, 0.0),
                heading: 0.0,
                speed: 0.0,
            },
            Vec2::new(-15.0, -15.0),
        );
        let info = env.step(&[1.0, 0.0]); // moves 2.8 m to x = 19.2
        assert_eq!(info.outcome, Outcome::Running);
        let d = 20.0 - 0.5 - 19.2; // 0.3 m
        assert!(
            (info.components.avoidance - (d - 1.0)).abs() < 1e-5,
            "{:?}",
            info.components
        );
        assert!((info.components.step + 0.001).abs() < 1e-9);
        assert_eq!(info.components.navigation, 0.0);
        assert!((info.reward - (d - 1.0 - 0.001)).abs() < 1e-5);
        // Next full-speed step hits the wall: collision, -lambda1 * L.
        let info = env.step(&[1.0, 0.0]);
        assert_eq!(info.outcome, Outcome::Collision);
        assert!(info.terminated && !info.truncated);
        assert_eq!(info.components.avoidance, -1.0);
        assert!(
            (env.pose().pos.x - 19.7).abs() < 1e-4,
            "stops on contact: {:?}",
            env.pose()
        );
    }

    #[test]
    fn arrival_pays_lambda3_and_terminates() {
        let mut env = env_a();
        env.set_state(
            Pose {
                pos: Vec2::new(0.0, 0.0),
                heading: 0.0,
                speed: 0.0,
            },
            Vec2::new(3.5, 0.0),
        );
        // Reach = 0.3 + 0.5 + 0.1 = 0.9; passes through the target disc within 2.8 m.
        let info = env.step(&[1.0, 0.0]);
        assert_eq!(info.outcome, Outcome::Success);
        assert!(info.terminated);
        assert_eq!(info.components.navigation, 1.0);
        assert!((env.pose().pos.x - 2.6).abs() < 1e-5);
    }

    /// One spelling of the observation modes and outcomes (issue 24): the names the files
    /// use are the ones serde writes, and they parse back.
    #[test]
    fn obs_mode_and_outcome_names_are_the_serialised_ones_and_parse_back() {
        for m in ObsMode::ALL {
            assert_eq!(
                serde_json::to_string(&m).unwrap(),
                format!("\"{}\"", m.name())
            );
            assert_eq!(ObsMode::parse(m.name()), Some(m));
        }
        for (code, o) in Outcome::ALL.into_iter().enumerate() {
            assert_eq!(o as usize, code);
            assert_eq!(Outcome::parse(o.name()), Some(o));
        }
        assert_eq!(ObsMode::parse("Relative"), None);
    }

    #[test]
    fn reward_sets_drop_components() {
        for (set, a, s, n) in [
            (RewardSet::ASN, true, true, true),
            (RewardSet::AS, true, true, false),
            (RewardSet::AN, true, false, true),
            (RewardSet::SN, false, true, true),
        ] {
            let mut cfg = SimConfig::for_scenario(ScenarioKind::A);
            cfg.reward.set = set;
            let mut env = UavEnv::new(&cfg, 3);
            // Along the north wall: the left rays see it within L.
            env.set_state(
                Pose {
                    pos: Vec2::new(0.0, 19.0),
                    heading: 0.0,
                    speed: 0.0,
                },
                Vec2::new(-15.0, 0.0),
            );
            let info = env.step(&[0.0, 0.0]);
            assert_eq!(info.outcome, Outcome::Running);
            assert_eq!(info.components.avoidance < 0.0, a, "{set:?}");
            assert_eq!(info.components.step == -0.001, s, "{set:?}");
            assert_eq!(info.components.navigation, 0.0);
            env.set_state(
                Pose {
                    pos: Vec2::new(0.0, 0.0),
                    heading: 0.0,
                    speed: 0.0,
                },
                Vec2::new(2.0, 0.0),
            );
            let info = env.step(&[1.0, 0.0]);
            assert_eq!(info.outcome, Outcome::Success);
            assert_eq!(info.components.navigation == 1.0, n, "{set:?}");
            assert!((info.reward - info.components.total()).abs() < 1e-9);
        }
    }

    #[test]
    fn the_progressive_term_is_potential_based_shaping() {
        let mut cfg = SimConfig::for_scenario(ScenarioKind::A);
        cfg.reward.set = RewardSet::ASNP;
        let mut env = UavEnv::new(&cfg, 3);
        env.set_state(
            Pose {
                pos: Vec2::new(0.0, 0.0),
                heading: 0.0,
                speed: 0.0,
            },
            Vec2::new(10.0, 0.0),
        );
        // 2.8 m straight at the target: F = 0.9 * (-0.1 * 7.2) + 0.1 * 10.
        let info = env.step(&[1.0, 0.0]);
        let want = 0.9 * (-0.1 * 7.2) + 0.1 * 10.0;
        assert!(
            (info.components.progress - want).abs() < 1e-5,
            "{:?}",
            info.components
        );
        let paper = info.components.avoidance + info.components.step + info.components.navigation;
        assert!((info.reward - paper - want).abs() < 1e-5);
        // Arrival: Phi(s') = 0, so F = 0.1 * distance before the step.
        let before = (env.target() - env.pose().pos).length();
        let mut last = env.step(&[1.0, 0.0]);
        while last.outcome == Outcome::Running {
            last = env.step(&[1.0, 0.0]);
        }
        assert_eq!(last.outcome, Outcome::Success);
        assert!(last.components.progress > 0.0 && last.components.progress <= 0.1 * before + 1e-5);
        // Without P the term is exactly zero and the reward the paper's sum.
        cfg.reward.set = RewardSet::ASN;
        let mut env = UavEnv::new(&cfg, 3);
        let info = env.step(&[1.0, 0.0]);
        assert_eq!(info.components.progress, 0.0);
    }

    #[test]
    fn truncates_at_exactly_max_steps() {
        let mut env = env_a();
        for i in 1..=1000 {
            let info = env.step(&[-1.0, 0.0]); // hover forever
            assert_eq!(info.truncated, i == 1000, "step {i}");
            assert!(!info.terminated);
            if i == 1000 {
                assert_eq!(info.outcome, Outcome::Timeout);
            }
        }
    }

    #[test]
    fn drpar_state_is_relative_to_start() {
        let mut env = env_a();
        env.set_state(
            Pose {
                pos: Vec2::new(4.0, -2.0),
                heading: 3.0,
                speed: 0.0,
            },
            Vec2::new(-15.0, -15.0),
        );
        let mut rel = vec![0.0; 64];
        let mut abs = vec![0.0; 64];
        env.observe(ObsMode::Relative, &mut rel);
        assert_eq!(&rel[60..], &[0.0, 0.0, 0.0, 0.0]);
        env.step(&[0.0, 0.5]); // turn +30 deg (wraps past pi), 1.4 m
        env.observe(ObsMode::Relative, &mut rel);
        env.observe(ObsMode::Absolute, &mut abs);
        let p = env.pose();
        assert!((rel[60] - (p.pos.x - 4.0) / 20.0).abs() < 1e-6);
        assert!((rel[61] - (p.pos.y + 2.0) / 20.0).abs() < 1e-6);
        assert!((rel[62] - 0.5).abs() < 1e-6);
        assert!((rel[63] - (PI / 6.0) / PI).abs() < 1e-5);
        assert!((abs[63] - wrap_angle(3.0 + PI / 6.0) / PI).abs() < 1e-6);
        assert_eq!(&rel[..60], &abs[..60]);
    }

    #[test]
    fn regression_nan_action_is_treated_as_zero() {
        let mut env = env_a();
        let p0 = env.pose();
        env.step(&[f32::NAN, f32::NAN]);
        let p = env.pose();
        assert!(p.pos.x.is_finite() && p.heading.is_finite());
        assert!((p.speed - 1.4).abs() < 1e-6 && (p.heading - p0.heading).abs() < 1e-6);
    }
}
