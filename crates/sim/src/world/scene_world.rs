//! `scene`: a user's world from a scene file (`docs/SCENES.md`).

use super::World;
use crate::config::SimConfig;
use crate::error::ConfigError;
use crate::feasible::{check_scene_spawns, scene_name};
use crate::geometry::{wrap_angle, Vec2};
use crate::layout::{Layout, LayoutError};
use crate::rng::SimRng;

/// The world of a config's `[scene]`: its shapes, polygons and arena, optionally
/// randomised per episode, its spawn regions or fixed start-target pairs.
#[derive(Debug)]
pub struct SceneWorld;

impl World for SceneWorld {
    fn name(&self) -> &'static str {
        "scene"
    }
    fn label(&self) -> &'static str {
        "scene"
    }
    fn title(&self) -> &'static str {
        "a scene"
    }
    fn summary(&self) -> &'static str {
        "a user's world from a scene file ([scene], docs/SCENES.md)"
    }
    fn stable_id(&self) -> u64 {
        3
    }
    fn side(&self, cfg: &SimConfig) -> f32 {
        2.0 * cfg.scene.as_ref().map_or(0.0, |s| s.half_size())
    }
    fn check(&self, cfg: &SimConfig) -> Result<(), ConfigError> {
        if cfg.scene.is_none() {
            return Err(ConfigError::new(
                "scene",
                "(missing)",
                "scenario = \"scene\" needs a [scene] section: file = \"my-scene.toml\" or the scene's content (docs/SCENES.md)",
            ));
        }
        Ok(())
    }
    fn draw(
        &self,
        cfg: &SimConfig,
        layout: &mut Layout,
        rng: &mut SimRng,
    ) -> Result<(), LayoutError> {
        let scene = cfg.scene.as_ref().ok_or(LayoutError::NoScene)?;
        let drawn = scene.draw(rng);
        layout.shapes = drawn.shapes;
        layout.polygons = drawn.polygons;
        layout.arena = drawn.arena;
        Ok(())
    }
    fn layout_is_fixed(&self, cfg: &SimConfig) -> bool {
        cfg.scene.as_ref().is_some_and(|s| s.randomize.is_off())
    }
    fn sample_spawn(
        &self,
        cfg: &SimConfig,
        layout: &Layout,
        rng: &mut SimRng,
    ) -> Result<(Vec2, Vec2), LayoutError> {
        layout.sample_scene_spawn(cfg, rng)
    }
    fn spawn_heading(&self, cfg: &SimConfig, start: Vec2, target: Vec2) -> Option<f32> {
        // A scene's fixed pair may fix the heading too.
        let same = |p: [f32; 2], q: Vec2| p[0] == q.x && p[1] == q.y;
        cfg.scene
            .as_ref()?
            .spawn
            .pairs
            .iter()
            .find(|p| same(p.start, start) && same(p.target, target))
            .and_then(|p| p.heading_deg)
            .map(|h| wrap_angle(h.to_radians()))
    }
    fn check_spawn_rules(&self, cfg: &SimConfig) -> Result<(), ConfigError> {
        check_scene_spawns(cfg)
    }
    fn infeasible(&self, cfg: &SimConfig) -> ConfigError {
        ConfigError::new(
            "scene",
            scene_name(cfg),
            format!(
                "no start and target {} m apart with {} m clearance could be placed in its layouts (see scene.spawn, scene.randomize, spawn.*)",
                cfg.spawn.min_distance, cfg.spawn.clearance
            ),
        )
    }
    fn file_label(&self, cfg: &SimConfig) -> String {
        match &cfg.scene {
            Some(s) if !s.name.is_empty() => {
                let name: String = s
                    .name
                    .chars()
                    .map(|c| {
                        if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                            c
                        } else {
                            '_'
                        }
                    })
                    .collect();
                format!("scene-{name}")
            }
            _ => self.name().to_string(),
        }
    }
}
