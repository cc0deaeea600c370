//! The planner's searches (`reppo_sim::explore::Planner::nearest_frontier` and `path`,
//! flat-array Dijkstra and A*) against the library they replace (`pathfinding` 4.17's
//! `dijkstra_partial` and `astar`, driven by the same neighbours): the same paths, ties
//! included, on seeded random maps.

use pathfinding::directed::astar::astar;
use pathfinding::directed::dijkstra::{build_path, dijkstra_partial};
use rand::{Rng, SeedableRng};
use reppo_sim::explore::{Cell, Planner};
use reppo_sim::map::OccupancyMap;
use reppo_sim::SimRng;

/// A map of `half` metres with cells of `cell`: each cell seen free with probability
/// `free`, else occupied with probability `occupied`, else unknown.
fn random_map(rng: &mut SimRng, half: f32, cell: f32, free: f64, occupied: f64) -> OccupancyMap {
    let mut map = OccupancyMap::new(half, cell);
    let n = map.side();
    for r in 0..n {
        for c in 0..n {
            let p = map.centre(c, r);
            if rng.random_bool(free) {
                map.visit(p);
            } else if rng.random_bool(occupied) {
                map.mark_occupied(p);
            }
        }
    }
    map
}

#[test]
fn the_searches_return_pathfindings_paths_on_random_maps() {
    let mut rng = SimRng::seed_from_u64(42);
    let mut compared = (0, 0);
    for trial in 0..120 {
        let free = [0.6, 0.8, 0.95][trial % 3];
        let map = random_map(&mut rng, 8.0, 0.5, free, 0.3);
        let mut planner = Planner::new(&map);
        planner.refresh(&map, 0.65);
        let n = map.side();
        let start: Cell = (rng.random_range(0..n), rng.random_range(0..n));
        let end: Cell = (rng.random_range(0..n), rng.random_range(0..n));
        let escape = trial % 2 == 1;
        // Skip a pseudo-random fifth of the frontiers, as the pilot skips given-up ones.
        let skip = |(c, r): Cell| (c * 7 + r * 3) % 5 == 0;
        let theirs = {
            let p = &planner;
            let (parents, found) = dijkstra_partial(
                &start,
                |&c| p.neighbours(&map, c, start, None, escape),
                |&c| c != start && p.is_frontier(&map, c) && !skip(c),
            );
            found.map(|e| build_path(&e, &parents))
        };
        let mine = planner.nearest_frontier(&map, start, escape, skip);
        assert_eq!(mine, theirs, "trial {trial}: nearest frontier");
        compared.0 += usize::from(mine.is_some());
        let h = |&(c, r): &Cell| {
            let (dc, dr) = (c.abs_diff(end.0) as u32, r.abs_diff(end.1) as u32);
            10 * dc.max(dr) + 4 * dc.min(dr)
        };
        let theirs = {
            let p = &planner;
            astar(
                &start,
                |&c| p.neighbours(&map, c, start, Some(end), escape),
                h,
                |&c| c == end,
            )
            .map(|(path, _)| path)
        };
        let mine = planner.path(&map, start, end, escape);
        assert_eq!(mine, theirs, "trial {trial}: A* from {start:?} to {end:?}");
        compared.1 += usize::from(mine.is_some());
    }
    // Both kinds of answer were compared: paths found and none found.
    assert!(compared.0 > 30 && compared.0 < 120, "{compared:?}");
    assert!(compared.1 > 30 && compared.1 < 120, "{compared:?}");
}

/// Stamping only near a scan marks the same cells as stamping the whole grid.
#[test]
fn a_refresh_near_a_scan_blocks_the_same_cells_as_a_full_one() {
    let mut rng = SimRng::seed_from_u64(7);
    let mut map = OccupancyMap::new(10.0, 0.5);
    let mut near = Planner::new(&map);
    near.refresh(&map, 0.65);
    for step in 0..60 {
        let centre = reppo_sim::Vec2::new(rng.random_range(-9.0..9.0), rng.random_range(-9.0..9.0));
        for _ in 0..5 {
            let p = centre
                + reppo_sim::Vec2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            map.mark_occupied(p);
        }
        near.refresh_near(&map, 0.65, centre, 3.0 + 1.0);
        let mut full = Planner::new(&map);
        full.refresh(&map, 0.65);
        assert!(near == full, "step {step}");
    }
}
