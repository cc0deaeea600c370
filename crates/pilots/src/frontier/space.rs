//! The frontier explorer at free altitude (`b3d`, `city3d`): a layered version of the
//! planar explorer (issue 44, item 1).
//!
//! The space worlds' solids are prisms standing on the ground (pillars, buildings; the
//! City's trees are trunks under a canopy), so the horizontal fan (elevation 0, which the
//! pilot needs) sees at the UAV's altitude what is in its way there, as long as its sphere
//! casts are at least as wide as the UAV (`sensor.cast_radius >= uav.radius`, 0.5 and 0.3 m
//! by default; a narrower cast can miss a pillar's top just below the UAV). What the layer
//! does not model: a canopy above the UAV when it climbs on the spot (a ball, not a prism),
//! and, under actuation noise, a drift above the layer restarts its map. The pilot:
//!
//! 1. **Climbs** at its start, on the spot, to a cruise altitude: where its fans see the
//!    config's whole target band (its middle when they look up and down or only level,
//!    its top when they look only down, its bottom when only up), kept below the ceiling by the UAV's
//!    radius and a metre, and
//!    never below the start's (it never descends blindly: the column below a free place
//!    may hold a pillar's top). With `space.climb_held` it cruises at the start's.
//! 2. **Maps a layer** there: the horizontal fan's rays go into the planar explorer's
//!    occupancy grid, and the planar explorer's frontier rule (steps 3-4 of the planar
//!    module) flies it, its climb 0.
//! 3. **Flies to a target** as soon as a ray of any fan labels it: along that ray in 3D
//!    (its sphere cast, wider than the UAV, found the way free), turning on the spot when
//!    the turn is beyond the largest one, the horizontal step cut so that the climb's
//!    limit keeps the UAV on the ray. The sighting is remembered in 3D; lost, the pilot
//!    flies its layer to below it and turns on the spot one full turn before it forgets
//!    it.
//! 4. **Keeps its layer honest**: below the cruise altitude after a chase it climbs back
//!    on the spot; above it by more than half a metre it starts a new layer where it is
//!    (a map of another altitude is not this one's).
//!
//! It reads what a learned pilot observes (every fan's rays at their known angles, the
//! absolute state `(x, y, z, v, theta, v_z)`) and the config's fixed facts (the fans, the
//! sensor, the UAV, the ceiling, the target band's spawn range). With no frontier left and
//! no target seen it turns on the spot.

use super::{decode_rays, fly_towards, turn_to_search, Frontier, Pose, Slot};
use reppo_sim::geometry::wrap_angle;
use reppo_sim::spec::RAY_FEATURES;
use reppo_sim::{HitKind, RayHit, SimConfig, UavEnv, Vec2};

/// How far below the cruise altitude the UAV may be and still map its layer, metres.
const LAYER_BELOW: f32 = 0.2;
/// How far above it before a new layer starts, metres.
const LAYER_ABOVE: f32 = 0.5;
/// Horizontal distance from a lost sighting at which the pilot turns on the spot, metres.
const SIGHTING_NEAR: f32 = 1.5;

/// A slot's free-altitude memory.
#[derive(Clone, Copy, Debug)]
pub(super) struct Layer {
    /// The altitude the map is of, metres.
    cruise: f32,
    /// The target's estimated centre `(x, y, z)` at its latest sighting.
    sighting: Option<[f32; 3]>,
    /// Steps spent turning on the spot below a lost sighting.
    searched: usize,
}

/// The world check at free altitude: a horizontal fan to map the layer with.
pub(super) fn check_world(sim: &SimConfig) -> Result<(), String> {
    if !sim.space().elevations_deg.contains(&0.0) {
        return Err(format!(
            "the pilot `frontier` maps a layer with the horizontal fan at free altitude; this world's space.elevations_deg {:?} has no 0",
            sim.space().elevations_deg
        ));
    }
    Ok(())
}

/// The cruise altitude for a UAV that starts at `z`.
fn cruise_altitude(cfg: &SimConfig, z: f32) -> f32 {
    let sp = cfg.space();
    if sp.climb_held {
        return z;
    }
    // Where the fans see the whole band: its middle when they look both up and down, its
    // top when they look only down (level or below), its bottom when only up.
    let (lo, hi) = (sp.target_min_altitude, sp.target_max_altitude);
    let up = sp.elevations_deg.iter().any(|e| *e > 0.0);
    let down = sp.elevations_deg.iter().any(|e| *e < 0.0);
    let band = match (up, down) {
        (true, false) => lo,
        (false, true) => hi,
        _ => 0.5 * (lo + hi),
    };
    band.min(sp.ceiling - cfg.uav.radius - 1.0).max(z)
}

/// Every fan's rays of an absolute free-altitude observation, with the pose and the
/// altitude.
fn decode(cfg: &SimConfig, rays: usize, o: &[f32]) -> (Vec<RayHit>, Pose, f32) {
    let hits = decode_rays(cfg, rays, o);
    let s = &o[RAY_FEATURES * rays..];
    let scale = cfg.position_scale();
    let pose = Pose {
        pos: Vec2::new(s[0] * scale, s[1] * scale),
        heading: s[4] * std::f32::consts::PI,
    };
    (hits, pose, s[2] * cfg.space().ceiling)
}

/// The action `(speed, turn, climb)` that flies from `pose` at altitude `z` along the
/// straight line to `to`: a turn on the spot when the turn is beyond the largest one,
/// else the largest step along the line that the speed and the climb allow.
fn fly_along(cfg: &SimConfig, pose: Pose, z: f32, to: [f32; 3], out: &mut [f32]) {
    let d = Vec2::new(to[0], to[1]) - pose.pos;
    let sp = cfg.space();
    // Held (or without a climb), the flight keeps its altitude: fly level towards the
    // point, the step not cut for a climb that would be ignored.
    let climb = if sp.climb_held {
        0.0
    } else {
        sp.climb_speed * cfg.uav.dt
    };
    let (h, v) = (d.length(), if climb > 0.0 { to[2] - z } else { 0.0 });
    let max_turn = cfg.uav.max_turn_deg.to_radians();
    let step = cfg.uav.max_speed * cfg.uav.dt;
    // Straight above or below (a fan near +-90 degrees): no heading to turn to, only the
    // climb.
    if h < 1e-3 {
        out[0] = -1.0;
        out[1] = 0.0;
        out[2] = if climb > 0.0 {
            (v / climb).clamp(-1.0, 1.0)
        } else {
            0.0
        };
        return;
    }
    let turn = wrap_angle(d.y.atan2(d.x) - pose.heading);
    if turn.abs() > max_turn + 1e-6 || step <= 0.0 {
        out[0] = -1.0;
        out[1] = turn.signum();
        out[2] = 0.0;
        return;
    }
    let mut s = h.min(step);
    if v.abs() * s > climb * h {
        s = h * climb / v.abs();
    }
    let dz = v * s / h;
    out[0] = 2.0 * s / step - 1.0;
    out[1] = if max_turn > 0.0 {
        (turn / max_turn).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    out[2] = if climb > 0.0 {
        (dz / climb).clamp(-1.0, 1.0)
    } else {
        0.0
    };
}

impl Frontier {
    /// One free-altitude step of slot `k` (module docs).
    pub(super) fn act_space(&mut self, k: usize, env: &UavEnv, o: &[f32], out: &mut [f32]) {
        let cfg = env.config();
        let sp = cfg.space();
        let offsets = env.sensor().offsets();
        let n = offsets.len();
        let level = sp
            .elevations_deg
            .iter()
            .position(|e| *e == 0.0)
            .expect("check_world asks for a horizontal fan");
        let (hits, pose, z) = decode(cfg, n * sp.elevations_deg.len(), o);
        let slot = &mut self.slots[k];
        let layer = slot.layer.get_or_insert(Layer {
            cruise: cruise_altitude(cfg, z),
            sighting: None,
            searched: 0,
        });
        out[2] = 0.0;
        // 3. A target in sight in any fan: along its nearest ray.
        let seen = hits
            .iter()
            .enumerate()
            .filter(|(_, h)| h.kind == HitKind::Target)
            .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance));
        if let Some((i, h)) = seen {
            let (e, a) = (
                sp.elevations_deg[i / n].to_radians(),
                pose.heading + offsets[i % n],
            );
            let reach = h.distance + cfg.sensor.cast_radius + cfg.target.radius;
            let to = [
                pose.pos.x + reach * e.cos() * a.cos(),
                pose.pos.y + reach * e.cos() * a.sin(),
                z + reach * e.sin(),
            ];
            layer.sighting = Some(to);
            layer.searched = 0;
            fly_along(cfg, pose, z, to, out);
            return;
        }
        // 4. Back to the layer, or a new one.
        if !sp.climb_held && z < layer.cruise - LAYER_BELOW {
            let climb = (sp.climb_speed * cfg.uav.dt).max(1e-6);
            out[0] = -1.0;
            out[1] = 0.0;
            out[2] = ((layer.cruise - z) / climb).clamp(-1.0, 1.0);
            return;
        }
        if z > layer.cruise + LAYER_ABOVE {
            let keep = Layer {
                cruise: z,
                ..*layer
            };
            *slot = Slot::new(cfg);
            slot.layer = Some(keep);
        }
        if slot.sense(cfg, offsets, &hits[level * n..(level + 1) * n], pose)
            && slot.retreat(cfg, pose, &mut out[..2])
        {
            return;
        }
        // 3b. A target seen before: below it on the layer, then one full turn.
        let mut layer = slot.layer.expect("set above");
        let flown = layer.sighting.is_some_and(|t| {
            let below = Vec2::new(t[0], t[1]);
            if (below - pose.pos).length() <= SIGHTING_NEAR {
                if turn_to_search(cfg, &mut layer.searched, out) {
                    return true;
                }
                slot.map.forget_target();
            } else if let (Some(here), Some(cell)) =
                (slot.map.cell_of(pose.pos), slot.map.cell_of(below))
            {
                if let Some(path) = slot.path(here, cell) {
                    let to = if path.len() <= 2 {
                        below
                    } else {
                        slot.aim(pose.pos, &path)
                    };
                    fly_towards(cfg, pose, to, &mut out[..2]);
                    return true;
                }
            }
            // Forgotten: searched for, or out of the layer's reach.
            layer.sighting = None;
            layer.searched = 0;
            false
        });
        slot.layer = Some(layer);
        if flown {
            return;
        }
        // 2. The layer's frontier.
        let level_hits = &hits[level * n..(level + 1) * n];
        if !slot.plan(cfg, offsets, level_hits, pose, &mut out[..2]) {
            out[0] = -1.0;
            out[1] = 1.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use reppo_sim::ScenarioKind;

    fn pose() -> Pose {
        Pose {
            pos: Vec2::new(0.0, 0.0),
            heading: 0.0,
        }
    }

    /// Regression: with the climb held (and `climb_speed` 0, which held worlds allow) a
    /// target seen above or below cut the step to nothing, so the pilot hovered.
    #[test]
    fn regression_a_held_climb_flies_level_towards_a_target_off_its_altitude() {
        let mut cfg = SimConfig::for_scenario(ScenarioKind::B3d);
        cfg.space_mut().climb_held = true;
        cfg.space_mut().climb_speed = 0.0;
        let mut out = [0.0f32; 3];
        fly_along(&cfg, pose(), 3.0, [5.0, 0.0, 5.0], &mut out);
        assert_eq!(out, [1.0, 0.0, 0.0], "the largest level step");
    }

    /// Released, the step follows the line: cut so that the climb's limit keeps the UAV on
    /// it; straight above, only the climb.
    #[test]
    fn a_released_climb_keeps_the_uav_on_the_line_and_climbs_straight_up_without_turning() {
        let cfg = SimConfig::for_scenario(ScenarioKind::B3d);
        let (step, climb) = (
            cfg.uav.max_speed * cfg.uav.dt,
            cfg.space().climb_speed * cfg.uav.dt,
        );
        let mut out = [0.0f32; 3];
        // Up 10 m over 10 m: the climb limits the step to `climb` horizontally.
        fly_along(&cfg, pose(), 1.0, [10.0, 0.0, 11.0], &mut out);
        let s = (out[0] + 1.0) / 2.0 * step;
        assert!(
            (s - climb).abs() < 1e-5 && (out[2] - 1.0).abs() < 1e-6,
            "{out:?}"
        );
        fly_along(&cfg, pose(), 1.0, [0.0, 0.0, 1.5], &mut out);
        assert_eq!(out[0], -1.0);
        assert_eq!(out[1], 0.0);
        assert!((out[2] - 0.5 / climb).abs() < 1e-6, "{out:?}");
    }
}
