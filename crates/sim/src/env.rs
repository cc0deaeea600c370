//! One UAV episode: reset from a seed, step under eq. 5, detect contact along the swept
//! segment, and score the step with eqs. 22-25.

use crate::config::{ScenarioKind, SimConfig};
use crate::explore::Guide;
pub use crate::flight::clip_action;
use crate::flight::{with_flight, Flight, HeldFlight, StateFrame};
use crate::geometry::{wrap_angle, Vec2};
use crate::layout::Layout;
use crate::map::{OccupancyMap, Scan};
pub use crate::pose::Pose;
use crate::rng::{derive_seed, uniform, SimRng};
use crate::sensor::{RayHit, RaySensor};
use crate::spec::EnvSpec;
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

/// One UAV world with its current episode.
#[derive(Clone, Debug)]
pub struct UavEnv {
    /// Everything but the flight.
    core: Core,
    /// What depends on the world's dimensions: the plane's or free altitude's sweep,
    /// sensing and state (`crate::flight`). Apart from the rest so the one stepping path
    /// is generic over it (monomorphised: the plane's step runs without dispatch).
    flight: HeldFlight,
}

/// The part of a [`UavEnv`] that does not depend on its world's dimensions.
#[derive(Clone, Debug)]
struct Core {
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
    max_turn: f32,
    /// The spawn a reset falls back to when 64 derived layouts place none: the first
    /// of the layouts `SimConfig::check_feasible` tries that places one, found when the
    /// env is made, so a reset cannot fail.
    fallback: FallbackSpawn,
    /// The episode's steady wind (`noise.wind`; zero when off).
    drift: Vec2,
    /// The readings the observation shows under sensor noise (`noise.distance_sd`,
    /// `noise.dropout`); unused when off.
    observed: Vec<RayHit>,
    /// `cfg.noise.senses()`, and whether actuation noise is on, kept as flags so the
    /// paper's step tests one bool each.
    noisy_sensor: bool,
    noisy_action: bool,
    /// The UAV's own map of this episode (`[map]`; `None` when off): built in
    /// [`Core::sense`] from the readings the observation shows, windowed into it.
    map: Option<Box<OccupancyMap>>,
    /// The guide of this episode (`[guide]`; `None` when off): its own map and the
    /// waypoint of its plan, updated in [`Core::sense`] from the same readings.
    guide: Option<Box<Guide>>,
}

/// See [`UavEnv`]'s `fallback`.
#[derive(Clone, Copy, Debug, Default)]
struct FallbackSpawn {
    layout_seed: u64,
    start: Vec2,
    target: Vec2,
}

/// Sub-stream indices for [`derive_seed`]: an episode seed drives its layout and spawn
/// through unrelated streams.
const LAYOUT_STREAM: u64 = 1;
/// Salt of the layout indices of `layouts = N`: layout `k` of the pool is drawn as the
/// episode of seed `derive_seed(LAYOUT_POOL, k)` would draw it.
const LAYOUT_POOL: u64 = 0x6c61_796f_7574;
const SPAWN_STREAM: u64 = 2;

impl UavEnv {
    /// A world for a validated `cfg`, reset to the episode of `episode_seed`.
    ///
    /// # Panics
    /// If `cfg`'s spawn rules cannot place a start and a target (the error of
    /// [`UavEnv::try_new`]), which never happens for a config that passed
    /// [`SimConfig::check_feasible`]: every front end checks a user's config so before
    /// making an env. Use [`UavEnv::try_new`] for a config that was not checked.
    pub fn new(cfg: &SimConfig, episode_seed: u64) -> Self {
        Self::try_new(cfg, episode_seed).unwrap_or_else(|e| {
            panic!("UavEnv::new takes a config that passed SimConfig::check_feasible: {e}")
        })
    }

    /// A world for a validated `cfg`, reset to the episode of `episode_seed`, or the
    /// error naming the field to change when its spawn rules place no start and target in
    /// the layouts [`SimConfig::check_feasible`] tries (cheaper than that check: it stops
    /// at the first layout that places one). Every later [`UavEnv::reset`] succeeds.
    pub fn try_new(cfg: &SimConfig, episode_seed: u64) -> Result<Self, crate::error::ConfigError> {
        let sensor = RaySensor::new(&cfg.sensor);
        let flight = HeldFlight::for_config(cfg, sensor.offsets());
        let mut core = Core {
            cfg: cfg.clone(),
            sensor,
            layout: Layout::default(),
            fixed_layout_built: false,
            target: Vec2::default(),
            start: Pose::default(),
            pose: Pose::default(),
            steps: 0,
            episode_seed,
            max_turn: cfg.uav.max_turn_deg.to_radians(),
            fallback: FallbackSpawn::default(),
            drift: Vec2::default(),
            observed: Vec::new(),
            noisy_sensor: cfg.noise.senses(),
            noisy_action: cfg.noise.action_sd > 0.0,
            map: None,
            guide: None,
        };
        core.fallback = core
            .find_fallback()
            .ok_or_else(|| cfg.scenario.world().infeasible(cfg))?;
        let mut env = Self { core, flight };
        env.reset(episode_seed);
        Ok(env)
    }

    /// Starts the episode of `episode_seed`: its layout (unless the config fixes a layout
    /// seed), start, target and heading are pure functions of it.
    pub fn reset(&mut self, episode_seed: u64) {
        with_flight!(&mut self.flight, f => self.core.reset(f, episode_seed))
    }

    /// Applies `action` (eq. 5: turn, then move at the new speed for `dt`; at free
    /// altitude also climb), detects collision and arrival along the whole swept
    /// displacement, senses, and scores the step. Calling it after the episode ended is
    /// allowed and keeps scoring the final pose; callers normally reset first.
    ///
    /// # Panics
    /// If `action` does not hold [`EnvSpec::action_dim`] numbers (a caller's bug: the
    /// vector env and the learner check widths against [`UavEnv::spec`] up front).
    pub fn step(&mut self, action: &[f32]) -> StepInfo {
        with_flight!(&mut self.flight, f => self.core.step(f, action))
    }

    /// Writes the observation (eq. 6, or DRPAR's relative state) into `out`, which holds
    /// exactly [`EnvSpec::obs_dim`] numbers:
    ///
    /// * `out[f*k..f*k+f]` for ray `k` (see [`RaySensor`] for the order; every fan's at
    ///   free altitude): the encoding's `f` numbers, by default eq. 2's `(void, obstacle,
    ///   target, d)` with `d` the distance over the ray length;
    /// * then the state: `(x / H, y / H, v / C, theta / pi)` with `H` half the world's
    ///   side and `C` the top speed; in [`ObsMode::Relative`] `x, y, theta` are replaced
    ///   by `x - x0`, `y - y0`, `wrap(theta - theta0)` of the episode's start. At free
    ///   altitude `(x/H, y/H, z/Z, v/C, theta/pi, v_z/C_z)` with `Z` the ceiling.
    ///
    /// # Panics
    /// If `out` is not [`EnvSpec::obs_dim`] long.
    pub fn observe(&self, mode: ObsMode, out: &mut [f32]) {
        with_flight!(&self.flight, f => self.core.observe(f, mode, out))
    }

    /// The observation and action contract of this world in `mode`.
    pub fn spec(&self, mode: ObsMode) -> EnvSpec {
        self.core.cfg.spec(mode)
    }

    /// Altitude and climb speed `(z, v_z)` in a space world.
    pub fn altitude(&self) -> Option<(f32, f32)> {
        with_flight!(&self.flight, f => f.altitude())
    }

    /// The start's altitude and the target's `(start_z, target_z)` in a space world.
    pub fn space_heights(&self) -> Option<(f32, f32)> {
        with_flight!(&self.flight, f => f.heights())
    }

    /// The solids of a space world's layout.
    pub fn solids(&self) -> &[crate::geometry3::Solid] {
        with_flight!(&self.flight, f => f.solids())
    }

    /// Puts a space world's UAV back at altitude `z` climbing at `vz` (checkpoint
    /// restore, after [`UavEnv::restore_progress`]).
    pub fn restore_altitude(&mut self, z: f32, vz: f32) {
        with_flight!(&mut self.flight, f => {
            f.set_altitude(z, vz);
            self.core.sense(f)
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.core.cfg
    }
    /// The current episode's layout.
    pub fn layout(&self) -> &Layout {
        &self.core.layout
    }
    /// The target's centre.
    pub fn target(&self) -> Vec2 {
        self.core.target
    }
    /// The episode's start pose.
    pub fn start(&self) -> Pose {
        self.core.start
    }
    /// Obstacles the latest sensing found within the sensor's reach and its fan's wedge
    /// (each of them is tested against every ray; arena walls and the target are tested
    /// separately).
    pub fn shapes_in_reach(&self) -> usize {
        with_flight!(&self.flight, f => f.near_count())
    }

    /// The current pose.
    pub fn pose(&self) -> Pose {
        self.core.pose
    }
    /// Steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.core.steps
    }
    /// The seed of the current episode.
    pub fn episode_seed(&self) -> u64 {
        self.core.episode_seed
    }
    /// The latest true ray readings (after reset or the last step; every fan's in a space
    /// world). Under sensor noise (`noise.distance_sd`, `noise.dropout`) the observation
    /// shows perturbed ones; these are what the rewards, traces and pictures use.
    pub fn hits(&self) -> &[RayHit] {
        with_flight!(&self.flight, f => f.hits())
    }
    /// The sensor.
    pub fn sensor(&self) -> &RaySensor {
        &self.core.sensor
    }
    /// The scenario.
    pub fn scenario(&self) -> ScenarioKind {
        self.core.cfg.scenario
    }

    /// Puts the running episode back at `pose` after `steps` steps (checkpoint restore);
    /// the start, target and layout are those of the episode's seed.
    pub fn restore_progress(&mut self, pose: Pose, steps: u32) {
        self.core.pose = pose;
        self.core.steps = steps;
        with_flight!(&mut self.flight, f => self.core.sense(f));
    }

    /// Places the UAV and target by hand (tests and figures). The layout is kept; the
    /// map (`[map]`) starts again.
    pub fn set_state(&mut self, start: Pose, target: Vec2) {
        self.core.start = start;
        self.core.pose = start;
        self.core.target = target;
        self.core.steps = 0;
        self.core.clear_map();
        with_flight!(&mut self.flight, f => self.core.sense(f));
    }

    /// The UAV's own map of this episode (`[map]`; `None` when the config has none).
    pub fn map(&self) -> Option<&OccupancyMap> {
        self.core.map.as_deref()
    }

    /// Puts the episode's map back in the state of `snap` (checkpoint restore, after
    /// [`UavEnv::restore_progress`]), or says why it cannot be this env's.
    pub fn restore_map(&mut self, snap: &crate::map::MapSnapshot) -> Result<(), String> {
        match &mut self.core.map {
            Some(m) => m.restore(snap),
            None => Err("a map, in a world without a map observation".into()),
        }
    }

    /// The guide of this episode (`[guide]`; `None` when the config has none).
    pub fn guide(&self) -> Option<&Guide> {
        self.core.guide.as_deref()
    }

    /// Puts the guide's map back in the state of `snap` and re-plans its waypoint
    /// (checkpoint restore, after [`UavEnv::restore_progress`]), or says why it cannot be
    /// this env's.
    pub fn restore_guide(&mut self, snap: &crate::map::MapSnapshot) -> Result<(), String> {
        let p = self.core.pose;
        let length = self.core.cfg.sensor.length;
        match &mut self.core.guide {
            Some(g) => g.restore(snap, p.pos, p.heading, length),
            None => Err("a guide's map, in a world without a guide observation".into()),
        }
    }
}

impl Core {
    /// The first of the layouts `SimConfig::check_feasible` tries (`layout_seed`, or
    /// seeds 0 to 7) that places a spawn, drawn as that check draws it.
    fn find_fallback(&mut self) -> Option<FallbackSpawn> {
        for seed in 0..8u64 {
            let layout_seed = self.cfg.layout_seed.unwrap_or(seed);
            let mut rng = SimRng::seed_from_u64(layout_seed ^ 0x5eed);
            if self.draw_layout(layout_seed) {
                if let Ok((start, target)) = self.layout.sample_spawn(&self.cfg, &mut rng) {
                    return Some(FallbackSpawn {
                        layout_seed,
                        start,
                        target,
                    });
                }
            }
        }
        None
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

    /// [`UavEnv::reset`] with the env's flight.
    fn reset<F: Flight>(&mut self, flight: &mut F, episode_seed: u64) {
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
                None => derive_seed(
                    self.cfg
                        .layouts
                        .map_or(episode_seed, |n| derive_seed(LAYOUT_POOL, episode_seed % n)),
                    LAYOUT_STREAM + 16 * attempt,
                ),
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
        let (start, target) = placed.unwrap_or_else(|| {
            // Past 64 derived layouts, the first of the ones `SimConfig::check_feasible`
            // tries that places a spawn (found when the env was made). Layouts are pure
            // functions of their seed, so redrawing it gives the layout it was found in.
            let fb = self.fallback;
            self.draw_layout(fb.layout_seed);
            used_seed = fb.layout_seed;
            (fb.start, fb.target)
        });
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
        self.drift = self.cfg.noise.wind_of(episode_seed);
        flight.begin(&self.cfg, &self.layout, used_seed, &mut spawn_rng);
        self.clear_map();
        self.sense(flight);
    }

    /// Starts a new, empty map (`[map]`) and guide (`[guide]`) over the episode's world.
    fn clear_map(&mut self) {
        let half = self.layout.half_size;
        if let Some(cfg) = self.cfg.guide {
            let radius = self.cfg.uav.radius;
            match &mut self.guide {
                Some(g) if g.fits(&cfg, half, radius) => g.clear(),
                g => *g = Some(Box::new(Guide::new(&cfg, half, radius))),
            }
        }
        let Some(cfg) = self.cfg.map else { return };
        match &mut self.map {
            Some(m) if m.half() == half && m.cell() == cfg.cell => m.clear(),
            m => *m = Some(Box::new(OccupancyMap::new(half, cfg.cell))),
        }
    }

    /// Reads the sensor at the current pose.
    #[inline]
    fn sense<F: Flight>(&mut self, flight: &mut F) {
        flight.sense(
            &self.layout,
            &self.sensor,
            self.pose.pos,
            self.pose.heading,
            self.target,
            self.cfg.target.radius,
        );
        if self.noisy_sensor {
            self.perturb_observed(flight.hits());
        }
        if self.map.is_some() || self.guide.is_some() {
            let hits = if self.noisy_sensor {
                &self.observed[..]
            } else {
                flight.hits()
            };
            let scan = Scan {
                pos: self.pose.pos,
                heading: self.pose.heading,
                offsets: self.sensor.offsets(),
                hits,
                length: self.cfg.sensor.length,
                cast_radius: self.cfg.sensor.cast_radius,
                target_radius: self.cfg.target.radius,
            };
            if let Some(map) = &mut self.map {
                map.integrate(&scan);
            }
            if let Some(guide) = &mut self.guide {
                guide.update(&scan);
            }
        }
    }

    /// The readings the observation shows under sensor noise.
    #[cold]
    #[inline(never)]
    fn perturb_observed(&mut self, truth: &[RayHit]) {
        self.cfg.noise.perturb_hits(
            self.episode_seed,
            self.steps,
            self.sensor.length,
            truth,
            &mut self.observed,
        );
    }

    /// [`UavEnv::step`]: the one stepping path of every flight.
    fn step<F: Flight>(&mut self, flight: &mut F, action: &[f32]) -> StepInfo {
        let width = flight.action_dim();
        assert_eq!(
            action.len(),
            width,
            "UavEnv::step takes {width} action numbers in this world"
        );
        // With `guide.follow`, the action is a residual on the guide's follower.
        let followed: [f32; crate::spec::PLANAR_ACTION_DIM];
        let action = match (&self.guide, self.cfg.guide) {
            (Some(g), Some(c)) if c.follow => {
                let base = g.follower_action(
                    self.max_turn,
                    self.cfg.uav.max_speed * self.cfg.uav.dt,
                    self.cfg.sensor.length,
                );
                followed = c.followed([action[0], action[1]], base);
                &followed[..]
            }
            _ => action,
        };
        // Actuation noise (off in the paper's world: the action is used as given).
        let mut noisy = [0.0f32; crate::spec::SPACE_ACTION_DIM];
        let action = if self.noisy_action {
            self.perturbed(action, &mut noisy[..width])
        } else {
            action
        };
        let a0 = clip_action(action[0]);
        let a1 = clip_action(action[1]);
        let eta = 0.5 * (a0 + 1.0);
        let heading = wrap_angle(self.pose.heading + a1 * self.max_turn);
        let speed = eta * self.cfg.uav.max_speed;
        let r = self.cfg.uav.radius;
        let reach = r + self.cfg.target.radius + self.cfg.reward.d_min;
        let progress = self.cfg.reward.set.progress;
        let before = progress.then(|| flight.target_distance(self.pose.pos, self.target));
        let sw = flight.sweep(
            &self.layout,
            self.pose.pos,
            heading,
            speed,
            &action[2..],
            self.drift,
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
        let (pos, moved) = flight.advance(t);
        self.pose.pos = pos;
        self.pose.heading = heading;
        self.pose.speed = speed;
        self.steps += 1;
        self.sense(flight);
        let dists = before.map(|b| (b, flight.target_distance(self.pose.pos, self.target)));
        self.score(flight.nearest_obstacle(), outcome, dists, moved)
    }

    /// `action` with this step's actuation noise, in `buf`.
    #[cold]
    #[inline(never)]
    fn perturbed<'a>(&self, action: &[f32], buf: &'a mut [f32]) -> &'a [f32] {
        buf.copy_from_slice(action);
        self.cfg
            .noise
            .perturb_action(self.episode_seed, self.steps, buf);
        buf
    }

    /// The rewards of a step (eqs. 22-25 and the progressive term) from the nearest
    /// obstacle reading (`Flight::nearest_obstacle`), its outcome, the distances to the
    /// target before and after it (needed by the progressive term only), and how far the
    /// UAV moved.
    fn score(
        &self,
        nearest: f32,
        outcome: Outcome,
        dists: Option<(f32, f32)>,
        moved: f32,
    ) -> StepInfo {
        let rw = &self.cfg.reward;
        let set = rw.set;
        let avoidance = if outcome == Outcome::Collision {
            -rw.lambda1 * rw.safe_distance
        } else {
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

    /// [`UavEnv::observe`]: the sensor's encoding of the flight's readings, then the
    /// flight's state.
    fn observe<F: Flight>(&self, flight: &F, mode: ObsMode, out: &mut [f32]) {
        let hits = if self.noisy_sensor {
            &self.observed[..]
        } else {
            flight.hits()
        };
        let rays = self.sensor.features() * hits.len();
        let state_end = rays + flight.state_dim();
        let guide_end = state_end + self.guide.as_ref().map_or(0, |g| g.features().len());
        let map_dim = self.cfg.map.map_or(0, |m| m.dim());
        assert_eq!(
            out.len(),
            guide_end + map_dim,
            "UavEnv::observe writes one whole observation"
        );
        self.sensor.encode(hits, &mut out[..rays]);
        let frame = StateFrame {
            pose: self.pose,
            start: self.start,
            mode,
            half: self
                .cfg
                .state
                .position_scale
                .unwrap_or(self.layout.half_size),
            max_speed: self.cfg.uav.max_speed,
        };
        flight.write_state(&frame, &mut out[rays..state_end]);
        if let Some(guide) = &self.guide {
            out[state_end..guide_end].copy_from_slice(guide.features());
        }
        if let (Some(map), Some(cfg)) = (&self.map, self.cfg.map) {
            let p = self.pose;
            map.window(
                p.pos,
                p.heading,
                cfg.window as usize,
                cfg.cell,
                &mut out[guide_end..],
            );
        }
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

    /// Issue 23: an env made from a config that was never checked and cannot place a
    /// spawn reports the field to change instead of panicking inside a reset.
    #[test]
    fn regression_an_unchecked_infeasible_config_is_an_error_not_a_panic() {
        let mut cfg = SimConfig::for_scenario(ScenarioKind::A);
        cfg.arena.size = 6.0;
        cfg.spawn.min_distance = 20.0;
        cfg.validate().unwrap();
        let err = UavEnv::try_new(&cfg, 1).unwrap_err();
        assert_eq!(err.field, cfg.check_feasible().unwrap_err().field);
        let ok = SimConfig::for_scenario(ScenarioKind::B);
        assert_eq!(
            UavEnv::try_new(&ok, 5).unwrap().pose(),
            UavEnv::new(&ok, 5).pose()
        );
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
