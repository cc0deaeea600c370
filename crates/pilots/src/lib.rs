//! Pilots that are not learned: a ceiling and a floor for every learned number.
//!
//! * [`AStarOracle`] (`astar-oracle`): knows the layout and the target, plans the
//!   shortest collision-free path of the UAV's disc ([`reppo_sim::planner`]; at free
//!   altitude its ball's, [`reppo_sim::planner3`]) and flies it under the world's own
//!   motion rules. What is possible.
//! * [`Reactive`] (`reactive`): no learning, no map, no memory: the learner's own
//!   observation (rays and state) through a hand-written rule. Whether learning is needed
//!   at all.
//! * [`Frontier`] (`frontier`): the classical explorer a robotics user deploys: an
//!   occupancy map built from the same observation, the nearest frontier, a planned path;
//!   the target once a ray labels it; at free altitude a layer of the map at a cruise
//!   altitude, and the target along the ray of any fan. The bar a learned searcher must
//!   clear; its SPL is the honest reference for a searcher (the oracle knows where the
//!   target is).
//!
//! All implement [`reppo_ppo::Pilot`], so `reppo eval`, the grids and Python fly them
//! exactly like a trained network.
#![warn(missing_docs)]

mod frontier;
mod oracle;
mod reactive;

pub use frontier::Frontier;
pub use oracle::AStarOracle;
pub use reactive::Reactive;

use reppo_ppo::Pilot;

/// The names of the hand-written pilots (what `--policy` and `reppo.policies` take).
pub const PILOTS: [&str; 3] = ["astar-oracle", "reactive", "frontier"];

/// The pilots every grid and study flies beside the learned methods (`reppo reproduce`,
/// `reppo study`): the ceiling and the floor their committed designs fixed. `frontier`
/// is not among them, so that every committed report regenerates as it was; it is flown
/// wherever it is asked for (`--policy frontier`) and in the studies that name it.
pub const GRID_BASELINES: [&str; 2] = ["astar-oracle", "reactive"];

/// The world check of `reactive` (`Pilot::check_world`): it flies the plane only (the
/// oracle and `frontier` fly both).
pub(crate) fn planar_only(name: &str, sim: &reppo_sim::SimConfig) -> Result<(), String> {
    if sim.scenario.is_space() {
        Err(format!(
            "the pilot `{name}` flies the plane only: {} is a space world, which has no reactive rule (`astar-oracle` and `frontier` fly it)",
            sim.scenario
        ))
    } else {
        Ok(())
    }
}

/// Every hand-written pilot's world check: a world whose env adds the guide's follower
/// to each action (`guide.follow`) would fly another action than the pilot's.
pub(crate) fn plain_actions(name: &str, sim: &reppo_sim::SimConfig) -> Result<(), String> {
    if sim.guide.is_some_and(|g| g.follow) {
        Err(format!(
            "the pilot `{name}` gives the action to fly; this world has `guide.follow`, which adds the guide's follower to it (for a learned residual pilot)"
        ))
    } else {
        Ok(())
    }
}

/// One line on the hand-written pilot `name` (what `reppo models` lists beside the
/// pretrained models), `None` for another name.
pub fn pilot_summary(name: &str) -> Option<&'static str> {
    match name {
        "astar-oracle" => Some(
            "the ceiling: knows the layout and the target, flies the exact shortest path (SPL's reference)",
        ),
        "reactive" => Some(
            "the floor: no learning, no memory; steers away from the nearest ray hit, toward a seen target",
        ),
        "frontier" => Some(
            "the classical explorer: a map of what its rays saw, the nearest frontier, a planned path (at free altitude a layer of it); the bar to clear",
        ),
        _ => None,
    }
}

/// The hand-written pilot of `name`, if there is one.
pub fn pilot_by_name(name: &str) -> Option<Box<dyn Pilot>> {
    match name {
        "astar-oracle" => Some(Box::new(AStarOracle::default())),
        "reactive" => Some(Box::new(Reactive)),
        "frontier" => Some(Box::new(Frontier::default())),
        _ => None,
    }
}
