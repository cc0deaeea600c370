//! The free-altitude planner (`planner3`) against exact references where the 3D problem is
//! planar, and against the world's own geometry everywhere:
//!
//! - solids that reach the ceiling, start and goal at one altitude: the shortest 3D path
//!   is the planar one, which the exact planar planner gives (`planner.rs`, itself checked
//!   against brute force in `planner_reference.rs`);
//! - a wall across the whole arena: the path goes over it in the vertical plane of the
//!   start and the goal, which is the planar planner's problem in that plane;
//! - on seeded `b3d` and `city3d` episodes, every link of every path keeps the UAV's ball
//!   off every solid, wall, the ground and the ceiling, and the same query gives the same
//!   path.

use reppo_sim::geometry3::{Solid, Vec3};
use reppo_sim::planner::shortest_path;
use reppo_sim::planner3::{shortest_path_3d, SpaceScene, DEFAULT_CELL};
use reppo_sim::{ScenarioKind, Shape, SimConfig, UavEnv, Vec2};

const R: f32 = 0.3;
const RHO: f32 = 0.9;

/// The planar layout's shapes as solids from the ground to `top`.
fn extruded(shapes: &[Shape], top: f32) -> Vec<Solid> {
    shapes
        .iter()
        .map(|s| match *s {
            Shape::Box { center, half, yaw } => Solid::Prism {
                center,
                half,
                yaw,
                z0: 0.0,
                z1: top,
            },
            Shape::Circle { center, radius } => Solid::Cylinder {
                center,
                radius,
                z0: 0.0,
                z1: top,
            },
            ref other => panic!("no solid for {other:?}"),
        })
        .collect()
}

/// Every point of the polyline, sampled every 2 cm, keeps `r` (less a tolerance) from
/// every solid and inside the walls, above the ground and below the ceiling.
fn assert_clear(scene: &SpaceScene<'_>, path: &[Vec3], r: f32, what: &str) {
    for w in path.windows(2) {
        let n = ((w[1] - w[0]).length() / 0.02).ceil().max(1.0) as usize;
        for k in 0..=n {
            let p = w[0] + (w[1] - w[0]).scale(k as f32 / n as f32);
            let d = scene
                .solids
                .iter()
                .map(|s| s.signed_distance(p))
                .fold(f32::INFINITY, f32::min)
                .min(scene.half - p.x.abs())
                .min(scene.half - p.y.abs())
                .min(p.z)
                .min(scene.ceiling - p.z);
            assert!(
                d >= r - 2e-3,
                "{what}: {p:?} is {d} from the nearest surface"
            );
        }
    }
}

#[test]
fn with_solids_up_to_the_ceiling_it_finds_the_planar_shortest_path() {
    // Denser than B, so most paths bend.
    let mut cfg = SimConfig::for_scenario(ScenarioKind::B);
    cfg.pillars.min_count = 14;
    cfg.pillars.max_count = 18;
    let ceiling = 6.0;
    let (mut compared, mut bent) = (0, 0);
    for seed in 0..16u64 {
        let env = UavEnv::new(&cfg, 9_000 + seed);
        let (s, g) = (env.start().pos, env.target());
        let Some(exact) = shortest_path(env.layout(), s, g, RHO, R) else {
            continue;
        };
        let solids = extruded(&env.layout().shapes, ceiling);
        let scene = SpaceScene {
            solids: &solids,
            half: env.layout().half_size,
            ceiling,
        };
        let z = 2.7;
        let p = shortest_path_3d(
            &scene,
            Vec3::new(s.x, s.y, z),
            Vec3::new(g.x, g.y, z),
            RHO,
            R,
            DEFAULT_CELL,
        )
        .unwrap_or_else(|| panic!("seed {seed}: the planar path exists"));
        // Feasible, so never shorter than the optimum; near it at this cell.
        assert!(
            p.length >= exact.length - 1e-3,
            "seed {seed}: {} below the exact {}",
            p.length,
            exact.length
        );
        assert!(
            p.length <= 1.02 * exact.length + 0.05,
            "seed {seed}: {} against the exact {}",
            p.length,
            exact.length
        );
        assert_clear(&scene, &p.waypoints, R, &format!("seed {seed}"));
        compared += 1;
        bent += usize::from(exact.waypoints.len() > 2);
    }
    assert!(
        compared >= 12 && bent >= 6,
        "{compared} compared, {bent} bent"
    );
}

#[test]
fn over_a_wall_across_the_arena_it_finds_the_shortest_way_over() {
    // The wall x in [-0.5, 0.5], across all y, up to 5 m; the ceiling at 20 m = 2 * half,
    // so the vertical plane y = const is the planar planner's square (z shifted by half).
    let half = 10.0;
    let (t, top) = (0.5, 5.0);
    let solids = [Solid::Prism {
        center: Vec2::new(0.0, 0.0),
        half: Vec2::new(t, half + 1.0),
        yaw: 0.0,
        z0: 0.0,
        z1: top,
    }];
    let scene = SpaceScene {
        solids: &solids,
        half,
        ceiling: 2.0 * half,
    };
    let env = UavEnv::new(&SimConfig::for_scenario(ScenarioKind::A), 1);
    let mut plane = env.layout().clone();
    plane.half_size = half;
    plane.shapes = vec![Shape::Box {
        center: Vec2::new(0.0, 0.5 * top - half),
        half: Vec2::new(t, 0.5 * top),
        yaw: 0.0,
    }];
    for (sx, sz, gx, gz) in [
        (-6.0, 1.5, 6.0, 2.0),
        (-3.0, 3.0, 8.0, 1.0),
        (-8.0, 4.5, 2.0, 4.0),
    ] {
        let y = 1.3;
        let exact = shortest_path(
            &plane,
            Vec2::new(sx, sz - half),
            Vec2::new(gx, gz - half),
            RHO,
            R,
        )
        .expect("over the wall")
        .length;
        let p = shortest_path_3d(
            &scene,
            Vec3::new(sx, y, sz),
            Vec3::new(gx, y, gz),
            RHO,
            R,
            DEFAULT_CELL,
        )
        .expect("over the wall");
        assert!(
            p.length >= exact - 1e-3,
            "{} below the exact {exact}",
            p.length
        );
        assert!(
            p.length <= 1.02 * exact + 0.05,
            "{} against the exact {exact}",
            p.length
        );
        assert!(
            p.waypoints.iter().any(|w| w.z >= top + R - 0.05),
            "the path goes over the wall: {:?}",
            p.waypoints
        );
        assert_clear(&scene, &p.waypoints, R, "over the wall");
    }
}

#[test]
fn in_b3d_and_city3d_every_path_keeps_clear_and_repeats_exactly() {
    for (kind, episodes) in [(ScenarioKind::B3d, 16u64), (ScenarioKind::City3d, 4)] {
        let cfg = SimConfig::for_scenario(kind);
        let mut found = 0;
        for seed in 0..episodes {
            let env = UavEnv::new(&cfg, 500 + seed);
            let (sz, tz) = env.space_heights().unwrap();
            let scene = SpaceScene {
                solids: env.solids(),
                half: env.layout().half_size,
                ceiling: cfg.space().ceiling,
            };
            let (s, g) = (env.start().pos, env.target());
            let reach = cfg.uav.radius + cfg.target.radius + cfg.reward.d_min;
            // The episode's query as the oracle and the evaluation make it (the heights'
            // order is (start, target): a reversed pair once sent the oracle to 17%).
            let (ep, ep_start, ep_goal) = SpaceScene::of_episode(&env).unwrap();
            assert_eq!(
                (ep.half, ep.ceiling, ep.solids.len()),
                (scene.half, scene.ceiling, scene.solids.len())
            );
            assert_eq!(
                (ep_start, ep_goal),
                (Vec3::new(s.x, s.y, sz), Vec3::new(g.x, g.y, tz))
            );
            assert_eq!(
                ep_start.z,
                env.altitude().unwrap().0,
                "the episode starts at its start altitude"
            );
            let q = |_: ()| {
                shortest_path_3d(
                    &scene,
                    Vec3::new(s.x, s.y, sz),
                    Vec3::new(g.x, g.y, tz),
                    reach,
                    cfg.uav.radius,
                    DEFAULT_CELL,
                )
            };
            let Some(p) = q(()) else { continue };
            assert_eq!(Some(&p), q(()).as_ref(), "{kind:?} {seed}: not repeatable");
            let direct = (Vec3::new(s.x, s.y, sz) - Vec3::new(g.x, g.y, tz)).length() - reach;
            assert!(p.length >= direct as f64 - 1e-3);
            assert_clear(
                &scene,
                &p.waypoints,
                cfg.uav.radius,
                &format!("{kind:?} {seed}"),
            );
            let end = *p.waypoints.last().unwrap();
            assert!((end - Vec3::new(g.x, g.y, tz)).length() <= reach + 1e-3);
            found += 1;
        }
        assert_eq!(
            found, episodes,
            "{kind:?}: every spawned target is reachable"
        );
    }
}

#[test]
fn a_goal_inside_a_solid_is_unreachable_and_an_empty_arena_is_a_straight_line() {
    let solids = [Solid::Prism {
        center: Vec2::new(2.0, 0.0),
        half: Vec2::new(1.5, 1.5),
        yaw: 0.3,
        z0: 0.0,
        z1: 3.0,
    }];
    let scene = SpaceScene {
        solids: &solids,
        half: 4.0,
        ceiling: 4.0,
    };
    let inside = shortest_path_3d(
        &scene,
        Vec3::new(-3.0, 0.0, 1.0),
        Vec3::new(2.0, 0.0, 1.0),
        0.2,
        R,
        DEFAULT_CELL,
    );
    assert!(inside.is_none(), "{inside:?}");
    let empty = SpaceScene {
        solids: &[],
        half: 10.0,
        ceiling: 10.0,
    };
    let (a, b) = (Vec3::new(-5.0, -4.0, 1.0), Vec3::new(6.0, 3.0, 8.0));
    let p = shortest_path_3d(&empty, a, b, RHO, R, DEFAULT_CELL).unwrap();
    assert!((p.length - ((b - a).length() - RHO) as f64).abs() < 1e-4);
    assert_eq!(p.waypoints.len(), 2);
    // A start inside a solid has no path.
    assert!(shortest_path_3d(&scene, Vec3::new(2.0, 0.0, 1.0), b, RHO, R, DEFAULT_CELL).is_none());
}
