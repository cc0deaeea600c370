//! The 3D oracle (issue 44, item 1): at free altitude `astar-oracle` plans its ball's path
//! with `reppo_sim::planner3` and flies it under the space world's motion (turn, speed,
//! climb); it never collides, reaches every target, scores SPL near 1 against the same
//! planner's `L*`, and flies the same episodes the same way twice.

use reppo_pilots::AStarOracle;
use reppo_ppo::eval::evaluate_pilot;
use reppo_sim::{ScenarioKind, SimConfig};

#[test]
fn the_3d_oracle_reaches_every_target_in_b3d_and_city3d_without_colliding() {
    for (scenario, episodes) in [(ScenarioKind::B3d, 400), (ScenarioKind::City3d, 120)] {
        let sim = SimConfig::for_scenario(scenario);
        let r = evaluate_pilot(&mut AStarOracle::default(), &sim, episodes, 13, false);
        assert_eq!(r.collision_rate, 0.0, "{scenario}: the oracle collided");
        assert_eq!(r.unreachable, 0, "{scenario}: a spawned target has no path");
        assert_eq!(r.success_rate, 1.0, "{scenario}: SR {}", r.success_rate);
        assert!(r.spl >= 0.97, "{scenario}: SPL {}", r.spl);
        // Every episode has its L*; no flown path beats it by more than the planner's
        // resolution allows (L* is a feasible path within about 2% of the optimum, and no
        // path is shorter than the optimum).
        for e in &r.results {
            let best = e.shortest.expect("L* in a space world");
            assert!(
                e.path_length >= 0.98 * best - 1e-2,
                "{}: {} < {best}",
                e.seed,
                e.path_length
            );
        }
        let again = evaluate_pilot(&mut AStarOracle::default(), &sim, episodes, 13, false);
        assert_eq!(again, r, "{scenario}: not repeatable");
    }
}

#[test]
fn the_3d_oracle_keeps_to_its_segments_under_a_slow_climb() {
    // A slow climb makes the oracle slow down horizontally rather than leave its segment.
    let mut sim = SimConfig::for_scenario(ScenarioKind::B3d);
    sim.space_mut().climb_speed = 0.3;
    let r = evaluate_pilot(&mut AStarOracle::default(), &sim, 100, 5, false);
    assert_eq!(r.collision_rate, 0.0);
    assert_eq!(r.success_rate, 1.0, "SR {}", r.success_rate);
}
