//! The classical frontier explorer (Yamauchi 1997; what ROS's `explore_lite` deploys), as
//! a pilot: the bar a learned searcher must clear.
//!
//! It reads only what a learned pilot observes, the absolute observation (each ray's
//! label and distance at its known angle in the fan, and the pose in the state), and the
//! config's fixed facts (the sensor's geometry, the UAV's radius and limits, the world's
//! size). Never the layout or the target. Each step:
//!
//! 1. **Map.** The rays go into an occupancy grid of [`CELL`]-metre cells
//!    ([`reppo_sim::map::OccupancyMap`], the same module the map observation uses).
//!    A *blind* scan (at least [`BLIND_SHARE`] of the rays an obstacle within [`BLIND`]
//!    metres and none the target: the cast's sphere, wider than the UAV, already touches
//!    something, in no direction the rays can tell; a share, not all, so that dropout
//!    and distance noise do not hide it) is not mapped; the UAV's cell is marked occupied instead, so no plan leads back into it,
//!    and the pilot flies back to the last place its sensor was not blind (the straight
//!    way it came, which it flew without touching anything).
//! 2. **Target.** Once a ray has labelled the target, fly to where it was seen: straight
//!    along the ray while one sees it now (its sphere's path is free and wider than the
//!    UAV), else along a planned path to the remembered sighting. Arrived at the sighting
//!    with no target in sight (a grazing ray misplaces the estimate), it turns on the spot
//!    for one full turn, and then forgets the sighting and explores on.
//! 3. **Frontier.** Otherwise choose a frontier, a *traversable* cell (seen free, and no
//!    occupied cell within the UAV's radius plus [`MARGIN`]) next to an unknown one (four
//!    neighbours), by this rule: the nearest by path length over traversable cells
//!    (Dijkstra from the UAV's cell, 8-connected, no corner cutting), skipping frontiers
//!    given up on. When no frontier or no path is found so, the search is repeated with
//!    the seen-free cells within [`reppo_sim::explore::ESCAPE`] metres of the UAV along each axis (a square)
//!    counted traversable even inside the margin, except the world's outermost cells: a
//!    UAV boxed in by the margins of what it has just seen (a wide cast places a grazed
//!    trunk on every ray's axis) can still leave, at the risk of grazing what it saw. The goal is kept until it is no longer a frontier, cannot be reached,
//!    or is reached; a goal reached that stays a frontier (its unknown side is out of the
//!    fan) is looked at once by turning towards it, and given up on if that does not
//!    clear it; so is a goal not reached in [`GOAL_PATIENCE`] steps past its path's length.
//! 4. **Fly.** The path (re-planned every step on what is known, A*) is shortened to the
//!    farthest of its cells in straight traversable sight; the pilot turns towards it and
//!    flies the rest of the way or the largest step, whichever is shorter, turning on the
//!    spot (speed 0) when the turn is larger than the largest turn, as the oracle does.
//!
//! With no frontier left and no target seen it falls back on the `reactive` rule. It is a
//! planner over what it has seen: it loses SPL to what it had to look at, never to luck.
//!
//! At free altitude (`b3d`, `city3d`) it flies a layer of this map at a cruise altitude and
//! the target along the ray of any fan ([`space`]).

mod space;

use crate::Reactive;
use reppo_ppo::Pilot;
use reppo_sim::explore::{Cell, Planner};
use reppo_sim::geometry::wrap_angle;
use reppo_sim::map::{OccupancyMap, Scan};
use reppo_sim::spec::RAY_FEATURES;
use reppo_sim::{HitKind, ObsMode, RayHit, SimConfig, UavEnv, Vec2};
use std::collections::HashSet;

/// Map cell, metres: fine enough for the corridors of a maze and the gaps of a forest.
pub const CELL: f32 = 0.5;

/// Clearance kept beyond the UAV's radius when planning, metres: the map places an
/// obstacle within a cell, and a contact is read at the sphere's front.
pub const MARGIN: f32 = 0.35;

/// Steps a goal may take beyond its path's length in largest steps before it is given up.
pub const GOAL_PATIENCE: usize = 20;

/// A ray reading an obstacle no farther than this, metres, reads "touching" (a blind
/// scan when [`BLIND_SHARE`] of the rays do): well above the 0 m of a sphere cast that
/// starts inside its obstacle, and above most of a 0.1 m distance noise.
pub const BLIND: f32 = 0.15;

/// The share of the rays that must read "touching" for a blind scan.
pub const BLIND_SHARE: f32 = 0.8;

/// The frontier explorer (module docs).
#[derive(Clone, Debug, Default)]
pub struct Frontier {
    slots: Vec<Slot>,
    fallback: Reactive,
}

/// One episode's memory.
#[derive(Clone, Debug)]
struct Slot {
    map: OccupancyMap,
    /// The inflated obstacles and the searches over them (the guide observation's too).
    planner: Planner,
    goal: Option<Goal>,
    given_up: HashSet<Cell>,
    /// Steps spent turning on the spot at the remembered sighting.
    searched: usize,
    /// At free altitude, the layer the map is of and the 3D sighting ([`space`]).
    layer: Option<space::Layer>,
    /// The last position at which the scan was not blind (step 1 of the module docs).
    last_clear: Option<Vec2>,
    /// Whether this step's search may cross the margin near the UAV (step 3).
    escape: bool,
}

/// The frontier being flown to.
#[derive(Clone, Copy, Debug)]
struct Goal {
    cell: Cell,
    /// Steps left before it is given up.
    budget: usize,
    /// Whether the pilot has already turned to look at it from there.
    looked: bool,
}

/// The absolute pose decoded from an observation's state.
#[derive(Clone, Copy, Debug)]
struct Pose {
    pos: Vec2,
    heading: f32,
}

/// The first `rays` ray readings of an observation (the paper's encoding), decoded with
/// the sensor's reach: what each ray's label and distance say.
fn decode_rays(cfg: &SimConfig, rays: usize, o: &[f32]) -> Vec<RayHit> {
    let length = cfg.sensor.length;
    (0..rays)
        .map(|k| {
            let r = &o[RAY_FEATURES * k..RAY_FEATURES * (k + 1)];
            let kind = if r[2] > 0.5 {
                HitKind::Target
            } else if r[1] > 0.5 {
                HitKind::Obstacle
            } else {
                HitKind::Void
            };
            let distance = if kind == HitKind::Void {
                length
            } else {
                r[3] * length
            };
            RayHit { kind, distance }
        })
        .collect()
}

impl Frontier {
    /// The observation's rays and pose (absolute mode), decoded with the config's facts.
    fn decode(cfg: &SimConfig, offsets: &[f32], o: &[f32]) -> (Vec<RayHit>, Pose) {
        let n = offsets.len();
        let hits = decode_rays(cfg, n, o);
        let s = &o[RAY_FEATURES * n..];
        let scale = cfg.position_scale();
        let pose = Pose {
            pos: Vec2::new(s[0] * scale, s[1] * scale),
            heading: s[3] * std::f32::consts::PI,
        };
        (hits, pose)
    }
}

impl Slot {
    fn new(cfg: &SimConfig) -> Self {
        let map = OccupancyMap::new(cfg.half_size(), CELL);
        Self {
            planner: Planner::new(&map),
            map,
            goal: None,
            given_up: HashSet::new(),
            searched: 0,
            layer: None,
            last_clear: None,
            escape: false,
        }
    }

    /// Step 1 of the module docs: the scan into the map, or, when it is blind, the UAV's
    /// cell marked occupied; then the inflated obstacles refreshed. Returns whether the
    /// scan was blind.
    fn sense(&mut self, cfg: &SimConfig, offsets: &[f32], hits: &[RayHit], pose: Pose) -> bool {
        let touching = hits
            .iter()
            .filter(|h| h.kind == HitKind::Obstacle && h.distance <= BLIND)
            .count();
        let blind = !hits.is_empty()
            && touching as f32 >= BLIND_SHARE * hits.len() as f32
            && hits.iter().all(|h| h.kind != HitKind::Target);
        if blind {
            self.map.mark_occupied(pose.pos);
        } else {
            self.map.integrate(&Scan {
                pos: pose.pos,
                heading: pose.heading,
                offsets,
                hits,
                length: cfg.sensor.length,
                cast_radius: cfg.sensor.cast_radius,
                target_radius: cfg.target.radius,
            });
            self.last_clear = Some(pose.pos);
        }
        self.refresh_blocked(cfg.uav.radius + MARGIN);
        blind
    }

    /// After a blind scan: the action back towards the last clear position, if any.
    fn retreat(&self, cfg: &SimConfig, pose: Pose, out: &mut [f32]) -> bool {
        match self.last_clear {
            Some(back) if (back - pose.pos).length() > 1e-3 => {
                fly_towards(cfg, pose, back, out);
                true
            }
            _ => false,
        }
    }

    fn side(&self) -> usize {
        self.map.side()
    }

    /// Recomputes the inflated obstacles when the occupied cells changed.
    fn refresh_blocked(&mut self, radius: f32) {
        self.planner.refresh(&self.map, radius);
    }

    #[cfg(test)]
    fn traversable(&self, cell: Cell) -> bool {
        self.planner.traversable(&self.map, cell)
    }

    fn unknown(&self, c: isize, r: isize) -> bool {
        Planner::unknown(&self.map, c, r)
    }

    fn is_frontier(&self, cell: Cell) -> bool {
        self.planner.is_frontier(&self.map, cell)
    }

    /// The nearest frontier not given up on, by path length (Dijkstra).
    fn nearest_frontier(&mut self, start: Cell) -> Option<Cell> {
        let given_up = &self.given_up;
        self.planner
            .nearest_frontier(&self.map, start, self.escape, |c| given_up.contains(&c))
            .and_then(|path| path.last().copied())
    }

    /// The shortest path from `start` to `end` over traversable cells (A*).
    fn path(&mut self, start: Cell, end: Cell) -> Option<Vec<Cell>> {
        self.planner.path(&self.map, start, end, self.escape)
    }

    /// The farthest point of `path` in straight traversable sight of `pos`.
    fn aim(&self, pos: Vec2, path: &[Cell]) -> Vec2 {
        self.planner.aim(&self.map, pos, path)
    }

    /// Gives up on `cell` and its neighbours within a metre.
    fn give_up(&mut self, cell: Cell) {
        let reach = (1.0 / CELL).round() as isize;
        let n = self.side() as isize;
        for dr in -reach..=reach {
            for dc in -reach..=reach {
                let (c, r) = (cell.0 as isize + dc, cell.1 as isize + dr);
                if c >= 0 && r >= 0 && c < n && r < n {
                    self.given_up.insert((c as usize, r as usize));
                }
            }
        }
        self.goal = None;
    }

    /// Steps 2-4 of the module docs on a map that holds this step's scan: the action
    /// (`speed`, `turn`) into `out`, or `false` when there is nothing to fly to (no
    /// frontier left, or the UAV off the map), for the caller's fallback.
    fn plan(
        &mut self,
        cfg: &SimConfig,
        offsets: &[f32],
        hits: &[RayHit],
        pose: Pose,
        out: &mut [f32],
    ) -> bool {
        let slot = self;
        // 2. A target in sight now: along its nearest ray.
        let seen = offsets
            .iter()
            .zip(hits)
            .filter(|(_, h)| h.kind == HitKind::Target)
            .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance));
        if let Some((off, h)) = seen {
            let a = pose.heading + off;
            let reach = h.distance + cfg.sensor.cast_radius + cfg.target.radius;
            let to = pose.pos + Vec2::new(a.cos(), a.sin()).scale(reach);
            fly_towards(cfg, pose, to, out);
            return true;
        }
        let Some(here) = slot.map.cell_of(pose.pos) else {
            return false;
        };
        // 2b. A target seen before: plan to the sighting.
        if let Some(t) = slot.map.target() {
            // At the sighting and no target in sight: the estimate was off (a
            // grazing ray) and the target is near, so turn on the spot to find it;
            // after a full turn without it, forget the sighting and explore.
            if (t.pos - pose.pos).length() <= CELL {
                if turn_to_search(cfg, &mut slot.searched, out) {
                    return true;
                }
                slot.map.forget_target();
            } else if let Some(cell) = slot.map.cell_of(t.pos) {
                if let Some(path) = slot.path(here, cell) {
                    let to = if path.len() <= 2 {
                        t.pos
                    } else {
                        slot.aim(pose.pos, &path)
                    };
                    fly_towards(cfg, pose, to, out);
                    return true;
                }
            }
        }
        // 3. A frontier.
        let step = (cfg.uav.max_speed * cfg.uav.dt).max(1e-3);
        let mut flown = false;
        slot.escape = false;
        for _attempt in 0..5 {
            let goal = match slot.goal {
                Some(g) if slot.is_frontier(g.cell) && g.budget > 0 => g,
                _ => {
                    slot.goal = None;
                    match slot.nearest_frontier(here) {
                        Some(cell) => Goal {
                            cell,
                            budget: usize::MAX,
                            looked: false,
                        },
                        None if !slot.escape => {
                            slot.escape = true;
                            continue;
                        }
                        None => break,
                    }
                }
            };
            let Some(path) = slot.path(here, goal.cell) else {
                if !slot.escape {
                    slot.escape = true;
                    continue;
                }
                slot.give_up(goal.cell);
                slot.escape = false;
                continue;
            };
            let budget = if goal.budget == usize::MAX {
                let metres = path.len() as f32 * CELL * std::f32::consts::SQRT_2;
                (metres / step).ceil() as usize + GOAL_PATIENCE
            } else {
                goal.budget - 1
            };
            let target = slot.map.centre(goal.cell.0, goal.cell.1);
            if here == goal.cell || (pose.pos - target).length() < 0.5 * step.min(CELL * 2.0) {
                if goal.looked {
                    slot.give_up(goal.cell);
                    continue;
                }
                // Look at its unknown side.
                let unknown = [(1isize, 0isize), (-1, 0), (0, 1), (0, -1)]
                    .into_iter()
                    .find(|(dc, dr)| {
                        slot.unknown(goal.cell.0 as isize + dc, goal.cell.1 as isize + dr)
                    })
                    .unwrap_or((1, 0));
                let look = target + Vec2::new(unknown.0 as f32, unknown.1 as f32).scale(CELL * 4.0);
                look_towards(cfg, pose, look, out);
                slot.goal = Some(Goal {
                    looked: true,
                    budget,
                    ..goal
                });
                flown = true;
                break;
            }
            slot.goal = Some(Goal { budget, ..goal });
            let to = slot.aim(pose.pos, &path);
            fly_towards(cfg, pose, to, out);
            flown = true;
            break;
        }
        slot.escape = false;
        flown
    }
}

/// The action that turns towards `to` and flies there (or the largest step), turning on
/// the spot when the turn is beyond the largest one.
fn fly_towards(cfg: &SimConfig, pose: Pose, to: Vec2, out: &mut [f32]) {
    let d = to - pose.pos;
    let turn = wrap_angle(d.y.atan2(d.x) - pose.heading);
    let max_turn = cfg.uav.max_turn_deg.to_radians();
    let step = cfg.uav.max_speed * cfg.uav.dt;
    if turn.abs() > max_turn + 1e-6 || step <= 0.0 {
        out[0] = -1.0;
        out[1] = turn.signum();
    } else {
        let dist = d.length().min(step);
        out[0] = 2.0 * dist / step - 1.0;
        out[1] = if max_turn > 0.0 {
            (turn / max_turn).clamp(-1.0, 1.0)
        } else {
            0.0
        };
    }
}

/// One step of a full turn on the spot at a lost sighting (`searched` counts its steps):
/// `true` and the action in `out` while the turn lasts, `false` (the count reset) once it
/// has gone all the way round.
fn turn_to_search(cfg: &SimConfig, searched: &mut usize, out: &mut [f32]) -> bool {
    let full_turn =
        (std::f32::consts::TAU / cfg.uav.max_turn_deg.to_radians().max(1e-3)).ceil() as usize;
    if *searched <= full_turn {
        *searched += 1;
        out[0] = -1.0;
        out[1] = 1.0;
        return true;
    }
    *searched = 0;
    false
}

/// A turn on the spot towards `to`.
fn look_towards(cfg: &SimConfig, pose: Pose, to: Vec2, out: &mut [f32]) {
    let d = to - pose.pos;
    let turn = wrap_angle(d.y.atan2(d.x) - pose.heading);
    let max_turn = cfg.uav.max_turn_deg.to_radians().max(1e-6);
    out[0] = -1.0;
    out[1] = (turn / max_turn).clamp(-1.0, 1.0);
}

impl Pilot for Frontier {
    fn name(&self) -> String {
        "frontier".into()
    }

    fn obs_mode(&self) -> ObsMode {
        ObsMode::Absolute
    }

    fn check_world(&self, sim: &SimConfig) -> Result<(), String> {
        crate::plain_actions("frontier", sim)?;
        if sim.scenario.is_space() {
            space::check_world(sim)?;
        }
        if !sim.sensor.encoding.is_paper() {
            return Err(format!(
                "the pilot `frontier` reads the paper's ray encoding (eq. 2); this world's sensor.encoding is `{}`",
                sim.sensor.encoding.name()
            ));
        }
        Ok(())
    }

    fn begin(&mut self, envs: &[&UavEnv]) {
        self.slots = envs.iter().map(|e| Slot::new(e.config())).collect();
    }

    fn act(&mut self, active: &[usize], envs: &[&UavEnv], obs: &[f32], actions: &mut [f32]) {
        let Some(first) = envs.first() else { return };
        // The whole row: a world with a map observation ([map]) has more after the state.
        let spec = first.spec(self.obs_mode());
        let (d, na) = (spec.obs_dim(), spec.action_dim);
        for (row, (&k, env)) in active.iter().zip(envs).enumerate() {
            let o = &obs[row * d..(row + 1) * d];
            let out = &mut actions[row * na..(row + 1) * na];
            if env.config().scenario.is_space() {
                self.act_space(k, env, o, out);
                continue;
            }
            let cfg = env.config();
            let offsets = env.sensor().offsets();
            let (hits, pose) = Self::decode(cfg, offsets, o);
            let slot = &mut self.slots[k];
            if slot.sense(cfg, offsets, &hits, pose) && slot.retreat(cfg, pose, out) {
                continue;
            }
            if !slot.plan(cfg, offsets, &hits, pose, out) {
                self.fallback_act(env, o, out);
            }
        }
    }
}

impl Frontier {
    /// The reactive rule on one observation (absolute mode: the rule reads only the rays,
    /// which are the same in both modes).
    fn fallback_act(&mut self, env: &UavEnv, o: &[f32], out: &mut [f32]) {
        self.fallback.act(&[0], &[env], o, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use reppo_sim::map::OCCUPIED;
    use reppo_sim::ScenarioKind;

    fn b() -> SimConfig {
        SimConfig::for_scenario(ScenarioKind::B)
    }

    fn offsets(cfg: &SimConfig) -> Vec<f32> {
        UavEnv::new(cfg, 1).sensor().offsets().to_vec()
    }

    /// Regression (scene-forest, 3 of its 7 timeouts in FRONTIER.md): a step ended within
    /// the cast's radius of an unmapped trunk, every ray read an obstacle at 0 m, the scan
    /// put a ring of obstacles half a metre ahead, and the UAV hovered for the rest of the
    /// episode. Now a blind scan is not mapped, the UAV's cell is marked occupied, and the
    /// pilot turns back towards where it last saw.
    #[test]
    fn regression_a_blind_scan_turns_back_instead_of_hovering() {
        let cfg = b();
        let offs = offsets(&cfg);
        let mut slot = Slot::new(&cfg);
        let clear = vec![
            RayHit {
                kind: HitKind::Void,
                distance: cfg.sensor.length,
            };
            offs.len()
        ];
        let start = Pose {
            pos: Vec2::new(0.0, 0.0),
            heading: 0.0,
        };
        assert!(!slot.sense(&cfg, &offs, &clear, start));
        let blind = vec![
            RayHit {
                kind: HitKind::Obstacle,
                distance: 0.0,
            };
            offs.len()
        ];
        let there = Pose {
            pos: Vec2::new(2.8, 0.0),
            heading: 0.0,
        };
        let before = slot.map.cells().to_vec();
        assert!(slot.sense(&cfg, &offs, &blind, there));
        let changed: Vec<usize> = (0..before.len())
            .filter(|&i| before[i] != slot.map.cells()[i])
            .collect();
        let (c, r) = slot.map.cell_of(there.pos).unwrap();
        assert_eq!(changed, vec![r * slot.side() + c], "only the UAV's cell");
        assert!(slot.map.at(there.pos) & OCCUPIED != 0);
        let mut out = [0.0f32; 2];
        assert!(slot.retreat(&cfg, there, &mut out));
        assert_eq!(out[0], -1.0, "a half turn is done on the spot: {out:?}");
        assert_eq!(out[1].abs(), 1.0, "{out:?}");
        // Facing back, it flies the way it came.
        let back = Pose {
            heading: std::f32::consts::PI,
            ..there
        };
        assert!(slot.retreat(&cfg, back, &mut out));
        assert_eq!(out, [1.0, 0.0], "{out:?}");
    }

    /// Under dropout and distance noise a blind scan is still blind (a share of the rays
    /// touching, not all, not exactly at 0 m); a scan of a wall ahead is not.
    #[test]
    fn a_blind_scan_is_recognised_through_noise_and_a_near_wall_is_not_blind() {
        let cfg = b();
        let offs = offsets(&cfg);
        let n = offs.len();
        let pose = Pose {
            pos: Vec2::new(0.0, 0.0),
            heading: 0.0,
        };
        let noisy: Vec<RayHit> = (0..n)
            .map(|k| match k {
                // Two rays dropped out (void), the others touching with noise.
                3 | 9 => RayHit {
                    kind: HitKind::Void,
                    distance: cfg.sensor.length,
                },
                _ => RayHit {
                    kind: HitKind::Obstacle,
                    distance: 0.01 * k as f32,
                },
            })
            .collect();
        assert!(Slot::new(&cfg).sense(&cfg, &offs, &noisy, pose));
        // A wall 0.6 m ahead: the middle rays touch it (0.1 m), the outer ones read it
        // farther, so the scan says where it is.
        let wall: Vec<RayHit> = offs
            .iter()
            .map(|a| RayHit {
                kind: HitKind::Obstacle,
                distance: ((0.6 - cfg.sensor.cast_radius) / a.cos()).min(cfg.sensor.length),
            })
            .collect();
        let touching = wall.iter().filter(|h| h.distance <= BLIND).count();
        assert!(touching > n / 2 && touching < n, "{touching} of {n}");
        assert!(!Slot::new(&cfg).sense(&cfg, &offs, &wall, pose));
    }

    /// Regression (scene-forest, the other timeouts): the margins of what the UAV had just
    /// seen closed every cell around it, the search found no frontier, and the `reactive`
    /// fallback hovered in front of a trunk. A search that finds nothing may now cross the
    /// margin on seen-free cells near the UAV.
    #[test]
    fn regression_a_uav_boxed_in_by_margins_leaves_over_seen_free_cells() {
        let cfg = b();
        let offs = offsets(&cfg);
        let mut slot = Slot::new(&cfg);
        let grid = slot.map.clone();
        let at = |c: usize, r: usize| grid.centre(c, r);
        let (c, r) = slot.map.cell_of(Vec2::new(0.0, 0.0)).unwrap();
        // Seen free: the pocket and a patch to the west, unknown beyond it.
        let mut free = Vec::new();
        for cc in c - 8..=c {
            for rr in r - 4..=r + 4 {
                free.push(at(cc, rr));
            }
        }
        // A pocket one cell wide: walls north and south, a trunk east.
        let mut walls = vec![at(c + 1, r)];
        for cc in c - 2..=c + 1 {
            walls.push(at(cc, r + 1));
            walls.push(at(cc, r - 1));
        }
        for p in free {
            slot.map.visit(p);
        }
        for p in walls {
            slot.map.mark_occupied(p);
        }
        slot.refresh_blocked(cfg.uav.radius + MARGIN);
        let pose = Pose {
            pos: at(c, r),
            heading: 0.0,
        };
        assert!(
            (c - 2..=c - 1).all(|cc| !slot.traversable((cc, r))),
            "the way out lies in the margin"
        );
        let none = vec![
            RayHit {
                kind: HitKind::Void,
                distance: cfg.sensor.length,
            };
            offs.len()
        ];
        let mut out = [0.0f32; 2];
        assert!(
            slot.plan(&cfg, &offs, &none, pose, &mut out),
            "a frontier found"
        );
        assert_eq!(out[0], -1.0, "it turns west on the spot: {out:?}");
        assert!(
            slot.goal.is_some_and(|g| g.cell.0 < c - 2),
            "{:?}",
            slot.goal
        );
    }
}
