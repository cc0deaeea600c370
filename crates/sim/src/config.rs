//! The simulator's configuration: every number of the world (`docs/ENVIRONMENT.md`) as a
//! field with its default.
//!
//! Parsed from TOML with unknown fields rejected; [`SimConfig::validate`] turns every
//! invalid value into a [`ConfigError`] that names the field and the value, so no user
//! input can make the simulator panic.

use serde::{Deserialize, Serialize};

use crate::error::{count, within};
pub use crate::error::{ConfigError, MAX_SHAPES};
pub use crate::sensor::SensorConfig;
pub use crate::world::{CityConfig, PillarConfig, ScenarioKind, SpaceConfig};

/// Which reward terms are summed: the paper's three step-wise rewards (eqs. 22-24, its
/// Tables 4-5 compare ASN, AS, AN and SN) and, beyond the paper, the progressive
/// navigation term `P` (potential-based shaping, see [`RewardConfig::lambda4`]).
///
/// Written as the letters of its terms in the order `A`, `S`, `N`, `P` (`"ASN"`,
/// `"ASNP"`, ...); parsing accepts any order and case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RewardSet {
    /// Avoidance (eq. 22).
    pub avoidance: bool,
    /// The per-step penalty (eq. 23).
    pub step: bool,
    /// Navigation (eq. 24).
    pub navigation: bool,
    /// Progressive navigation (potential-based shaping on the distance to the target).
    pub progress: bool,
}

impl RewardSet {
    /// Avoidance + step + navigation (the paper's default).
    pub const ASN: RewardSet = RewardSet::of(true, true, true, false);
    /// Avoidance + step.
    pub const AS: RewardSet = RewardSet::of(true, true, false, false);
    /// Avoidance + navigation.
    pub const AN: RewardSet = RewardSet::of(true, false, true, false);
    /// Step + navigation.
    pub const SN: RewardSet = RewardSet::of(false, true, true, false);
    /// ASN plus the progressive navigation term.
    pub const ASNP: RewardSet = RewardSet::of(true, true, true, true);

    const fn of(avoidance: bool, step: bool, navigation: bool, progress: bool) -> Self {
        Self {
            avoidance,
            step,
            navigation,
            progress,
        }
    }

    /// The letters of the terms, in the order they are written, with each term's name
    /// (what [`RewardSet::parse`] reads and help texts list).
    pub const LETTERS: [(char, &'static str); 4] = [
        ('A', "avoidance"),
        ('S', "step"),
        ('N', "navigation"),
        ('P', "progress"),
    ];

    /// Parses a set of the letters A, S, N, P (case-insensitive, each at most once, at
    /// least one).
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        let expected = || {
            let letters: Vec<String> = Self::LETTERS
                .iter()
                .map(|(c, term)| format!("{c} ({term})"))
                .collect();
            format!(
                "expected letters of {}, e.g. ASN or ASNP",
                letters.join(", ")
            )
        };
        let bad = |why: String| ConfigError::new("reward.set", s, why);
        let mut set = RewardSet::of(false, false, false, false);
        if s.is_empty() {
            return Err(bad(expected()));
        }
        for c in s.chars() {
            let slot = match c.to_ascii_uppercase() {
                'A' => &mut set.avoidance,
                'S' => &mut set.step,
                'N' => &mut set.navigation,
                'P' => &mut set.progress,
                _ => return Err(bad(expected())),
            };
            if *slot {
                return Err(bad("a letter is given twice".to_string()));
            }
            *slot = true;
        }
        Ok(set)
    }

    /// The letters, in the order A, S, N, P.
    pub fn name(self) -> String {
        [
            (self.avoidance, 'A'),
            (self.step, 'S'),
            (self.navigation, 'N'),
            (self.progress, 'P'),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, c)| *c)
        .collect()
    }
}

impl Default for RewardSet {
    fn default() -> Self {
        RewardSet::ASN
    }
}

impl std::fmt::Display for RewardSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl Serialize for RewardSet {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

impl<'de> Deserialize<'de> for RewardSet {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        RewardSet::parse(&s).map_err(|e| serde::de::Error::custom(e.reason))
    }
}

/// The walled square of Scenarios A and B.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArenaConfig {
    /// Side length of the square arena, metres (walls on its border).
    pub size: f32,
}

impl Default for ArenaConfig {
    fn default() -> Self {
        Self { size: 40.0 }
    }
}

/// The UAV's body and motion limits (eq. 5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UavConfig {
    /// Radius of the UAV's disc, metres.
    pub radius: f32,
    /// Top speed C, metres per second (eq. 5).
    pub max_speed: f32,
    /// Largest heading change per step, degrees (eq. 5: pi/3).
    pub max_turn_deg: f32,
    /// Length of one decision step, seconds.
    pub dt: f32,
}

impl Default for UavConfig {
    fn default() -> Self {
        Self {
            radius: 0.3,
            max_speed: 2.8,
            max_turn_deg: 60.0,
            dt: 1.0,
        }
    }
}

/// The target ball.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetConfig {
    /// Radius of the target, metres.
    pub radius: f32,
}

impl Default for TargetConfig {
    fn default() -> Self {
        Self { radius: 0.5 }
    }
}

/// Where starts and targets may be drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpawnConfig {
    /// Least distance from the start and from the target to any obstacle surface, metres.
    pub clearance: f32,
    /// Least start-target distance, metres.
    pub min_distance: f32,
    /// Rejection-sampling attempts before a layout is declared unable to place a spawn.
    pub max_attempts: u32,
}

impl Default for SpawnConfig {
    fn default() -> Self {
        Self {
            clearance: 1.5,
            min_distance: 5.0,
            max_attempts: 2000,
        }
    }
}

/// Reward parameters (eqs. 22-25, Table 3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// Which rewards are summed.
    pub set: RewardSet,
    /// Safe distance L, metres.
    pub safe_distance: f32,
    /// Collision penalty factor lambda1.
    pub lambda1: f32,
    /// Per-step penalty lambda2.
    pub lambda2: f32,
    /// Navigation reward lambda3.
    pub lambda3: f32,
    /// Arrival threshold d_min on the UAV-target surface gap, metres.
    pub d_min: f32,
    /// Factor of the progressive navigation term `P` (beyond the paper): the shaping
    /// `F = gamma * Phi(s') - Phi(s)` with `Phi(s) = -lambda4 * |target - uav|` (metres),
    /// and `Phi = 0` after success or collision, which keeps the optimal policy (Ng, Harada
    /// and Russell 1999). It uses the true target position during training only: the
    /// policy still sees rays and its own state.
    pub lambda4: f32,
    /// The discount `gamma` of the shaping; it must equal the learner's `ppo.gamma` for
    /// the optimal policy to be kept (the training config checks it).
    pub progress_gamma: f32,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            set: RewardSet::ASN,
            safe_distance: 1.0,
            lambda1: 1.0,
            lambda2: 0.001,
            lambda3: 1.0,
            d_min: 0.1,
            lambda4: 0.1,
            progress_gamma: 0.9,
        }
    }
}

/// Episode rules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodeConfig {
    /// Steps after which an episode is truncated (a timeout).
    pub max_steps: u32,
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        Self { max_steps: 1000 }
    }
}

/// How the UAV's state is scaled in the observation (beyond the paper).
///
/// The paper divides `x` and `y` by the world's half size `H` (eq. 6), so the same
/// number means 20 m in a 40 m world and 60 m in a 120 m one: a policy flown in worlds
/// of several sizes (a mixture, `crate::mixture`) needs one scale for all of them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StateConfig {
    /// Metres that `x` and `y` are divided by; unset (the default, not written), the
    /// world's half size `H` as in the paper.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_scale: Option<f32>,
}

impl StateConfig {
    /// Whether this is the paper's scaling (nothing set), so configs without it are
    /// written as before.
    pub fn is_default(&self) -> bool {
        self.position_scale.is_none()
    }
}

/// Everything the simulator needs, with the defaults of `docs/ENVIRONMENT.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// The world.
    pub scenario: ScenarioKind,
    /// When set, every episode uses the layout of this seed (spawns still vary).
    pub layout_seed: Option<u64>,
    /// When set, episodes draw their layout from only this many distinct layouts (layout
    /// `seed mod N`; Procgen's `num_levels`), so a policy can be trained on a fixed set of
    /// layouts and tested on fresh ones (the generalisation gap). Spawns still vary.
    /// Unset (the default, not written): a fresh layout every episode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub layouts: Option<u64>,
    /// Scenarios A and B.
    pub arena: ArenaConfig,
    /// Scenario B.
    pub pillars: PillarConfig,
    /// City.
    pub city: CityConfig,
    /// UAV body and motion.
    pub uav: UavConfig,
    /// Target ball.
    pub target: TargetConfig,
    /// Spawn rules.
    pub spawn: SpawnConfig,
    /// Ray sensor.
    pub sensor: SensorConfig,
    /// Rewards.
    pub reward: RewardConfig,
    /// Episode rules.
    pub episode: EpisodeConfig,
    /// Free altitude (`b3d`, `city3d`; absent in the planar worlds, whose configs are
    /// unchanged by it). [`SimConfig::space`] gives the defaults when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub space: Option<SpaceConfig>,
    /// The world of `scenario = "scene"`: `file = "..."` (read when the config is
    /// loaded) or the scene's content.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scene: Option<crate::scene::Scene>,
    /// Numbers of a world registered from another crate (`[world]`, key to value; the
    /// world declares them with [`crate::World::params`]). Empty, and not written, for
    /// the built-in worlds.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub world: std::collections::BTreeMap<String, f32>,
    /// Domain randomisation: sensor and actuation noise, wind (`crate::noise`; off, and
    /// not written, by default).
    #[serde(skip_serializing_if = "crate::noise::NoiseConfig::is_off")]
    pub noise: crate::noise::NoiseConfig,
    /// The scale of the observed state (`[state]`; the paper's, and not written, by
    /// default).
    #[serde(skip_serializing_if = "StateConfig::is_default")]
    pub state: StateConfig,
    /// The map observation (`[map]`, [`crate::map::MapObsConfig`]): a window of the
    /// UAV's own map after the state in every observation. Off, and not written, when
    /// absent (the paper's observation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<crate::map::MapObsConfig>,
    /// The guide observation (`[guide]`, [`crate::explore::GuideConfig`]): the waypoint
    /// of the frontier explorer's plan over the UAV's own map, after the state in every
    /// observation. Off, and not written, when absent (the paper's observation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub guide: Option<crate::explore::GuideConfig>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self::for_scenario(ScenarioKind::A)
    }
}

impl SimConfig {
    /// The free-altitude settings (`[space]`, or its defaults when the config has none).
    pub fn space(&self) -> &SpaceConfig {
        static DEFAULT: std::sync::OnceLock<SpaceConfig> = std::sync::OnceLock::new();
        self.space
            .as_ref()
            .unwrap_or_else(|| DEFAULT.get_or_init(SpaceConfig::default))
    }

    /// The free-altitude settings to edit (made from the defaults when absent).
    pub fn space_mut(&mut self) -> &mut SpaceConfig {
        self.space.get_or_insert_with(SpaceConfig::default)
    }

    /// The default configuration of a scenario.
    pub fn for_scenario(scenario: ScenarioKind) -> Self {
        Self {
            scenario,
            layout_seed: None,
            layouts: None,
            arena: ArenaConfig::default(),
            pillars: PillarConfig::default(),
            city: CityConfig::default(),
            uav: UavConfig::default(),
            target: TargetConfig::default(),
            spawn: SpawnConfig::default(),
            sensor: SensorConfig::default(),
            reward: RewardConfig::default(),
            episode: EpisodeConfig::default(),
            space: scenario.is_space().then(SpaceConfig::default),
            scene: None,
            world: Default::default(),
            noise: Default::default(),
            state: Default::default(),
            map: None,
            guide: None,
        }
    }

    /// The defaults with the world of `scene` (`scenario = "scene"`).
    pub fn for_scene(scene: crate::scene::Scene) -> Self {
        Self {
            scene: Some(scene),
            world: Default::default(),
            noise: Default::default(),
            ..Self::for_scenario(ScenarioKind::Scene)
        }
    }

    /// This config flying in `scene` (`scenario = "scene"`), its other settings kept.
    pub fn set_scene(&mut self, scene: crate::scene::Scene) {
        self.scenario = ScenarioKind::Scene;
        self.scene = Some(scene);
    }

    /// The world's name for file and run names: the scenario (`a`, `b`, `city`), or
    /// `scene-<name>` for a named scene (the name's characters other than letters,
    /// digits, `-` and `_` become `_`).
    pub fn world_label(&self) -> String {
        self.scenario.world().file_label(self)
    }

    /// Parses TOML, rejecting unknown fields, reads `scene.file` (relative to the
    /// working folder) and validates the result.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        Self::from_toml_in(text, None)
    }

    /// As [`SimConfig::from_toml`], reading a relative `scene.file` from folder `base`
    /// (the folder of the config file).
    pub fn from_toml_in(text: &str, base: Option<&std::path::Path>) -> Result<Self, ConfigError> {
        let mut cfg: SimConfig = toml::from_str(text)
            .map_err(|e| ConfigError::new("(toml)", "", e.to_string().trim().to_string()))?;
        cfg.resolve_scene_file(base)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Replaces `scene.file` by the file's content (see [`crate::scene::Scene::resolve_file`]).
    pub fn resolve_scene_file(
        &mut self,
        base: Option<&std::path::Path>,
    ) -> Result<(), ConfigError> {
        match &mut self.scene {
            Some(s) => s.resolve_file(base),
            None => Ok(()),
        }
    }

    /// The configuration as TOML (every field, so it can be edited).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("SimConfig always serialises")
    }

    /// Side length of the square world of this scenario, metres.
    pub fn world_size(&self) -> f32 {
        self.scenario.world().side(self)
    }

    /// Half the world's side, metres.
    pub fn half_size(&self) -> f32 {
        0.5 * self.world_size()
    }

    /// Metres that the observed `x` and `y` are divided by: `state.position_scale`, or
    /// the world's half size (eq. 6).
    pub fn position_scale(&self) -> f32 {
        self.state
            .position_scale
            .unwrap_or_else(|| self.half_size())
    }

    /// The bound on `|x / S|` and `|y / S|` in the absolute state (twice it relative to
    /// the start): 1 at the paper's scale, else `H / S` rounded up to a whole number.
    fn position_reach(&self) -> u32 {
        match self.state.position_scale {
            None => 1,
            Some(s) => ((self.half_size() / s).ceil() as u32).max(1),
        }
    }

    /// The observation and action contract of this world when observed in `mode`.
    pub fn spec(&self, mode: crate::spec::ObsMode) -> crate::spec::EnvSpec {
        if self.scenario.is_space() {
            return crate::spec::EnvSpec {
                rays: self.sensor.rays as usize * self.space().elevations_deg.len(),
                ray_features: self.sensor.encoding.width(),
                encoding: self.sensor.encoding,
                state_dim: crate::spec::SPACE_STATE_DIM,
                action_dim: crate::spec::SPACE_ACTION_DIM,
                obs_mode: mode,
                position_reach: self.position_reach(),
                map_window: 0,
                guide_dim: 0,
            };
        }
        crate::spec::EnvSpec {
            rays: self.sensor.rays as usize,
            ray_features: self.sensor.encoding.width(),
            encoding: self.sensor.encoding,
            state_dim: crate::spec::PLANAR_STATE_DIM,
            action_dim: crate::spec::PLANAR_ACTION_DIM,
            obs_mode: mode,
            position_reach: self.position_reach(),
            map_window: self.map.map_or(0, |m| m.window),
            guide_dim: if self.guide.is_some() {
                crate::explore::GUIDE_DIM as u32
            } else {
                0
            },
        }
    }

    /// The `[world]` number `name` of this config's world, or its declared default.
    ///
    /// # Panics
    /// If the world declares no parameter `name` ([`crate::World::params`]): a bug in the
    /// world's code, not the user's input, which [`SimConfig::validate`] checks.
    pub fn world_param(&self, name: &str) -> f32 {
        let world = self.scenario.world();
        let Some(p) = world.params().iter().find(|p| p.name == name) else {
            panic!(
                "the world `{}` declares no parameter `{name}`",
                world.name()
            );
        };
        self.world.get(name).copied().unwrap_or(p.default)
    }

    /// Every `[world]` key is a parameter of the world, within its range.
    fn validate_world_params(&self) -> Result<(), ConfigError> {
        let world = self.scenario.world();
        let params = world.params();
        for (key, &v) in &self.world {
            let field = format!("world.{key}");
            let Some(p) = params.iter().find(|p| p.name == key) else {
                let known: Vec<&str> = params.iter().map(|p| p.name).collect();
                let has = if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                };
                return Err(ConfigError::new(
                    &field,
                    v,
                    format!(
                        "the world `{}` has no such parameter (its parameters: {has})",
                        world.name()
                    ),
                ));
            };
            if !(p.low..=p.high).contains(&v) {
                return Err(ConfigError::new(
                    &field,
                    v,
                    format!("must be in [{}, {}] ({})", p.low, p.high, p.doc),
                ));
            }
        }
        Ok(())
    }

    /// Checks every value, naming the first invalid field: cheap checks only (no layout is
    /// generated), so unpickling, cloning into a vector env or checking every run of a
    /// grid costs next to nothing. Whether the world can actually place a start and a
    /// target is [`SimConfig::check_feasible`], done once where a run or an env is made.
    ///
    /// Every field has a physically meaningful range (documented in `docs/LIMITS.md`),
    /// and fields that constrain each other are checked together: the spawn clearance
    /// must keep the UAV's disc off obstacles, and a target must not be reachable
    /// without flying. Sizes are bounded so that no config can exhaust memory or time.
    pub fn validate(&self) -> Result<(), ConfigError> {
        within("arena.size", self.arena.size, 5.0, false, 1000.0)?;
        within("uav.radius", self.uav.radius, 0.01, false, 10.0)?;
        within("uav.max_speed", self.uav.max_speed, 0.0, true, 100.0)?;
        within("uav.max_turn_deg", self.uav.max_turn_deg, 0.0, false, 180.0)?;
        within("uav.dt", self.uav.dt, 0.01, false, 10.0)?;
        within("target.radius", self.target.radius, 0.01, false, 10.0)?;
        within("spawn.clearance", self.spawn.clearance, 0.0, false, 100.0)?;
        within(
            "spawn.min_distance",
            self.spawn.min_distance,
            0.0,
            false,
            10_000.0,
        )?;
        count("spawn.max_attempts", self.spawn.max_attempts, 1, 100_000)?;
        count("sensor.rays", self.sensor.rays, 1, 256)?;
        within(
            "sensor.half_fov_deg",
            self.sensor.half_fov_deg,
            0.0,
            false,
            180.0,
        )?;
        within("sensor.length", self.sensor.length, 0.0, true, 1000.0)?;
        within(
            "sensor.cast_radius",
            self.sensor.cast_radius,
            0.0,
            false,
            10.0,
        )?;
        within(
            "reward.safe_distance",
            self.reward.safe_distance,
            0.0,
            false,
            100.0,
        )?;
        within("reward.lambda1", self.reward.lambda1, 0.0, false, 1000.0)?;
        within("reward.lambda2", self.reward.lambda2, 0.0, false, 1000.0)?;
        within("reward.lambda3", self.reward.lambda3, 0.0, false, 1000.0)?;
        within("reward.d_min", self.reward.d_min, 0.0, false, 10.0)?;
        within("reward.lambda4", self.reward.lambda4, 0.0, false, 100.0)?;
        within(
            "reward.progress_gamma",
            self.reward.progress_gamma,
            0.0,
            false,
            1.0,
        )?;
        count("episode.max_steps", self.episode.max_steps, 1, 1_000_000)?;
        if self.spawn.clearance < self.uav.radius {
            return Err(ConfigError::new(
                "spawn.clearance",
                self.spawn.clearance,
                format!(
                    "must be >= uav.radius ({}): a start closer to an obstacle overlaps it",
                    self.uav.radius
                ),
            ));
        }
        let arrival = self.uav.radius + self.target.radius + self.reward.d_min;
        if self.spawn.min_distance <= arrival {
            return Err(ConfigError::new(
                "spawn.min_distance",
                self.spawn.min_distance,
                format!(
                    "must be > uav.radius + target.radius + reward.d_min ({arrival}): a target that close is reached without flying"
                ),
            ));
        }
        if let Some(n) = self.layouts {
            if !(1..=1_000_000_000).contains(&n) {
                return Err(ConfigError::new("layouts", n, "must be in 1..=1000000000"));
            }
            if self.layout_seed.is_some() {
                return Err(ConfigError::new(
                    "layouts",
                    n,
                    "layout_seed already fixes one layout; give one of the two",
                ));
            }
        }
        if let Some(scale) = self.state.position_scale {
            within("state.position_scale", scale, 0.0, true, 10_000.0)?;
        }
        self.validate_world_params()?;
        self.noise.validate()?;
        self.pillars.validate()?;
        self.city.validate()?;
        self.scenario.world().check(self)?;
        if let Some(scene) = &self.scene {
            scene.check()?;
        }
        if self.scenario.is_space() {
            crate::world::validate_space(self)?;
        }
        if let Some(map) = &self.map {
            map.validate()?;
            if self.scenario.is_space() {
                return Err(ConfigError::new(
                    "map.window",
                    map.window,
                    "the map observation is planar; a free-altitude world has none yet",
                ));
            }
        }
        if let Some(guide) = &self.guide {
            guide.validate()?;
            if self.scenario.is_space() {
                return Err(ConfigError::new(
                    "guide.cell",
                    guide.cell,
                    "the guide plans on a planar map; a free-altitude world has none yet",
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips_through_toml() {
        for s in [ScenarioKind::A, ScenarioKind::B, ScenarioKind::City] {
            let cfg = SimConfig::for_scenario(s);
            let back = SimConfig::from_toml(&cfg.to_toml()).unwrap();
            assert_eq!(cfg, back);
        }
    }

    #[test]
    fn unknown_field_is_rejected_with_its_name() {
        let err = SimConfig::from_toml("[sensor]\nrayz = 3\n").unwrap_err();
        assert!(err.to_string().contains("rayz"), "{err}");
    }

    #[test]
    fn invalid_values_name_the_field() {
        type Case = (&'static str, Box<dyn Fn(&mut SimConfig)>);
        let cases: Vec<Case> = vec![
            ("sensor.rays", Box::new(|c| c.sensor.rays = 0)),
            ("sensor.length", Box::new(|c| c.sensor.length = -1.0)),
            ("arena.size", Box::new(|c| c.arena.size = f32::NAN)),
            ("uav.radius", Box::new(|c| c.uav.radius = 0.0)),
            ("pillars.min_count", Box::new(|c| c.pillars.min_count = 9)),
            ("episode.max_steps", Box::new(|c| c.episode.max_steps = 0)),
            ("arena.size", Box::new(|c| c.arena.size = 3.0)),
            ("pillars.max_side", Box::new(|c| c.pillars.max_side = 60.0)),
        ];
        for (field, mutate) in cases {
            let mut cfg = SimConfig::for_scenario(ScenarioKind::B);
            mutate(&mut cfg);
            let err = cfg.validate().unwrap_err();
            assert_eq!(err.field, field, "{err}");
        }
    }

    /// Issue 9, items 6 and 9: values that exhausted memory, never moved the UAV or
    /// made every episode a success at step 1 were accepted.
    #[test]
    fn regression_resource_bombs_and_nonsense_are_rejected_naming_the_field() {
        type Case = (&'static str, Box<dyn Fn(&mut SimConfig)>);
        let cases: Vec<Case> = vec![
            ("city.size", Box::new(|c| c.city.size = 1e6)),
            (
                "city.tree_spacing",
                Box::new(|c| c.city.tree_spacing = 1e-30),
            ),
            (
                "city.size",
                Box::new(|c| {
                    c.city.size = 2000.0;
                    c.city.min_building = 1.0;
                    c.city.street_width = 1.0;
                }),
            ),
            ("reward.lambda1", Box::new(|c| c.reward.lambda1 = 3e38)),
            ("reward.lambda2", Box::new(|c| c.reward.lambda2 = 3e38)),
            (
                "reward.safe_distance",
                Box::new(|c| c.reward.safe_distance = 3e38),
            ),
            ("uav.radius", Box::new(|c| c.uav.radius = 30.0)),
            ("arena.size", Box::new(|c| c.arena.size = 3e38)),
            ("uav.dt", Box::new(|c| c.uav.dt = 1e-30)),
            ("uav.dt", Box::new(|c| c.uav.dt = f32::NAN)),
            ("spawn.clearance", Box::new(|c| c.uav.radius = 2.0)),
            (
                "spawn.min_distance",
                Box::new(|c| c.spawn.min_distance = 0.5),
            ),
            ("episode.max_steps", Box::new(|c| c.episode.max_steps = 0)),
            ("sensor.rays", Box::new(|c| c.sensor.rays = 100_000)),
        ];
        for (field, mutate) in cases {
            let mut cfg = SimConfig::for_scenario(ScenarioKind::City);
            mutate(&mut cfg);
            let err = cfg.validate().unwrap_err();
            assert_eq!(err.field, field, "{err}");
        }
    }

    /// Issue 23: `validate` is cheap checks only; whether the world can place a spawn is
    /// `check_feasible`, and an env of a config that passed it always starts.
    #[test]
    fn validate_is_cheap_and_feasibility_is_its_own_check() {
        let mut cfg = SimConfig::for_scenario(ScenarioKind::A);
        cfg.arena.size = 6.0;
        cfg.spawn.min_distance = 20.0;
        cfg.validate().unwrap();
        assert_eq!(cfg.check_feasible().unwrap_err().field, "arena.size");
        let ok = SimConfig::for_scenario(ScenarioKind::B);
        ok.check_feasible().unwrap();
        for seed in 0..50 {
            crate::UavEnv::new(&ok, seed);
        }
    }

    #[test]
    fn city_that_cannot_place_a_target_is_rejected() {
        let mut cfg = SimConfig::for_scenario(ScenarioKind::City);
        cfg.city.street_width = 2.0; // streets narrower than twice the clearance
        let err = cfg.check_feasible().unwrap_err();
        assert!(
            err.field.starts_with("city") || err.field.starts_with("spawn"),
            "{err}"
        );
    }

    #[test]
    fn reward_sets_parse_and_select() {
        assert_eq!(RewardSet::parse("as").unwrap(), RewardSet::AS);
        let parsed = |s: &str| RewardSet::parse(s).unwrap();
        assert!(!parsed("AS").navigation && parsed("AS").avoidance && parsed("AS").step);
        assert!(!parsed("SN").avoidance);
        assert!(!parsed("AN").step);
        assert!(RewardSet::parse("X").is_err());
        assert!(RewardSet::parse("AA").is_err());
        assert_eq!(RewardSet::parse("pnsa").unwrap(), RewardSet::ASNP);
        for s in ["ASN", "AS", "AN", "SN", "ASNP", "SNP", "P"] {
            assert_eq!(RewardSet::parse(s).unwrap().name(), s);
        }
    }
}
