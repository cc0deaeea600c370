//! Whether a valid config's world can actually start its episodes
//! ([`SimConfig::check_feasible`]): a few layouts are generated and spawns drawn for
//! real, and a scene's spawn regions and fixed pairs are checked on its file layout, the
//! pairs by the exact planner.
//!
//! Its own module, apart from `config.rs` (the cheap checks of
//! [`SimConfig::validate`]), because it needs the layouts, the worlds and the planner,
//! which themselves read the config.

use crate::config::SimConfig;
use crate::error::ConfigError;
use crate::geometry::Vec2;
use crate::layout::{Layout, LayoutError};
use crate::rng::SimRng;
use rand::SeedableRng;

impl SimConfig {
    /// [`SimConfig::validate`], then whether the world can place a start and a target
    /// under its spawn rules: a few layouts are generated for real, and a scene's fixed
    /// pairs are checked by the exact planner. Far more expensive than `validate`, so it
    /// is done once where a run or an env is made from a user's config (the CLI's config
    /// loading, `reppo train`, Python's env constructors), not on every check. An env of
    /// a config that passed it can always start its episodes.
    pub fn check_feasible(&self) -> Result<(), ConfigError> {
        self.validate()?;
        self.scenario.world().check_spawn_rules(self)?;
        check_spawnable(self)
    }
}

/// Tries to draw layouts and spawns for a few seeds; used by config validation so a
/// configuration that cannot place a start or a target is rejected up front.
fn check_spawnable(cfg: &SimConfig) -> Result<(), ConfigError> {
    let blame = |cfg: &SimConfig| cfg.scenario.world().infeasible(cfg);
    if let Some(first) = cfg.scenario.world().feasible_first() {
        let mut simpler = cfg.clone();
        simpler.scenario = first;
        check_spawnable(&simpler)?;
    }
    let seeds: Vec<u64> = match cfg.layout_seed {
        Some(s) => vec![s],
        None => (0..8).collect(),
    };
    for seed in seeds {
        let layout = match Layout::generate(cfg, seed) {
            Ok(l) => l,
            Err(LayoutError::PillarTooLarge(b)) => {
                return Err(ConfigError::new(
                    "pillars.max_side",
                    cfg.pillars.max_side,
                    format!("a pillar of bounding radius {b:.2} m does not fit in the arena"),
                ))
            }
            Err(_) => return Err(blame(cfg)),
        };
        let mut rng = SimRng::seed_from_u64(seed ^ 0x5eed);
        if layout.sample_spawn(cfg, &mut rng).is_err() {
            return Err(blame(cfg));
        }
    }
    Ok(())
}

/// The scene's name for messages: its `name`, else the file it was read from.
pub(crate) fn scene_name(cfg: &SimConfig) -> String {
    match &cfg.scene {
        Some(s) if !s.name.is_empty() => s.name.clone(),
        Some(s) => s.source.clone().unwrap_or_else(|| "(inline)".into()),
        None => "(none)".into(),
    }
}

/// Largest number of grid points tried when looking for free room in a spawn region.
const REGION_PROBES: usize = 40_000;

/// The scene's spawn rules on its file layout: every start and target region holds a
/// point with `spawn.clearance`, and every fixed pair has clearance at both ends, is
/// not reached without flying, and has a collision-free path for the UAV's disc
/// (the planner's answer).
pub(crate) fn check_scene_spawns(cfg: &SimConfig) -> Result<(), ConfigError> {
    let Some(scene) = &cfg.scene else {
        return Ok(());
    };
    let mut plain = cfg.clone();
    if let Some(s) = &mut plain.scene {
        s.randomize = crate::scene::Randomize::default();
    }
    let layout = Layout::generate(&plain, 0)
        .map_err(|e| ConfigError::new("scene", scene_name(cfg), e.to_string()))?;
    let c = cfg.spawn.clearance;
    let in_file = |f: String| match &scene.source {
        Some(src) => format!("{f} (in scene file {src})"),
        None => f,
    };
    for (name, list) in [
        ("start_regions", &scene.spawn.start_regions),
        ("target_regions", &scene.spawn.target_regions),
    ] {
        for (i, r) in list.iter().enumerate() {
            let (w, h) = (r.max[0] - r.min[0], r.max[1] - r.min[1]);
            let step = ((w * h) / REGION_PROBES as f32).sqrt().max(0.05);
            let (nx, ny) = (
                (w / step).ceil() as usize + 1,
                (h / step).ceil() as usize + 1,
            );
            let free = (0..nx * ny).any(|k| {
                let p = Vec2::new(
                    (r.min[0] + (k % nx) as f32 * step).min(r.max[0]),
                    (r.min[1] + (k / nx) as f32 * step).min(r.max[1]),
                );
                layout.clearance(p) >= c
            });
            if !free {
                return Err(ConfigError::new(
                    &format!("scene.spawn.{name}[{i}]"),
                    format!("min {:?} max {:?}", r.min, r.max),
                    in_file(format!("no point of this region keeps spawn.clearance = {c} m from every obstacle and wall")),
                ));
            }
        }
    }
    let reach = cfg.uav.radius + cfg.target.radius + cfg.reward.d_min;
    for (i, p) in scene.spawn.pairs.iter().enumerate() {
        let (s, t) = (
            Vec2::new(p.start[0], p.start[1]),
            Vec2::new(p.target[0], p.target[1]),
        );
        for (what, q) in [("start", s), ("target", t)] {
            let d = layout.clearance(q);
            if d < c {
                return Err(ConfigError::new(
                    &format!("scene.spawn.pairs[{i}].{what}"),
                    format!("[{}, {}]", q.x, q.y),
                    in_file(format!(
                        "is {d:.2} m from the nearest obstacle or wall; spawn.clearance asks {c} m"
                    )),
                ));
            }
        }
        if (t - s).length() <= reach {
            return Err(ConfigError::new(
                &format!("scene.spawn.pairs[{i}]"),
                format!("{:.2} m apart", (t - s).length()),
                in_file(format!("the target is reached without flying (within uav.radius + target.radius + reward.d_min = {reach} m)")),
            ));
        }
        if crate::planner::shortest_path(&layout, s, t, reach, cfg.uav.radius).is_none() {
            return Err(ConfigError::new(
                &format!("scene.spawn.pairs[{i}]"),
                format!("start [{}, {}] target [{}, {}]", s.x, s.y, t.x, t.y),
                in_file(format!("the target cannot be reached from the start: no collision-free path for the UAV's disc (radius {} m)", cfg.uav.radius)),
            ));
        }
    }
    Ok(())
}
