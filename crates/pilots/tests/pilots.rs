//! The ceiling and the floor: the oracle never collides and reaches nearly every
//! reachable target along a nearly shortest path; the reactive rule runs and is worse.

use reppo_pilots::{AStarOracle, Reactive};
use reppo_ppo::eval::evaluate_pilot;
use reppo_sim::{ScenarioKind, SimConfig};

#[test]
fn the_oracle_never_collides_over_ten_thousand_b_and_city_episodes() {
    for (scenario, episodes) in [(ScenarioKind::B, 10_000), (ScenarioKind::City, 10_000)] {
        let sim = SimConfig::for_scenario(scenario);
        let r = evaluate_pilot(&mut AStarOracle::default(), &sim, episodes, 11, false);
        eprintln!(
            "oracle in {scenario}: SR {:.4} TR {:.4} CR {:.4} SPL {:.4} unreachable {}",
            r.success_rate, r.timeout_rate, r.collision_rate, r.spl, r.unreachable
        );
        assert_eq!(r.collision_rate, 0.0, "{scenario}: the oracle collided");
        let reachable = (r.episodes - r.unreachable) as f64;
        assert!(
            r.success_rate * r.episodes as f64 >= 0.99 * reachable,
            "{scenario}: SR {}",
            r.success_rate
        );
        assert!(r.spl >= 0.9, "{scenario}: SPL {}", r.spl);
    }
}

#[test]
fn a_straight_line_episode_flown_straight_has_spl_one() {
    // An empty arena: the oracle flies the straight line (after turning on the spot).
    let sim = SimConfig::for_scenario(ScenarioKind::A);
    let r = evaluate_pilot(&mut AStarOracle::default(), &sim, 200, 3, false);
    assert_eq!(r.success_rate, 1.0);
    for e in &r.results {
        let spl = e.spl().unwrap();
        assert!(
            spl > 0.999,
            "episode {}: SPL {spl} (path {} vs L* {:?})",
            e.seed,
            e.path_length,
            e.shortest
        );
    }
}

#[test]
fn the_reactive_floor_flies_without_a_map() {
    let sim = SimConfig::for_scenario(ScenarioKind::A);
    let r = evaluate_pilot(&mut Reactive, &sim, 200, 3, false);
    eprintln!(
        "reactive in a: SR {:.3} TR {:.3} CR {:.3} SPL {:.3}",
        r.success_rate, r.timeout_rate, r.collision_rate, r.spl
    );
    assert!(
        r.success_rate > 0.2,
        "it finds some targets: {}",
        r.success_rate
    );
    let oracle = evaluate_pilot(&mut AStarOracle::default(), &sim, 200, 3, false);
    assert!(r.spl < oracle.spl, "the floor is below the ceiling");
}
