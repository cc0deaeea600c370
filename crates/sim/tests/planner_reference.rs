//! The exact shortest-path planner against an independent reference: Dijkstra on a
//! 0.1 m grid of free cells (8-connected), on seeded random B and City episodes. The
//! planner's length is never longer than a feasible grid path (it is optimal), and a
//! grid path is at most the 8-connected grid's worst-case stretch (1 + 8.3%) longer; the
//! planner's polyline keeps the UAV's disc off every obstacle.

use reppo_sim::planner::shortest_path;
use reppo_sim::{ScenarioKind, SimConfig, UavEnv, Vec2};
use std::collections::BinaryHeap;

/// Length of the shortest 8-connected path over cells of side `h` whose centres keep
/// `r` from every obstacle, from the cell nearest `s` to any cell within `rho` of `g`,
/// inside the box `[lo, hi]`.
fn grid_path(env: &UavEnv, s: Vec2, g: Vec2, rho: f32, r: f32, lo: Vec2, hi: Vec2) -> Option<f64> {
    let h = 0.1f32;
    let (nx, ny) = (
        ((hi.x - lo.x) / h) as usize + 1,
        ((hi.y - lo.y) / h) as usize + 1,
    );
    let at = |i: usize, j: usize| Vec2::new(lo.x + i as f32 * h, lo.y + j as f32 * h);
    let free: Vec<bool> = (0..nx * ny)
        .map(|k| env.layout().clearance(at(k % nx, k / nx)) >= r)
        .collect();
    let idx = |p: Vec2| {
        let i = (((p.x - lo.x) / h).round() as usize).min(nx - 1);
        let j = (((p.y - lo.y) / h).round() as usize).min(ny - 1);
        j * nx + i
    };
    let start = idx(s);
    let mut dist = vec![f64::INFINITY; nx * ny];
    let mut heap = BinaryHeap::new();
    // The snap from the true start to its cell centre counts.
    dist[start] = ((at(start % nx, start / nx) - s).length()) as f64;
    heap.push((std::cmp::Reverse((dist[start] * 1e6) as u64), start));
    while let Some((_, u)) = heap.pop() {
        let (i, j) = (u % nx, u / nx);
        let d = dist[u];
        if (at(i, j) - g).length() <= rho {
            return Some(d);
        }
        for (di, dj) in [
            (-1i64, 0i64),
            (1, 0),
            (0, -1),
            (0, 1),
            (-1, -1),
            (-1, 1),
            (1, -1),
            (1, 1),
        ] {
            let (a, b) = (i as i64 + di, j as i64 + dj);
            if a < 0 || b < 0 || a >= nx as i64 || b >= ny as i64 {
                continue;
            }
            let v = b as usize * nx + a as usize;
            if !free[v] {
                continue;
            }
            let nd = d + if di != 0 && dj != 0 {
                std::f64::consts::SQRT_2
            } else {
                1.0
            } * h as f64;
            if nd < dist[v] {
                dist[v] = nd;
                heap.push((std::cmp::Reverse((nd * 1e6) as u64), v));
            }
        }
    }
    None
}

fn check(scenario: ScenarioKind, episodes: u64, margin: f32) {
    let cfg = SimConfig::for_scenario(scenario);
    let r = cfg.uav.radius;
    let rho = r + cfg.target.radius + cfg.reward.d_min;
    let mut worst_stretch = 0.0f64;
    for seed in 0..episodes {
        let env = UavEnv::new(&cfg, 1000 + seed);
        let (s, g) = (env.start().pos, env.target());
        let exact = shortest_path(env.layout(), s, g, rho, r).expect("reachable");
        // The polyline keeps the disc off every obstacle (chords of arcs cut in by at most 5 mm).
        for w in exact.waypoints.windows(2) {
            let len = (w[1] - w[0]).length();
            let steps = (len / 0.02).ceil().max(1.0) as usize;
            for k in 0..=steps {
                let p = w[0] + (w[1] - w[0]).scale(k as f32 / steps as f32);
                assert!(
                    env.layout().clearance(p) >= r - 0.0051,
                    "seed {seed}: {p:?} too close"
                );
            }
        }
        let poly: f64 = exact
            .waypoints
            .windows(2)
            .map(|w| (w[1] - w[0]).length() as f64)
            .sum();
        assert!(
            poly <= exact.length + 1e-3 && poly >= 0.995 * exact.length,
            "seed {seed}: polyline {poly} vs {}",
            exact.length
        );
        let h = env.layout().half_size;
        let (lo, hi) = (
            Vec2::new(
                (s.x.min(g.x) - margin).max(-h),
                (s.y.min(g.y) - margin).max(-h),
            ),
            Vec2::new(
                (s.x.max(g.x) + margin).min(h),
                (s.y.max(g.y) + margin).min(h),
            ),
        );
        let grid = grid_path(&env, s, g, rho, r, lo, hi).expect("the grid finds a path");
        assert!(
            exact.length <= grid + 0.15,
            "seed {seed}: exact {} longer than a grid path {grid}",
            exact.length
        );
        assert!(
            grid <= 1.083 * exact.length + 0.3,
            "seed {seed}: grid {grid} vs exact {}",
            exact.length
        );
        worst_stretch = worst_stretch.max(grid / exact.length);
    }
    eprintln!("{scenario}: worst grid / exact = {worst_stretch:.4}");
}

#[test]
fn planner_lengths_agree_with_a_fine_grid_in_b() {
    check(ScenarioKind::B, 150, 40.0);
}

#[test]
fn planner_lengths_agree_with_a_fine_grid_in_the_city() {
    check(ScenarioKind::City, 40, 15.0);
}
