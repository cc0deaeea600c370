//! Pilots that are not learned: a ceiling and a floor for every learned number.
//!
//! * [`AStarOracle`] (`astar-oracle`): knows the layout and the target, plans the
//!   shortest collision-free path of the UAV's disc ([`reppo_sim::planner`]) and flies it
//!   under the world's own motion rules. What is possible.
//! * [`Reactive`] (`reactive`): no learning, no map, no memory: the learner's own
//!   observation (rays and state) through a hand-written rule. Whether learning is needed
//!   at all.
//!
//! Both implement [`reppo_ppo::Pilot`], so `reppo eval`, the grids and Python fly them
//! exactly like a trained network.
#![warn(missing_docs)]

mod oracle;
mod reactive;

pub use oracle::AStarOracle;
pub use reactive::Reactive;

use reppo_ppo::Pilot;

/// The names of the hand-written pilots.
pub const PILOTS: [&str; 2] = ["astar-oracle", "reactive"];

/// The world check of the hand-written pilots (`Pilot::check_world`): they fly the
/// plane only.
pub(crate) fn planar_only(name: &str, sim: &reppo_sim::SimConfig) -> Result<(), String> {
    if sim.scenario.is_space() {
        Err(format!(
            "the pilot `{name}` flies the plane only: {} is a space world, which has no 3D planner or reactive rule yet",
            sim.scenario
        ))
    } else {
        Ok(())
    }
}

/// The hand-written pilot of `name`, if there is one.
pub fn pilot_by_name(name: &str) -> Option<Box<dyn Pilot>> {
    match name {
        "astar-oracle" => Some(Box::new(AStarOracle::default())),
        "reactive" => Some(Box::new(Reactive)),
        _ => None,
    }
}
