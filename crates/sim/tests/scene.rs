//! Scene files: round trip (file -> world -> trace -> the same shapes), every error case
//! of `docs/SCENES.md`, concave polygons cast against `parry2d`, and the episode
//! invariants (no tunnelling, no spawn inside a polygon) in the committed examples.

use parry2d::math::{Pose as PPose, Vector as PVec};
use parry2d::query::{cast_shapes, ShapeCastOptions};
use parry2d::shape::{Ball, Polyline};
use rand::{Rng, SeedableRng};
use reppo_sim::geometry::point_in_polygon;
use reppo_sim::scene::{Obstacle, Scene};
use reppo_sim::{
    ConfigError, ObsMode, Outcome, ScenarioKind, Shape, SimConfig, SimRng, Trace, UavEnv, Vec2,
};
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes")
}

fn scene_config(text: &str) -> Result<SimConfig, ConfigError> {
    let scene = Scene::from_toml(text)?;
    scene.check()?;
    let cfg = SimConfig::for_scene(scene);
    // What a run or an env made from a scene file checks: the values and feasibility.
    cfg.check_feasible()?;
    Ok(cfg)
}

const ARENA: &str = "[arena]\nsize = [40.0, 40.0]\n";

fn error_of(text: &str) -> ConfigError {
    scene_config(text).expect_err("the scene must be refused")
}

#[test]
fn a_scene_file_round_trips_through_world_and_trace() {
    let path = examples().join("maze.toml");
    let scene = Scene::load(&path).unwrap();
    let cfg = SimConfig::for_scene(scene.clone());
    cfg.validate().unwrap();
    // The config (as a run's config.toml holds it) carries the whole scene.
    let back = SimConfig::from_toml(&cfg.to_toml()).unwrap();
    assert_eq!(back, cfg);
    let trace = Trace::record(&cfg, 3, "still", ObsMode::Absolute, |_, _| vec![-1.0, 0.0]);
    let json = serde_json::to_string(&trace).unwrap();
    let trace: Trace = serde_json::from_str(&json).unwrap();
    assert_eq!(trace.config.scene.as_ref().unwrap(), &scene);
    let d = &trace.scene;
    // Boxes and circles as the file gives them, in its order.
    let mut expect = Vec::new();
    let mut polygons = Vec::new();
    for o in &scene.obstacles {
        match o {
            Obstacle::Box {
                center,
                size,
                yaw_deg,
            } => expect.push(Shape::Box {
                center: Vec2::new(center[0], center[1]),
                half: Vec2::new(size[0] / 2.0, size[1] / 2.0),
                yaw: yaw_deg.to_radians(),
            }),
            Obstacle::Circle { center, radius } => expect.push(Shape::Circle {
                center: Vec2::new(center[0], center[1]),
                radius: *radius,
            }),
            Obstacle::Polygon { points, .. } => polygons.push(
                points
                    .iter()
                    .map(|p| Vec2::new(p[0], p[1]))
                    .collect::<Vec<_>>(),
            ),
        }
    }
    let solid: Vec<Shape> = d
        .obstacles
        .iter()
        .filter(|s| !matches!(s, Shape::Segment { .. }))
        .copied()
        .collect();
    assert_eq!(solid, expect);
    assert_eq!(d.polygons, polygons);
    // Each polygon's edges are in the obstacles, in order.
    let segments = d
        .obstacles
        .iter()
        .filter(|s| matches!(s, Shape::Segment { .. }))
        .count();
    assert_eq!(segments, polygons.iter().map(Vec::len).sum::<usize>());
    assert!(d.arena.is_empty(), "a square arena is the world square");
    assert_eq!(d.half_size, 20.0);
    assert_eq!(d.scenario, ScenarioKind::Scene);
}

#[test]
fn json_scenes_read_like_toml() {
    let toml_scene = Scene::load(&examples().join("maze.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("maze.json");
    let mut plain = toml_scene.clone();
    plain.source = None;
    std::fs::write(&json, serde_json::to_string_pretty(&plain).unwrap()).unwrap();
    let back = Scene::load(&json).unwrap();
    assert_eq!(back.obstacles, toml_scene.obstacles);
    assert_eq!(back.spawn, toml_scene.spawn);
}

#[test]
fn scene_file_in_a_config_is_read_relative_to_the_config() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(examples().join("maze.toml"), dir.path().join("m.toml")).unwrap();
    let text = "scenario = \"scene\"\n[scene]\nfile = \"m.toml\"\n";
    let cfg = SimConfig::from_toml_in(text, Some(dir.path())).unwrap();
    let scene = cfg.scene.as_ref().unwrap();
    assert_eq!(scene.name, "maze");
    assert!(scene.file.is_none());
    assert!(
        !cfg.to_toml().contains("file ="),
        "the content replaces the file"
    );
    // A file and content at once is refused, naming the field.
    let both = format!("{text}{ARENA}").replace("[arena]", "[scene.arena]");
    let e = SimConfig::from_toml_in(&both, Some(dir.path())).unwrap_err();
    assert_eq!(e.field, "scene.file", "{e}");
    // A missing file names itself.
    let e = SimConfig::from_toml_in(&text.replace("m.toml", "nope.toml"), Some(dir.path()))
        .unwrap_err();
    assert!(e.to_string().contains("nope.toml"), "{e}");
}

#[test]
fn every_error_names_the_item_and_the_reason() {
    let cases: Vec<(&str, String, &str)> = vec![
        ("scene", "arena = 3".into(), "(toml)"),
        ("scene.arena", "[arena]\n".into(), "arena.size"),
        (
            "scene.obstacles[0].points",
            format!("{ARENA}[[obstacles]]\nkind = \"polygon\"\npoints = [[0.0, 0.0], [4.0, 4.0], [4.0, 0.0], [0.0, 4.0]]\n"),
            "self-intersecting",
        ),
        (
            "scene.obstacles[0].points",
            format!("{ARENA}[[obstacles]]\nkind = \"polygon\"\npoints = [[0.0, 0.0], [4.0, 4.0]]\n"),
            "at least 3",
        ),
        (
            "scene.obstacles[1]",
            format!("{ARENA}[[obstacles]]\nkind = \"circle\"\ncenter = [0.0, 0.0]\nradius = 1.0\n[[obstacles]]\nkind = \"box\"\ncenter = [19.0, 0.0]\nsize = [4.0, 1.0]\n"),
            "outside the arena",
        ),
        (
            "scene.obstacles[0]",
            format!("{ARENA}[[obstacles]]\nkind = \"circle\"\ncenter = [19.5, 0.0]\nradius = 1.0\n"),
            "outside the arena",
        ),
        (
            "scene.obstacles[0].radius",
            format!("{ARENA}[[obstacles]]\nkind = \"circle\"\ncenter = [0.0, 0.0]\nradius = -1.0\n"),
            "(0,",
        ),
        (
            "scene.spawn.start_regions[0]",
            format!("{ARENA}[[obstacles]]\nkind = \"box\"\ncenter = [10.0, 10.0]\nsize = [6.0, 6.0]\n[spawn]\nstart_regions = [{{ min = [8.0, 8.0], max = [12.0, 12.0] }}]\n"),
            "spawn.clearance",
        ),
        (
            "scene.obstacles[0].points",
            // A room drawn as one polygon with a slit: its edges touch.
            format!("{ARENA}[[obstacles]]\nkind = \"polygon\"\npoints = [[5.0, 5.0], [15.0, 5.0], [15.0, 15.0], [5.0, 15.0], [5.0, 5.5], [5.5, 5.5], [5.5, 14.5], [14.5, 14.5], [14.5, 5.5], [5.5, 5.5], [5.0, 5.5]]\n[spawn]\npairs = [{{ start = [-10.0, -10.0], target = [10.0, 10.0] }}]\n"),
            "self-intersecting",
        ),
        (
            "scene.arena",
            "[arena]\npolygon = [[1000.0, 1000.0], [1200.0, 1000.0], [1200.0, 1200.0]]\n".into(),
            "too large",
        ),
        (
            "scene.randomize.drop_probability",
            format!("{ARENA}[randomize]\ndrop_probability = 1.0\n"),
            "[0, 1)",
        ),
    ];
    for (field, text, reason) in cases {
        let e = error_of(&text);
        assert_eq!(e.field, field, "{text}\n-> {e}");
        assert!(e.to_string().contains(reason), "{e}");
    }
}

/// The closed room of the last case is a polygon whose edges touch (a slit): refused as
/// self-intersecting. A room made of four boxes is a valid scene whose target cannot be
/// reached, and the planner says so.
#[test]
fn an_unreachable_fixed_target_is_refused_by_the_planner() {
    let wall = |cx: f32, cy: f32, w: f32, h: f32| {
        format!("[[obstacles]]\nkind = \"box\"\ncenter = [{cx}, {cy}]\nsize = [{w}, {h}]\n")
    };
    let room = [
        wall(10.0, 5.0, 11.0, 1.0),
        wall(10.0, 15.0, 11.0, 1.0),
        wall(5.0, 10.0, 1.0, 11.0),
        wall(15.0, 10.0, 1.0, 11.0),
    ]
    .concat();
    let text = format!(
        "{ARENA}{room}[spawn]\npairs = [{{ start = [-10.0, -10.0], target = [10.0, 10.0] }}]\n"
    );
    let e = error_of(&text);
    assert_eq!(e.field, "scene.spawn.pairs[0]", "{e}");
    assert!(e.reason.contains("cannot be reached"), "{e}");
    // With a door the same pair is accepted.
    let door = text.replace(&wall(10.0, 5.0, 11.0, 1.0), &wall(7.0, 5.0, 5.0, 1.0));
    scene_config(&door).unwrap();
}

#[test]
fn an_obstacle_crossing_a_concave_arena_is_refused() {
    // An L-shaped arena; the box's corners are all inside but it spans the notch.
    let arena = "[arena]\npolygon = [[-20.0, -20.0], [20.0, -20.0], [20.0, 0.0], [0.0, 0.0], [0.0, 20.0], [-20.0, 20.0]]\n";
    let text = format!("{arena}[[obstacles]]\nkind = \"polygon\"\npoints = [[-2.0, 2.0], [-1.0, 2.0], [2.0, -2.0], [2.0, -1.0]]\n");
    let e = error_of(&text);
    assert!(e.field.starts_with("scene.obstacles[0]"), "{e}");
    let ok = format!(
        "{arena}[[obstacles]]\nkind = \"box\"\ncenter = [-10.0, -10.0]\nsize = [2.0, 2.0]\n"
    );
    let cfg = scene_config(&ok).unwrap();
    // Spawns land inside the L only.
    let mut env = UavEnv::new(&cfg, 0);
    for seed in 0..200 {
        env.reset(seed);
        for p in [env.start().pos, env.target()] {
            assert!(!(p.x > 0.0 && p.y > 0.0), "spawn in the notch at {p:?}");
        }
    }
}

fn parry_polyline(ring: &[Vec2]) -> Polyline {
    let pts: Vec<PVec> = ring.iter().map(|p| PVec::new(p.x, p.y)).collect();
    let n = pts.len() as u32;
    let idx: Vec<[u32; 2]> = (0..n).map(|i| [i, (i + 1) % n]).collect();
    Polyline::new(pts, Some(idx))
}

/// A random star-shaped (so simple, usually concave) polygon around `c`.
fn random_star(rng: &mut SimRng, c: Vec2) -> Vec<Vec2> {
    let n = rng.random_range(5..14);
    let mut angles: Vec<f32> = (0..n)
        .map(|_| rng.random_range(0.0..std::f32::consts::TAU))
        .collect();
    angles.sort_by(f32::total_cmp);
    angles.dedup_by(|a, b| (*a - *b).abs() < 0.05);
    angles
        .iter()
        .map(|&a| c + Vec2::from_angle(a).scale(rng.random_range(1.0..5.0)))
        .collect()
}

/// The world's disc cast against a concave polygon (its edges as segments) against
/// parry's ball cast against the polygon's boundary polyline, from points outside.
#[test]
fn concave_polygon_casts_match_parry() {
    let mut rng = SimRng::seed_from_u64(77);
    let (mut compared, mut hits) = (0, 0);
    let mut max_err = 0.0f32;
    for _ in 0..3000 {
        let c = Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
        let ring = random_star(&mut rng, c);
        if ring.len() < 3 {
            continue;
        }
        let points: Vec<[f32; 2]> = ring.iter().map(|p| [p.x, p.y]).collect();
        if reppo_sim::scene::check_polygon("p", &points).is_err() {
            continue;
        }
        let segments: Vec<_> = (0..ring.len())
            .map(|i| {
                Shape::Segment {
                    a: ring[i],
                    b: ring[(i + 1) % ring.len()],
                }
                .prepare()
            })
            .collect();
        let poly = parry_polyline(&ring);
        let r = if rng.random_bool(0.5) { 0.5 } else { 0.3 };
        // Origins outside the polygon with the disc clear of it.
        let o = loop {
            let q = c + Vec2::new(rng.random_range(-9.0..9.0), rng.random_range(-9.0..9.0));
            let gap = segments
                .iter()
                .fold(f32::INFINITY, |m, s| m.min(s.signed_distance(q)));
            if !point_in_polygon(q, &ring) && gap > r + 0.01 {
                break q;
            }
        };
        let d = if rng.random_bool(0.6) {
            let to = c + Vec2::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)) - o;
            to.scale(1.0 / to.length().max(1e-6))
        } else {
            Vec2::from_angle(rng.random_range(-3.2..3.2))
        };
        let ours = segments
            .iter()
            .filter_map(|s| s.cast_disc(o, d, r, 13.0))
            .fold(None, |m: Option<f32>, t| Some(m.map_or(t, |m| m.min(t))));
        let theirs = cast_shapes(
            &PPose::new(PVec::new(o.x, o.y), 0.0),
            PVec::new(d.x, d.y),
            &Ball::new(r),
            &PPose::IDENTITY,
            PVec::ZERO,
            &poly,
            ShapeCastOptions {
                max_time_of_impact: 13.0,
                stop_at_penetration: false,
                ..Default::default()
            },
        )
        .unwrap()
        .map(|h| h.time_of_impact);
        compared += 1;
        match (ours, theirs) {
            (Some(a), Some(b)) => {
                hits += 1;
                max_err = max_err.max((a - b).abs());
                // Parry stops within its tolerance of contact; ours touches exactly.
                let gap = segments.iter().fold(f32::INFINITY, |m, s| {
                    m.min(s.signed_distance(o + d.scale(a)))
                });
                assert!(
                    (a - b).abs() < 2e-2 || (b < a && (gap - r).abs() < 1e-4),
                    "ours {a} parry {b} from {o:?} along {d:?}"
                );
            }
            (None, None) => {}
            (a, b) => {
                // Only a graze may go either way: the closest pass is within 1 mm of r.
                let closest = (0..=4000)
                    .map(|k| o + d.scale(13.0 * k as f32 / 4000.0))
                    .map(|q| {
                        segments
                            .iter()
                            .fold(f32::INFINITY, |m, s| m.min(s.signed_distance(q)))
                    })
                    .fold(f32::INFINITY, f32::min);
                assert!(
                    (closest - r).abs() < 1e-2,
                    "ours {a:?} parry {b:?} from {o:?} along {d:?}, closest {closest}"
                );
            }
        }
    }
    assert!(
        compared > 2000 && hits > 800,
        "{compared} compared, {hits} hits"
    );
    assert!(max_err < 2e-2, "{max_err}");
}

/// 10^5 random top-speed steps in the example scenes: no step ends inside or passes
/// through an obstacle (polygons included) without a collision, and no start or target
/// is ever inside a polygon.
#[test]
fn no_tunnelling_and_no_spawn_inside_polygons_in_the_examples() {
    let mut rng = SimRng::seed_from_u64(5);
    let mut collisions = 0;
    for (file, total) in [("maze.toml", 60_000usize), ("forest.toml", 40_000)] {
        let cfg = SimConfig::for_scene(Scene::load(&examples().join(file)).unwrap());
        cfg.validate().unwrap();
        let r = cfg.uav.radius;
        let mut env = UavEnv::new(&cfg, rng.random());
        for _ in 0..total {
            let p0 = env.pose().pos;
            let info = env.step(&[1.0, rng.random_range(-1.0..1.0)]);
            let p1 = env.pose().pos;
            if matches!(info.outcome, Outcome::Running | Outcome::Timeout) {
                for k in 0..=32 {
                    let q = p0 + (p1 - p0).scale(k as f32 / 32.0);
                    let gap = env.layout().clearance(q);
                    assert!(gap > r - 1e-4, "{file}: overlap at {q:?} (gap {gap})");
                }
            } else if info.outcome == Outcome::Collision {
                collisions += 1;
            }
            if info.terminated || info.truncated {
                env.reset(rng.random());
                for p in [env.start().pos, env.target()] {
                    assert!(env.layout().clearance(p) >= cfg.spawn.clearance);
                    for ring in &env.layout().polygons {
                        assert!(!point_in_polygon(p, ring), "{file}: spawn inside a polygon");
                    }
                }
            }
        }
    }
    assert!(collisions > 500, "{collisions}");
}

#[test]
fn randomisation_moves_and_drops_obstacles_per_layout_seed() {
    let mut scene = Scene::load(&examples().join("forest.toml")).unwrap();
    scene.randomize.drop_probability = 0.2;
    let cfg = SimConfig::for_scene(scene.clone());
    cfg.validate().unwrap();
    let a = reppo_sim::Layout::generate(&cfg, 1).unwrap();
    let b = reppo_sim::Layout::generate(&cfg, 1).unwrap();
    let c = reppo_sim::Layout::generate(&cfg, 2).unwrap();
    assert_eq!(a.shapes, b.shapes);
    assert_ne!(a.shapes, c.shapes);
    let n = scene.obstacles.len();
    assert!(
        a.shapes.len() < n && a.shapes.len() > n / 2,
        "{}",
        a.shapes.len()
    );
    for s in &a.shapes {
        let Shape::Circle { center, .. } = s else {
            panic!()
        };
        let near = scene.obstacles.iter().any(|o| match o {
            Obstacle::Circle { center: c0, .. } => {
                (center.x - c0[0]).abs() <= 0.5 && (center.y - c0[1]).abs() <= 0.5
            }
            _ => false,
        });
        assert!(near, "moved by more than the jitter");
    }
}
