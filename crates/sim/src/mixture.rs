//! A mixture of worlds: a weighted list of configs from which every episode draws its
//! world (domain randomisation over layouts, as Procgen, Aerial Gym and Flightmare
//! train). One policy flies all of them, so the entries share everything a policy reads
//! or is scored by: the sensor, the UAV, the rewards, and the scale of the observed
//! state (`[state] position_scale` when the worlds differ in size; at the paper's scale
//! a number `x / H` means different distances in worlds of different `H`).
//!
//! # Which world an episode flies
//! The world of episode seed `s` is drawn from `derive_seed(s, WORLD_STREAM)` in
//! proportion to the weights ([`WorldMix::pick`]): a pure function of the seed, so an
//! episode is still a pure function of its seed and a rerun is bit-identical. A mixture
//! of one world draws nothing, so it flies exactly as that world's config alone.

use crate::config::SimConfig;
use crate::error::ConfigError;
use crate::rng::{derive_seed, SimRng};
use crate::spec::{EnvSpec, ObsMode};
use rand::{RngCore, SeedableRng};
use serde::{Deserialize, Serialize};

/// Most worlds one mixture may hold.
pub const MAX_MIX_WORLDS: usize = 64;

/// The stream of an episode seed that picks its world (unrelated to the layout's and
/// the spawn's streams of `crate::env`).
const WORLD_STREAM: u64 = 0x6d69_7874;

/// A weighted list of worlds one policy is trained or evaluated in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldMix {
    /// The mixture's name: it stands for the world in run names (`re-ppo-<name>-ASN-s1`).
    pub name: String,
    /// The worlds, in the order their statistics are reported.
    pub entries: Vec<MixEntry>,
}

/// One world of a [`WorldMix`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixEntry {
    /// Its name in statistics and errors (letters, digits, `-`, `_`).
    pub name: String,
    /// Its share of episodes is `weight / sum of weights`.
    pub weight: f64,
    /// The world's full config.
    pub sim: SimConfig,
}

/// Whether `name` can stand in file names and CSV column names.
fn is_plain_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

impl WorldMix {
    /// A mixture of the one world `sim`, named as the world is in file names.
    pub fn single(sim: SimConfig) -> Self {
        let name = sim.world_label();
        Self {
            name: name.clone(),
            entries: vec![MixEntry {
                name,
                weight: 1.0,
                sim,
            }],
        }
    }

    /// The first world: the one whose contract ([`WorldMix::spec`]) every other matches.
    pub fn first(&self) -> &SimConfig {
        &self.entries[0].sim
    }

    /// The entry named `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.entries.iter().position(|e| e.name == name)
    }

    /// Checks the mixture, naming the field: a plain name, 1 to [`MAX_MIX_WORLDS`]
    /// entries with distinct plain names and positive weights, each config valid
    /// (`worlds.<entry>.<field>`), and every entry sharing the first's sensor, UAV,
    /// rewards, observation widths and state scale.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !is_plain_name(&self.name) {
            return Err(ConfigError::new(
                "worlds.name",
                format!("{:?}", self.name),
                "must be 1 to 64 letters, digits, `-` or `_` (it names the runs)",
            ));
        }
        if self.entries.is_empty() || self.entries.len() > MAX_MIX_WORLDS {
            return Err(ConfigError::new(
                "worlds",
                self.entries.len(),
                format!("a mixture holds 1 to {MAX_MIX_WORLDS} worlds"),
            ));
        }
        for (i, e) in self.entries.iter().enumerate() {
            if !is_plain_name(&e.name) {
                return Err(ConfigError::new(
                    &format!("worlds[{i}].name"),
                    format!("{:?}", e.name),
                    "must be 1 to 64 letters, digits, `-` or `_`",
                ));
            }
            if self.entries[..i].iter().any(|o| o.name == e.name) {
                return Err(ConfigError::new(
                    &format!("worlds.{}.name", e.name),
                    &e.name,
                    "names a second world; each world's name must differ",
                ));
            }
            let field = |f: &str| format!("worlds.{}.{f}", e.name);
            if !(e.weight.is_finite() && e.weight > 0.0 && e.weight <= 1e6) {
                return Err(ConfigError::new(
                    &field("weight"),
                    e.weight,
                    "must be in (0, 1e6]",
                ));
            }
            e.sim
                .validate()
                .map_err(|err| err.within(&format!("worlds.{}", e.name)))?;
            self.check_shared(e)?;
        }
        Ok(())
    }

    /// What entry `e` must share with the first (see [`WorldMix::validate`]).
    fn check_shared(&self, e: &MixEntry) -> Result<(), ConfigError> {
        let (first, name0) = (self.first(), &self.entries[0].name);
        let field = |f: &str| format!("worlds.{}.{f}", e.name);
        let same = |what: &str, equal: bool| {
            if equal {
                Ok(())
            } else {
                Err(ConfigError::new(
                    &field(what),
                    "(differs)",
                    format!(
                        "every world of a mixture has the first's [{what}] (`{name0}`'s): one policy reads and is scored by it"
                    ),
                ))
            }
        };
        same("sensor", e.sim.sensor == first.sensor)?;
        same("uav", e.sim.uav == first.uav)?;
        same("reward", e.sim.reward == first.reward)?;
        let (a, b) = (first.spec(ObsMode::Relative), e.sim.spec(ObsMode::Relative));
        if let Err(m) = a.check_widths(&b, &format!("world `{}`", e.name)) {
            return Err(ConfigError::new(
                &field("scenario"),
                e.sim.scenario.name(),
                format!("changes the observation or action widths of the mixture ({m}); a plane and a free-altitude world cannot be mixed"),
            ));
        }
        let scale = |s: &SimConfig| s.state.position_scale;
        if scale(&e.sim) != scale(first) {
            return Err(ConfigError::new(
                &field("state.position_scale"),
                format!("{:?}", scale(&e.sim)),
                format!(
                    "every world of a mixture has the first's state scale ({:?})",
                    scale(first)
                ),
            ));
        }
        if scale(first).is_none() && e.sim.half_size() != first.half_size() {
            return Err(ConfigError::new(
                "state.position_scale",
                "(unset)",
                format!(
                    "worlds `{name0}` ({} m) and `{}` ({} m) differ in size: at the paper's scale x / H means a different distance in each; set one position_scale (metres) for the mixture",
                    first.world_size(),
                    e.name,
                    e.sim.world_size()
                ),
            ));
        }
        Ok(())
    }

    /// [`WorldMix::validate`], then [`SimConfig::check_feasible`] of every world.
    pub fn check_feasible(&self) -> Result<(), ConfigError> {
        self.validate()?;
        for e in &self.entries {
            e.sim
                .check_feasible()
                .map_err(|err| err.within(&format!("worlds.{}", e.name)))?;
        }
        Ok(())
    }

    /// The contract of the mixture: the first world's, with the widest position bound.
    pub fn spec(&self, mode: ObsMode) -> EnvSpec {
        let mut spec = self.first().spec(mode);
        spec.position_reach = self
            .entries
            .iter()
            .map(|e| e.sim.spec(mode).position_reach)
            .max()
            .unwrap_or(1);
        spec
    }

    /// The running sums of the weights (what [`WorldMix::pick`] reads).
    pub fn cumulative_weights(&self) -> Vec<f64> {
        self.entries
            .iter()
            .scan(0.0, |sum, e| {
                *sum += e.weight;
                Some(*sum)
            })
            .collect()
    }

    /// The world of episode seed `seed` (module docs).
    pub fn pick(&self, seed: u64) -> usize {
        pick(&self.cumulative_weights(), seed)
    }
}

/// The entry of episode seed `seed` under the running weight sums `cumulative`: 0 for
/// one world (nothing drawn), else a draw from the seed's world stream.
pub fn pick(cumulative: &[f64], seed: u64) -> usize {
    if cumulative.len() <= 1 {
        return 0;
    }
    let total = cumulative[cumulative.len() - 1];
    let mut rng = SimRng::seed_from_u64(derive_seed(seed, WORLD_STREAM));
    // 53 random bits, built by hand so the draw never changes under a rand upgrade.
    let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64) * total;
    cumulative
        .iter()
        .position(|&c| u < c)
        .unwrap_or(cumulative.len() - 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ScenarioKind;

    fn entry(name: &str, weight: f64, sim: SimConfig) -> MixEntry {
        MixEntry {
            name: name.into(),
            weight,
            sim,
        }
    }

    fn scaled(kind: ScenarioKind) -> SimConfig {
        let mut s = SimConfig::for_scenario(kind);
        s.state.position_scale = Some(40.0);
        s
    }

    #[test]
    fn picks_follow_the_weights_and_the_seed() {
        let mix = WorldMix {
            name: "m".into(),
            entries: vec![
                entry("a", 1.0, SimConfig::for_scenario(ScenarioKind::A)),
                entry("b", 3.0, SimConfig::for_scenario(ScenarioKind::B)),
            ],
        };
        mix.validate().unwrap();
        let n = 20_000;
        let bs = (0..n).filter(|&s| mix.pick(s) == 1).count();
        let share = bs as f64 / n as f64;
        assert!((share - 0.75).abs() < 0.02, "share of b {share}");
        assert_eq!(mix.pick(12345), mix.pick(12345));
        assert_eq!(WorldMix::single(SimConfig::default()).pick(7), 0);
    }

    #[test]
    fn a_mixture_refuses_what_one_policy_cannot_share_naming_the_entry() {
        let a = SimConfig::for_scenario(ScenarioKind::A);
        let mut far = SimConfig::for_scenario(ScenarioKind::B);
        far.sensor.rays = 9;
        let mix = |e: Vec<MixEntry>| WorldMix {
            name: "m".into(),
            entries: e,
        };
        let err = mix(vec![entry("a", 1.0, a.clone()), entry("b9", 1.0, far)])
            .validate()
            .unwrap_err();
        assert_eq!(err.field, "worlds.b9.sensor");
        let err = mix(vec![
            entry("a", 1.0, a.clone()),
            entry("b3d", 1.0, SimConfig::for_scenario(ScenarioKind::B3d)),
        ])
        .validate()
        .unwrap_err();
        assert!(err.field.starts_with("worlds.b3d."), "{err}");
        let err = mix(vec![
            entry("a", 1.0, a.clone()),
            entry("city", 1.0, SimConfig::for_scenario(ScenarioKind::City)),
        ])
        .validate()
        .unwrap_err();
        assert_eq!(err.field, "state.position_scale", "{err}");
        assert!(err.reason.contains("differ in size"), "{err}");
        mix(vec![
            entry("a", 1.0, scaled(ScenarioKind::A)),
            entry("city", 1.0, scaled(ScenarioKind::City)),
        ])
        .validate()
        .unwrap();
        let err = mix(vec![entry("a", 1.0, a.clone()), entry("a", 1.0, a.clone())])
            .validate()
            .unwrap_err();
        assert_eq!(err.field, "worlds.a.name");
        let err = mix(vec![entry("a", 0.0, a.clone())])
            .validate()
            .unwrap_err();
        assert_eq!(err.field, "worlds.a.weight");
        let err = mix(vec![entry("a b", 1.0, a.clone())])
            .validate()
            .unwrap_err();
        assert_eq!(err.field, "worlds[0].name");
        let mut bad = a;
        bad.sensor.length = -1.0;
        let err = mix(vec![entry("x", 1.0, bad)]).validate().unwrap_err();
        assert_eq!(err.field, "worlds.x.sensor.length");
        assert_eq!(mix(vec![]).validate().unwrap_err().field, "worlds");
    }

    #[test]
    fn the_spec_bounds_positions_in_the_largest_world() {
        let mix = WorldMix {
            name: "m".into(),
            entries: vec![
                entry("a", 1.0, scaled(ScenarioKind::A)),
                entry("city", 1.0, scaled(ScenarioKind::City)),
            ],
        };
        let city_half = mix.entries[1].sim.half_size();
        let reach = (city_half / 40.0).ceil() as u32;
        assert!(reach > 1);
        assert_eq!(mix.spec(ObsMode::Absolute).position_reach, reach);
    }
}
