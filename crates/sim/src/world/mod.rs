//! Worlds as types: each world (Scenario A, Scenario B, the City, a scene, and the
//! free-altitude worlds) is one file implementing [`World`], registered by name.
//!
//! A config names its world by [`ScenarioKind`], a copyable handle on a registered
//! world that serialises as the world's name (`scenario = "b"`), so configs, traces and
//! run folders read exactly as before. Nothing outside a world's own file and this
//! registry asks *which* world a config has: code asks the world (its size, layout,
//! spawn rules, names, checks) through the trait.
//!
//! Adding a world:
//! 1. A file with a unit struct implementing [`World`] (its name, its layout drawn from
//!    the episode's layout RNG, its spawn rules if they differ from the square's).
//! 2. One line in [`builtin_worlds`] (or a call of [`register_world`] from outside the
//!    crate, as `crates/cli/tests/toy_world.rs` does).

mod arena;
mod blocks;
mod city;
mod city3d;
mod clutter;
mod forest;
mod maze;
mod pillars;
mod pillars3d;
mod scatter;
mod scene_world;
mod space_section;

use crate::config::SimConfig;
use crate::error::ConfigError;
use crate::geometry::Vec2;
use crate::layout::{Layout, LayoutError};
use crate::rng::SimRng;
use std::sync::{LazyLock, RwLock};

pub use arena::ScenarioA;
pub use blocks::Blocks;
pub use city::{City, CityConfig};
pub use city3d::City3d;
pub use clutter::Clutter;
pub use forest::Forest;
pub use maze::Maze;
pub use pillars::{PillarConfig, ScenarioB};
pub use pillars3d::B3d;
pub use scene_world::SceneWorld;
pub(crate) use space_section::validate_space;
pub use space_section::SpaceConfig;

/// A number a world reads from the config's open `[world]` table (a world registered
/// from another crate has no section of its own in `SimConfig`): its name, default and
/// range, checked by [`SimConfig::validate`] and read with [`SimConfig::world_param`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldParam {
    /// The key under `[world]`.
    pub name: &'static str,
    /// The value when the config does not set it.
    pub default: f32,
    /// Smallest value allowed.
    pub low: f32,
    /// Largest value allowed.
    pub high: f32,
    /// What it means, with its unit.
    pub doc: &'static str,
}

/// One kind of world: its names, the size of its square, how a layout is drawn and how
/// starts and targets are placed in it.
///
/// Every method is a pure function of the config (and, for drawing and spawning, of the
/// RNG it is given), so an episode stays a pure function of its seed.
pub trait World: Send + Sync + 'static {
    /// The lowercase name used in configs, on the command line and in run names (`b`).
    fn name(&self) -> &'static str;
    /// The name as the paper or a table writes it (`B`, `City`, `B3D`).
    fn label(&self) -> &'static str;
    /// The name in running text (`Scenario B`, `the City`).
    fn title(&self) -> &'static str;
    /// One line on what the world is (shown by `reppo env worlds`).
    fn summary(&self) -> &'static str;
    /// A number that never changes for this world: it salts the bootstrap of report
    /// tables (a registered world gets a hash of its name).
    fn stable_id(&self) -> u64 {
        crate::rng::derive_seed(0x77_6f72_6c64, fnv(self.name()))
    }
    /// Whether the UAV flies at free altitude here.
    fn free_altitude(&self) -> bool {
        false
    }
    /// The numbers this world reads from the config's `[world]` table (the procedural
    /// generators' and a registered world's; A, B, the City, scenes and the space worlds
    /// have sections of their own and declare none).
    fn params(&self) -> &'static [WorldParam] {
        &[]
    }
    /// The planar world whose footprints this world stands on (a free-altitude world
    /// raises the shapes of its footprint); `None` when it is planar itself.
    fn footprint(&self) -> Option<ScenarioKind> {
        None
    }
    /// Side of the square world, metres (the walls stand on its border).
    fn side(&self, cfg: &SimConfig) -> f32;
    /// This world's checks of its own sections, after the checks every config gets
    /// (cheap ones only: no layout is drawn).
    fn check(&self, _cfg: &SimConfig) -> Result<(), ConfigError> {
        Ok(())
    }
    /// Draws the obstacles of one episode into `layout` (its `shapes`, and for a scene
    /// its `polygons` and `arena`; `half_size` is set and the lists are empty).
    fn draw(
        &self,
        cfg: &SimConfig,
        layout: &mut Layout,
        rng: &mut SimRng,
    ) -> Result<(), LayoutError>;
    /// When every episode has the same layout (a scene without randomisation), so the
    /// drawn layout is kept instead of redrawn.
    fn layout_is_fixed(&self, _cfg: &SimConfig) -> bool {
        false
    }
    /// Places a start and a target in `layout`: by default uniformly in the square
    /// under `cfg.spawn`, the target within [`World::max_target_distance`] of the start.
    fn sample_spawn(
        &self,
        cfg: &SimConfig,
        layout: &Layout,
        rng: &mut SimRng,
    ) -> Result<(Vec2, Vec2), LayoutError> {
        layout.sample_square_spawn(cfg, self.max_target_distance(cfg), rng)
    }
    /// Farthest a target may be drawn from its start, metres.
    fn max_target_distance(&self, _cfg: &SimConfig) -> f32 {
        f32::INFINITY
    }
    /// The start heading the world fixes for this spawn, radians (else it is drawn).
    fn spawn_heading(&self, _cfg: &SimConfig, _start: Vec2, _target: Vec2) -> Option<f32> {
        None
    }
    /// Whether the world's own spawn rules must be checked beyond drawing a few layouts
    /// (a scene's regions and fixed pairs); runs in [`SimConfig::check_feasible`].
    fn check_spawn_rules(&self, _cfg: &SimConfig) -> Result<(), ConfigError> {
        Ok(())
    }
    /// A simpler world checked for feasibility first, so an infeasible config is blamed
    /// on the right field (Scenario B's empty arena A: too small an arena, not too many
    /// pillars).
    fn feasible_first(&self) -> Option<ScenarioKind> {
        None
    }
    /// The error naming the field to change when no start and target could be placed.
    fn infeasible(&self, cfg: &SimConfig) -> ConfigError {
        ConfigError::new(
            "spawn.min_distance",
            cfg.spawn.min_distance,
            format!(
                "no start and target this far apart with {} m clearance could be placed in {} (spawn.*)",
                cfg.spawn.clearance,
                self.title()
            ),
        )
    }
    /// The name of the world in file and run names (`scene-<name>` for a named scene).
    fn file_label(&self, _cfg: &SimConfig) -> String {
        self.name().to_string()
    }
    /// The height range of a box footprint raised into free altitude, metres.
    fn box_heights(&self, space: &SpaceConfig) -> (f32, f32) {
        (space.building_min_height, space.building_max_height)
    }
    /// The paper's training budget here, env steps (section 4.2: 200k in A, 300k in B;
    /// the paper gives none for other worlds, which get B's).
    fn paper_budget(&self) -> u64 {
        300_000
    }
}

/// A registered world: what a config's `scenario` names. Copy, compared and hashed by
/// name, (de)serialised as the name.
#[derive(Clone, Copy)]
pub struct ScenarioKind(&'static dyn World);

#[allow(non_upper_case_globals)]
impl ScenarioKind {
    /// A square arena bounded by four walls, nothing inside (paper's Scenario A).
    pub const A: ScenarioKind = ScenarioKind(&ScenarioA);
    /// Arena A plus random cuboid pillars (paper's Scenario B).
    pub const B: ScenarioKind = ScenarioKind(&ScenarioB);
    /// Streets between box buildings, with trees (paper's section 4.4).
    pub const City: ScenarioKind = ScenarioKind(&City);
    /// A user's world from a scene file (`[scene]`, `docs/SCENES.md`).
    pub const Scene: ScenarioKind = ScenarioKind(&SceneWorld);
    /// Scenario B in space: pillars of random heights under a ceiling, free altitude
    /// (`[space]`, the paper's first future work).
    pub const B3d: ScenarioKind = ScenarioKind(&B3d);
    /// Corridors of a random spanning tree of square cells (a procedural generator).
    pub const Maze: ScenarioKind = ScenarioKind(&Maze);
    /// Round trunks scattered at a density (a procedural generator).
    pub const Forest: ScenarioKind = ScenarioKind(&Forest);
    /// Turned boxes and round pillars of mixed sizes (a procedural generator).
    pub const Clutter: ScenarioKind = ScenarioKind(&Clutter);
    /// Building footprints in blocks between streets (a procedural generator).
    pub const Blocks: ScenarioKind = ScenarioKind(&Blocks);
    /// The City in space: buildings of random heights, trees as trunk and canopy.
    pub const City3d: ScenarioKind = ScenarioKind(&City3d);

    /// The handle of a world (for worlds registered with [`register_world`]).
    pub const fn of(world: &'static dyn World) -> Self {
        Self(world)
    }

    /// The world behind the handle.
    pub fn world(self) -> &'static dyn World {
        self.0
    }

    /// Parses a registered world's name (case-insensitive): `a`, `b`, `city`, `scene`,
    /// `b3d`, `city3d` or a world registered by [`register_world`].
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        let lower = s.to_ascii_lowercase();
        let worlds = registered_worlds();
        worlds
            .iter()
            .find(|w| w.name() == lower)
            .map(|w| Self(*w))
            .ok_or_else(|| {
                let names: Vec<&str> = worlds.iter().map(|w| w.name()).collect();
                ConfigError::new(
                    "scenario",
                    s,
                    format!("expected one of {}", names.join(", ")),
                )
            })
    }

    /// The lowercase name used in configs and on the command line.
    pub fn name(self) -> &'static str {
        self.0.name()
    }

    /// The name as the paper or a table writes it (`A`, `City`, `B3D`).
    pub fn label(self) -> &'static str {
        self.0.label()
    }

    /// The name in running text (`Scenario A`, `the City`).
    pub fn title(self) -> &'static str {
        self.0.title()
    }

    /// Whether the UAV flies at free altitude (`b3d`, `city3d`).
    pub fn is_space(self) -> bool {
        self.0.free_altitude()
    }

    /// The planar world whose footprints a space world stands on (`b3d` -> `b`,
    /// `city3d` -> `city`); itself otherwise.
    pub fn footprint(self) -> Self {
        self.0.footprint().unwrap_or(self)
    }
}

impl PartialEq for ScenarioKind {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}
impl Eq for ScenarioKind {}

impl std::hash::Hash for ScenarioKind {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        self.name().hash(h)
    }
}

impl std::fmt::Debug for ScenarioKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

impl std::fmt::Display for ScenarioKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for ScenarioKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for ScenarioKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        // Exact names only, as the enum this handle replaced accepted.
        match ScenarioKind::parse(&s) {
            Ok(k) if k.name() == s => Ok(k),
            Ok(_) | Err(_) => {
                let names: Vec<String> = registered_worlds()
                    .iter()
                    .map(|w| format!("`{}`", w.name()))
                    .collect();
                Err(serde::de::Error::custom(format!(
                    "unknown variant `{s}`, expected one of {}",
                    names.join(", ")
                )))
            }
        }
    }
}

/// The worlds this crate defines, in the order they are listed.
pub fn builtin_worlds() -> Vec<&'static dyn World> {
    vec![
        &ScenarioA,
        &ScenarioB,
        &City,
        &SceneWorld,
        &B3d,
        &City3d,
        &Maze,
        &Forest,
        &Clutter,
        &Blocks,
    ]
}

static REGISTRY: LazyLock<RwLock<Vec<&'static dyn World>>> =
    LazyLock::new(|| RwLock::new(builtin_worlds()));

/// Every registered world: the built-ins, then those added by [`register_world`].
pub fn registered_worlds() -> Vec<&'static dyn World> {
    REGISTRY.read().unwrap_or_else(|e| e.into_inner()).clone()
}

/// Why a world could not be registered.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RegisterWorldError {
    /// A world of this name is registered already.
    #[error("a world named `{0}` is registered already")]
    Taken(&'static str),
    /// The name is not lowercase letters, digits and `-`.
    #[error("a world's name must be lowercase letters, digits and `-`, not `{0}`")]
    BadName(&'static str),
}

/// Adds a world defined outside this crate; configs may then name it. Once per name.
pub fn register_world(world: &'static dyn World) -> Result<ScenarioKind, RegisterWorldError> {
    let name = world.name();
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-');
    if !ok {
        return Err(RegisterWorldError::BadName(name));
    }
    let mut reg = REGISTRY.write().unwrap_or_else(|e| e.into_inner());
    if reg.iter().any(|w| w.name() == name) {
        return Err(RegisterWorldError::Taken(name));
    }
    reg.push(world);
    Ok(ScenarioKind(world))
}

fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}
