//! A mixture of worlds: a weighted list of configs from which every episode draws its
//! world (domain randomisation over layouts, as Procgen, Aerial Gym and Flightmare
//! train). One policy flies all of them, so the entries share everything a policy reads
//! or is scored by: the sensor, the UAV, the rewards, and the scale of the observed
//! state (`[state] position_scale` when the worlds differ in size; at the paper's scale
//! a number `x / H` means different distances in worlds of different `H`).
//!
//! # Which world an episode flies
//! The world of episode seed `s` is drawn from `derive_seed(s, WORLD_STREAM)` in
//! proportion to the weights ([`WorldMix::pick`]): a pure function of the seed and the
//! weights, so an episode is still a pure function of its seed and a rerun is
//! bit-identical (under a [`Curriculum`] the weights move with the run's own training
//! episodes, which are a function of its config and seed). A mixture of one world draws
//! nothing, so it flies exactly as that world's config alone.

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
    /// Training only: weights that move towards the worlds the pilot fails
    /// ([`Curriculum`]); absent, and not written, for fixed weights. Evaluation ignores it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curriculum: Option<Curriculum>,
}

/// A curriculum by success (`[curriculum]` of a mixture file): during training each
/// world's share of new episodes is its weight times `floor + 1 - s`, where `s` is the
/// running success rate of its finished training episodes (the mean of its first
/// `window`, then an exponential average with rate `1 / window`). A world never flown
/// yet counts as failing (`s = 0`), so training starts at the fixed weights' shares; a
/// world the pilot always solves weighs `floor / (1 + floor)` of what it would if it
/// always failed, so it is still rehearsed (and when every world is solved alike, the
/// shares are the fixed ones again). The estimate is updated after each rollout from its episodes in the
/// order they finished and checkpointed with the learner, so a resumed run draws the same
/// worlds. Prioritised Level Replay (Jiang et al. 2021) and teacher-student curricula
/// (Matiisen et al. 2019) reweight by learning signals of this kind; success is the
/// simplest, and the one a user can read.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Curriculum {
    /// Share kept by a world the pilot always solves, relative to a failing one's 1 + floor.
    #[serde(default = "Curriculum::default_floor")]
    pub floor: f64,
    /// Episodes the running success rate averages over.
    #[serde(default = "Curriculum::default_window")]
    pub window: u32,
}

/// The running success of each world of a [`Curriculum`] (checkpointed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurriculumState {
    /// Each world's running success rate (0 before its first episode).
    pub success: Vec<f64>,
    /// Each world's finished training episodes.
    pub episodes: Vec<u64>,
}

impl Curriculum {
    fn default_floor() -> f64 {
        0.25
    }

    fn default_window() -> u32 {
        200
    }

    /// The state before any episode, for `worlds` worlds.
    pub fn start(worlds: usize) -> CurriculumState {
        CurriculumState {
            success: vec![0.0; worlds],
            episodes: vec![0; worlds],
        }
    }

    /// Adds one finished episode of world `world` to `state`.
    pub fn observe(&self, state: &mut CurriculumState, world: usize, success: bool) {
        let n = &mut state.episodes[world];
        *n += 1;
        let rate = 1.0 / (*n).min(self.window as u64) as f64;
        let s = &mut state.success[world];
        *s += rate * (if success { 1.0 } else { 0.0 } - *s);
    }

    /// The weights new episodes are drawn by: `base[i] * (floor + 1 - success[i])`.
    pub fn weights(&self, base: &[f64], state: &CurriculumState) -> Vec<f64> {
        base.iter()
            .zip(&state.success)
            .map(|(b, s)| b * (self.floor + 1.0 - s))
            .collect()
    }

    /// Checks a checkpointed state against a mixture of `worlds` worlds.
    pub fn check_state(&self, state: &CurriculumState, worlds: usize) -> Result<(), String> {
        if state.success.len() != worlds || state.episodes.len() != worlds {
            return Err(format!(
                "the curriculum's state holds {} success rates and {} episode counts, the mixture {worlds} worlds",
                state.success.len(),
                state.episodes.len()
            ));
        }
        if !state.success.iter().all(|s| (0.0..=1.0).contains(s)) {
            return Err("a curriculum success rate outside [0, 1]".into());
        }
        Ok(())
    }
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
            curriculum: None,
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
        if let Some(c) = &self.curriculum {
            if self.entries.len() < 2 {
                return Err(ConfigError::new(
                    "curriculum",
                    "(set)",
                    "a curriculum moves weight between worlds; this mixture has one",
                ));
            }
            if !(c.floor.is_finite() && c.floor > 0.0 && c.floor <= 100.0) {
                return Err(ConfigError::new(
                    "curriculum.floor",
                    c.floor,
                    "must be in (0, 100]",
                ));
            }
            if !(1..=1_000_000).contains(&c.window) {
                return Err(ConfigError::new(
                    "curriculum.window",
                    c.window,
                    "must be 1 to 1000000 episodes",
                ));
            }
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
        cumulative(&self.weights())
    }

    /// The entries' weights, in order.
    pub fn weights(&self) -> Vec<f64> {
        self.entries.iter().map(|e| e.weight).collect()
    }

    /// The world of episode seed `seed` (module docs).
    pub fn pick(&self, seed: u64) -> usize {
        pick(&self.cumulative_weights(), seed)
    }
}

/// The running sums of `weights`.
pub fn cumulative(weights: &[f64]) -> Vec<f64> {
    weights
        .iter()
        .scan(0.0, |sum, w| {
            *sum += w;
            Some(*sum)
        })
        .collect()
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
            curriculum: None,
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
            curriculum: None,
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

    /// The rule of the docs, by hand: a running mean for `window` episodes, then an
    /// exponential average; weights `base * (floor + 1 - s)`.
    #[test]
    fn the_curriculum_averages_success_and_weighs_failure() {
        let c = Curriculum {
            floor: 0.5,
            window: 2,
        };
        let mut s = Curriculum::start(2);
        assert_eq!(
            c.weights(&[1.0, 3.0], &s),
            vec![1.5, 4.5],
            "the fixed shares"
        );
        c.observe(&mut s, 0, true);
        assert_eq!(s.success, vec![1.0, 0.0]);
        c.observe(&mut s, 0, false);
        assert_eq!(s.success[0], 0.5, "mean of two");
        c.observe(&mut s, 0, false);
        assert_eq!(s.success[0], 0.25, "then rate 1/2");
        assert_eq!(s.episodes, vec![3, 0]);
        assert_eq!(c.weights(&[1.0, 3.0], &s), vec![1.25, 4.5]);
        assert!(c.check_state(&s, 2).is_ok());
        assert!(c
            .check_state(&s, 3)
            .unwrap_err()
            .contains("holds 2 success rates and 2 episode counts"));
        s.success[1] = 1.5;
        assert!(c.check_state(&s, 2).is_err());
    }

    #[test]
    fn a_curriculum_is_refused_where_it_cannot_work_naming_the_field() {
        let two = |c| WorldMix {
            name: "m".into(),
            entries: vec![
                entry("a", 1.0, SimConfig::for_scenario(ScenarioKind::B)),
                entry("b", 1.0, SimConfig::for_scenario(ScenarioKind::B)),
            ],
            curriculum: Some(c),
        };
        let ok = Curriculum {
            floor: 0.25,
            window: 200,
        };
        two(ok).validate().unwrap();
        for (c, field) in [
            (Curriculum { floor: 0.0, ..ok }, "curriculum.floor"),
            (
                Curriculum {
                    floor: f64::NAN,
                    ..ok
                },
                "curriculum.floor",
            ),
            (Curriculum { window: 0, ..ok }, "curriculum.window"),
        ] {
            assert_eq!(two(c).validate().unwrap_err().field, field);
        }
        let mut one = WorldMix::single(SimConfig::for_scenario(ScenarioKind::B));
        one.curriculum = Some(ok);
        assert_eq!(one.validate().unwrap_err().field, "curriculum");
    }

    #[test]
    fn the_spec_bounds_positions_in_the_largest_world() {
        let mix = WorldMix {
            name: "m".into(),
            entries: vec![
                entry("a", 1.0, scaled(ScenarioKind::A)),
                entry("city", 1.0, scaled(ScenarioKind::City)),
            ],
            curriculum: None,
        };
        let city_half = mix.entries[1].sim.half_size();
        let reach = (city_half / 40.0).ceil() as u32;
        assert!(reach > 1);
        assert_eq!(mix.spec(ObsMode::Absolute).position_reach, reach);
    }
}
