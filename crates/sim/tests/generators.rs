//! The procedural generators (issue 25): the maze, the forest, the clutter and the city
//! blocks draw layouts that are
//! pure functions of their seed, every start and target they place is connected by the
//! exact planner's shortest path, and their `[world]` numbers are checked by name.

use reppo_sim::planner::shortest_path;
use reppo_sim::{Layout, ScenarioKind, Shape, SimConfig, UavEnv};

fn with(kind: ScenarioKind, params: &[(&str, f32)]) -> SimConfig {
    let mut cfg = SimConfig::for_scenario(kind);
    for (k, v) in params {
        cfg.world.insert((*k).into(), *v);
    }
    cfg
}

/// Every episode of `cfg` over `episodes` seeds reaches its target by the planner.
fn every_target_reachable(cfg: &SimConfig, episodes: u64) {
    cfg.check_feasible().unwrap();
    let reach = cfg.uav.radius + cfg.target.radius + cfg.reward.d_min;
    for seed in 0..episodes {
        let env = UavEnv::new(cfg, seed);
        let path = shortest_path(
            env.layout(),
            env.start().pos,
            env.target(),
            reach,
            cfg.uav.radius,
        );
        assert!(
            path.is_some(),
            "{}: episode {seed} has no path from {:?} to {:?}",
            cfg.scenario,
            env.start().pos,
            env.target()
        );
    }
}

#[test]
fn layouts_are_pure_functions_of_their_seed_and_differ_between_seeds() {
    for kind in [
        ScenarioKind::Maze,
        ScenarioKind::Forest,
        ScenarioKind::Clutter,
        ScenarioKind::Blocks,
    ] {
        let cfg = SimConfig::for_scenario(kind);
        let a = Layout::generate(&cfg, 11).unwrap();
        let b = Layout::generate(&cfg, 11).unwrap();
        let c = Layout::generate(&cfg, 12).unwrap();
        assert_eq!(a.shapes, b.shapes, "{kind}");
        assert_ne!(a.shapes, c.shapes, "{kind}");
        assert!(!a.shapes.is_empty(), "{kind}");
    }
}

#[test]
fn every_maze_target_is_reachable_perfect_or_with_loops() {
    every_target_reachable(&SimConfig::for_scenario(ScenarioKind::Maze), 40);
    every_target_reachable(
        &with(ScenarioKind::Maze, &[("loops", 0.0), ("cell", 5.0)]),
        40,
    );
}

#[test]
fn a_perfect_maze_is_a_spanning_tree() {
    // 40 m in cells of 8 m: 5 x 5 cells, 2 * 5 * 4 = 40 interior edges, 24 of them open.
    let cfg = with(ScenarioKind::Maze, &[("loops", 0.0)]);
    for seed in 0..10 {
        let l = Layout::generate(&cfg, seed).unwrap();
        assert_eq!(l.shapes.len(), 40 - 24, "seed {seed}");
        assert!(l.shapes.iter().all(|s| matches!(s, Shape::Box { .. })));
    }
}

#[test]
fn every_forest_target_is_reachable_even_when_dense() {
    every_target_reachable(&SimConfig::for_scenario(ScenarioKind::Forest), 40);
    let dense = with(ScenarioKind::Forest, &[("density", 6.0), ("gap", 0.8)]);
    every_target_reachable(&dense, 40);
    // The gap holds between every two trunks.
    let l = Layout::generate(&dense, 3).unwrap();
    let trunks: Vec<(reppo_sim::Vec2, f32)> = l
        .shapes
        .iter()
        .map(|s| match *s {
            Shape::Circle { center, radius } => (center, radius),
            _ => unreachable!("a forest is trunks"),
        })
        .collect();
    assert!(trunks.len() > 50, "{}", trunks.len());
    for (i, &(p, r)) in trunks.iter().enumerate() {
        for &(q, s) in &trunks[i + 1..] {
            assert!((p - q).length() >= r + s + 0.8 - 1e-4);
        }
        assert!(p.x.abs() + r + 0.8 <= 20.0 + 1e-4 && p.y.abs() + r + 0.8 <= 20.0 + 1e-4);
    }
}

#[test]
fn every_clutter_target_is_reachable_and_objects_keep_their_gap() {
    every_target_reachable(&SimConfig::for_scenario(ScenarioKind::Clutter), 40);
    let dense = with(ScenarioKind::Clutter, &[("density", 4.0), ("gap", 0.8)]);
    every_target_reachable(&dense, 40);
    let l = Layout::generate(&dense, 5).unwrap();
    let bounds: Vec<(reppo_sim::Vec2, f32)> = l
        .shapes
        .iter()
        .map(|s| match *s {
            Shape::Circle { center, radius } => (center, radius),
            Shape::Box { center, half, .. } => (center, half.length()),
            _ => unreachable!("clutter is boxes and circles"),
        })
        .collect();
    let boxes = l
        .shapes
        .iter()
        .filter(|s| matches!(s, Shape::Box { .. }))
        .count();
    assert!(
        boxes > 0 && boxes < l.shapes.len(),
        "a mix: {boxes} of {}",
        l.shapes.len()
    );
    for (i, &(p, r)) in bounds.iter().enumerate() {
        for &(q, s) in &bounds[i + 1..] {
            assert!((p - q).length() >= r + s + 0.8 - 1e-4);
        }
    }
}

#[test]
fn clutter_with_polygons_keeps_every_target_reachable_and_no_spawn_inside_one() {
    let mixed = with(
        ScenarioKind::Clutter,
        &[("density", 3.0), ("polygon_share", 0.5), ("gap", 0.8)],
    );
    every_target_reachable(&mixed, 40);
    let l = Layout::generate(&mixed, 5).unwrap();
    assert!(!l.polygons.is_empty(), "polygons are drawn");
    for ring in &l.polygons {
        assert!((3..=6).contains(&ring.len()), "{} corners", ring.len());
    }
    // The UAV never starts, and no target lies, inside a polygon.
    for seed in 0..40 {
        let env = UavEnv::new(&mixed, seed);
        let inside = |p: reppo_sim::Vec2| {
            env.layout()
                .polygons
                .iter()
                .any(|r| reppo_sim::geometry::point_in_polygon(p, r))
        };
        assert!(
            !inside(env.start().pos) && !inside(env.target()),
            "episode {seed}"
        );
    }
    // Without polygons, the layouts are those of the clutter before the option.
    let plain = SimConfig::for_scenario(ScenarioKind::Clutter);
    let zero = with(ScenarioKind::Clutter, &[("polygon_share", 0.0)]);
    assert_eq!(
        Layout::generate(&plain, 9).unwrap().shapes,
        Layout::generate(&zero, 9).unwrap().shapes
    );
}

#[test]
fn every_blocks_target_is_reachable_and_the_streets_stay_free() {
    every_target_reachable(&SimConfig::for_scenario(ScenarioKind::Blocks), 40);
    let mut big = with(ScenarioKind::Blocks, &[("density", 6.0)]);
    big.arena.size = 80.0;
    every_target_reachable(&big, 20);
    // 40 m, blocks of 14 m, streets of 4 m: every footprint lies inside one of the four
    // blocks [-16, -2] or [2, 16] on each axis.
    let cfg = SimConfig::for_scenario(ScenarioKind::Blocks);
    for seed in 0..10 {
        for s in &Layout::generate(&cfg, seed).unwrap().shapes {
            let Shape::Box { center, half, .. } = *s else {
                unreachable!("blocks are boxes")
            };
            let r = half.length();
            for v in [center.x, center.y] {
                let (lo, hi) = if v < 0.0 { (-16.0, -2.0) } else { (2.0, 16.0) };
                assert!(v - r >= lo - 1e-4 && v + r <= hi + 1e-4, "{s:?}");
            }
        }
    }
}

#[test]
fn bad_generator_numbers_name_their_field() {
    let field = |cfg: SimConfig| cfg.validate().unwrap_err().field;
    assert_eq!(
        field(with(ScenarioKind::Maze, &[("cell", 3.2)])),
        "world.cell"
    );
    assert_eq!(
        field(with(ScenarioKind::Maze, &[("loops", 1.5)])),
        "world.loops"
    );
    assert_eq!(
        field(with(ScenarioKind::Maze, &[("density", 1.0)])),
        "world.density"
    );
    assert_eq!(
        field(with(ScenarioKind::Forest, &[("gap", 0.5)])),
        "world.gap"
    );
    assert_eq!(
        field(with(
            ScenarioKind::Forest,
            &[("min_radius", 2.0), ("max_radius", 1.0)]
        )),
        "world.min_radius"
    );
    assert_eq!(
        field(with(ScenarioKind::Clutter, &[("min_size", 5.0)])),
        "world.min_size"
    );
    assert_eq!(
        field(with(ScenarioKind::Clutter, &[("box_share", -0.1)])),
        "world.box_share"
    );
    assert_eq!(
        field(with(ScenarioKind::Blocks, &[("block", 50.0)])),
        "world.block"
    );
    assert_eq!(
        field(with(ScenarioKind::Blocks, &[("gap", 0.2)])),
        "world.gap"
    );
    // A generator's numbers round-trip through TOML.
    let cfg = with(ScenarioKind::Forest, &[("density", 3.0)]);
    assert!(cfg.to_toml().contains("[world]"));
    assert_eq!(SimConfig::from_toml(&cfg.to_toml()).unwrap(), cfg);
}
