//! The one episode-stepping core: an environment with its stream of episode seeds, its
//! running return, and the rule for starting the next episode. The vector env, the
//! learner's rollouts, evaluation, traces and the Python vector env all step through
//! [`Slot::step`], so an episode is scored and restarted the same way everywhere.
//!
//! # Auto-reset modes (Gymnasium's names)
//! * [`AutoReset::SameStep`]: the step that ends an episode also starts the next one;
//!   the observation written is the new episode's first, and the ended episode's last
//!   observation goes to `final_obs`. The learner uses this: one stored transition per
//!   env per step.
//! * [`AutoReset::NextStep`]: the ending step writes the episode's last observation; the
//!   slot's *next* call ignores its action, starts the next episode and reports a step
//!   with reward 0, both flags false and [`SlotStep::reset`] set. Gymnasium's default.
//! * [`AutoReset::Never`]: the episode just ends (evaluation, traces). Stepping a slot
//!   whose episode ended keeps scoring its final pose, as [`UavEnv::step`] does.
//!
//! # Seeds
//! A slot draws each new episode's seed from its own generator as `next_u64() >> 1`, so
//! training seeds are below [`TRAIN_SEED_LIMIT`]; evaluation uses seeds at or above it.

use crate::config::SimConfig;
use crate::env::{ObsMode, Outcome, Pose, RewardComponents, UavEnv};
use crate::mixture::{pick, WorldMix};
use crate::rng::SimRng;
use rand::{RngCore, SeedableRng};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Every episode seed a [`Slot`] draws is below this; evaluation seeds are not.
pub const TRAIN_SEED_LIMIT: u64 = 1 << 63;

/// What happens when an episode ends (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AutoReset {
    /// The ending step starts the next episode (final observation kept aside).
    #[default]
    SameStep,
    /// The call after the ending step starts the next episode.
    NextStep,
    /// Episodes are not restarted.
    Never,
}

/// What one [`Slot::step`] call did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlotStep {
    /// Eq. 25's reward (0 for a NEXT_STEP reset call).
    pub reward: f32,
    /// Its components.
    pub components: RewardComponents,
    /// Success or collision on this step.
    pub terminated: bool,
    /// Step limit reached on this step.
    pub truncated: bool,
    /// How the episode stands after this step.
    pub outcome: Outcome,
    /// Seed of the episode this step belonged to.
    pub episode_seed: u64,
    /// Steps taken in that episode, this one included.
    pub episode_steps: u32,
    /// Sum of that episode's rewards so far: its return when it ended on this step.
    pub episode_return: f32,
    /// Distance flown in that episode so far, metres: its path length when it ended.
    pub episode_path: f32,
    /// A new episode started in this call: under SAME_STEP after an ending step (the
    /// other fields describe the ended step), under NEXT_STEP instead of a step (the
    /// action was ignored and the other fields describe the new episode's start).
    pub reset: bool,
    /// The world of the episode the other fields describe: its index in the slot's
    /// [`WorldMix`] (0 for a slot of one world).
    pub world: u16,
}

impl SlotStep {
    /// Whether the episode ended on this step.
    pub fn ended(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// An environment, its episode-seed stream and its running totals.
///
/// A slot of a [`WorldMix`] holds one environment per world and flies, in each
/// episode, the one its seed picks ([`crate::mixture::pick`]).
#[derive(Clone, Debug)]
pub struct Slot {
    /// One env per world of the mixture (one for a single world).
    envs: Vec<UavEnv>,
    /// Which of `envs` flies the running episode.
    active: usize,
    /// The mixture's running weight sums (empty for a single world: nothing drawn).
    cumulative: Arc<[f64]>,
    seeds: SimRng,
    ret: f32,
    path: f32,
    /// NEXT_STEP: the episode ended and the next call starts a new one.
    pending_reset: bool,
    /// Whether the weights were set apart from the mixture's ([`Slot::set_cumulative`]):
    /// then a snapshot names the running episode's world.
    reweighted: bool,
}

/// The state of a [`Slot`] that, with its config, determines its future (checkpoints).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlotSnapshot {
    /// The episode-seed generator.
    pub seeds: SimRng,
    /// Seed of the running episode.
    pub episode_seed: u64,
    /// Steps taken in it.
    pub steps: u32,
    /// Current pose.
    pub pose: Pose,
    /// Return so far.
    pub ret: f32,
    /// Distance flown so far.
    #[serde(default)]
    pub path: f32,
    /// Whether a NEXT_STEP reset is pending.
    #[serde(default)]
    pub pending_reset: bool,
    /// Altitude and climb speed `[z, v_z]` in a space world (absent in the plane).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub altitude: Option<[f32; 2]>,
    /// The episode's map so far, in a world with a map observation (`[map]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<crate::map::MapSnapshot>,
    /// The guide's own map so far, in a world with a guide observation (`[guide]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guide: Option<crate::map::MapSnapshot>,
    /// The running episode's world in the mixture, once the weights have moved (a
    /// curriculum): under other weights its seed may pick another. Absent, and not
    /// written, otherwise: the seed picks it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<u16>,
}

impl Slot {
    /// A slot of a validated `cfg` whose seed stream is `seeds`, in the first episode
    /// the stream draws.
    pub fn new(cfg: &SimConfig, mut seeds: SimRng) -> Self {
        let first = seeds.next_u64() >> 1;
        Self::of_envs(vec![UavEnv::new(cfg, first)], Arc::from([]), seeds)
    }

    /// A slot of a validated, feasible `mix` whose seed stream is `seeds`, in the first
    /// episode the stream draws (flying the world that episode's seed picks).
    pub fn new_mixed(mix: &WorldMix, mut seeds: SimRng) -> Self {
        let first = seeds.next_u64() >> 1;
        Self::mixed_in(mix, first, seeds)
    }

    /// A slot in the episode of `episode_seed` (evaluation, traces); its stream, used only
    /// if it auto-resets, is seeded from the same number.
    pub fn with_episode(cfg: &SimConfig, episode_seed: u64) -> Self {
        Self::of_envs(
            vec![UavEnv::new(cfg, episode_seed)],
            Arc::from([]),
            SimRng::seed_from_u64(episode_seed),
        )
    }

    /// [`Slot::with_episode`] in a mixture: the episode of `episode_seed` in the world
    /// the seed picks.
    pub fn with_mixed_episode(mix: &WorldMix, episode_seed: u64) -> Self {
        Self::mixed_in(mix, episode_seed, SimRng::seed_from_u64(episode_seed))
    }

    fn mixed_in(mix: &WorldMix, episode_seed: u64, seeds: SimRng) -> Self {
        if mix.entries.len() == 1 {
            return Self::of_envs(
                vec![UavEnv::new(mix.first(), episode_seed)],
                Arc::from([]),
                seeds,
            );
        }
        let cumulative: Arc<[f64]> = mix.cumulative_weights().into();
        let active = pick(&cumulative, episode_seed);
        // The other worlds wait in their own first episode until a seed picks them.
        let envs = mix
            .entries
            .iter()
            .map(|e| UavEnv::new(&e.sim, episode_seed))
            .collect();
        let mut slot = Self::of_envs(envs, cumulative, seeds);
        slot.active = active;
        slot
    }

    fn of_envs(envs: Vec<UavEnv>, cumulative: Arc<[f64]>, seeds: SimRng) -> Self {
        Self {
            envs,
            active: 0,
            cumulative,
            seeds,
            ret: 0.0,
            path: 0.0,
            pending_reset: false,
            reweighted: false,
        }
    }

    /// The worlds this slot can fly (1 for a single world).
    pub fn worlds(&self) -> usize {
        self.envs.len()
    }

    /// Draws new episodes' worlds by the running weight sums `cumulative` (one per
    /// world); the running episode keeps its world. Ignored by a slot of one world.
    pub fn set_cumulative(&mut self, cumulative: Arc<[f64]>) {
        if self.envs.len() > 1 {
            debug_assert_eq!(cumulative.len(), self.envs.len());
            self.cumulative = cumulative;
            self.reweighted = true;
        }
    }

    /// The world `snap`'s running episode flies: the one it names, else its seed's.
    fn world_of(&self, snap: &SlotSnapshot) -> usize {
        snap.world
            .map_or_else(|| pick(&self.cumulative, snap.episode_seed), usize::from)
    }

    /// The config of the world `snap`'s running episode flies.
    ///
    /// # Panics
    /// If `snap` names a world the slot does not have ([`Slot::check_snapshot`] first).
    pub fn config_of(&self, snap: &SlotSnapshot) -> &SimConfig {
        self.envs[self.world_of(snap)].config()
    }

    /// The environment of the running episode.
    pub fn env(&self) -> &UavEnv {
        &self.envs[self.active]
    }

    fn env_mut(&mut self) -> &mut UavEnv {
        &mut self.envs[self.active]
    }

    /// The index, in the slot's mixture, of the running episode's world (0 for one world).
    pub fn world(&self) -> usize {
        self.active
    }

    /// The config of the world that episode `episode_seed` flies in this slot.
    pub fn config_for(&self, episode_seed: u64) -> &SimConfig {
        self.envs[pick(&self.cumulative, episode_seed)].config()
    }

    /// Resets to `seed` in the world the seed picks.
    fn reset_env(&mut self, seed: u64) {
        self.active = pick(&self.cumulative, seed);
        self.env_mut().reset(seed);
    }

    /// Replaces the seed stream (Gymnasium's `reset(seed=...)`); the running episode is
    /// kept until the next [`Slot::start_next`].
    pub fn reseed(&mut self, seeds: SimRng) {
        self.seeds = seeds;
    }

    /// Starts the stream's next episode (or `episode_seed`) now; returns its seed.
    pub fn start_next(&mut self, episode_seed: Option<u64>) -> u64 {
        let seed = episode_seed.unwrap_or_else(|| self.seeds.next_u64() >> 1);
        self.reset_env(seed);
        self.ret = 0.0;
        self.path = 0.0;
        self.pending_reset = false;
        seed
    }

    /// Steps the episode with `action`, writing the observation in `mode` to `obs` and,
    /// when a SAME_STEP reset happens, the ended episode's last observation to
    /// `final_obs` (untouched otherwise). Both hold one observation.
    pub fn step(
        &mut self,
        action: &[f32],
        autoreset: AutoReset,
        mode: ObsMode,
        obs: &mut [f32],
        final_obs: &mut [f32],
    ) -> SlotStep {
        if self.pending_reset {
            let seed = self.start_next(None);
            self.env().observe(mode, obs);
            return SlotStep {
                episode_seed: seed,
                reset: true,
                world: self.active as u16,
                ..SlotStep::default()
            };
        }
        let info = self.env_mut().step(action);
        self.ret += info.reward;
        self.path += info.moved;
        let mut out = SlotStep {
            reward: info.reward,
            components: info.components,
            terminated: info.terminated,
            truncated: info.truncated,
            outcome: info.outcome,
            episode_seed: self.env().episode_seed(),
            episode_steps: self.env().steps(),
            episode_return: self.ret,
            episode_path: self.path,
            reset: false,
            world: self.active as u16,
        };
        if out.ended() {
            match autoreset {
                AutoReset::SameStep => {
                    self.env().observe(mode, final_obs);
                    self.start_next(None);
                    out.reset = true;
                }
                AutoReset::NextStep => self.pending_reset = true,
                AutoReset::Never => {}
            }
        }
        self.env().observe(mode, obs);
        out
    }

    /// The state that determines this slot's future (see [`Slot::restore`]).
    pub fn snapshot(&self) -> SlotSnapshot {
        SlotSnapshot {
            seeds: self.seeds.clone(),
            episode_seed: self.env().episode_seed(),
            steps: self.env().steps(),
            pose: self.env().pose(),
            ret: self.ret,
            path: self.path,
            pending_reset: self.pending_reset,
            altitude: self.env().altitude().map(|(z, vz)| [z, vz]),
            map: self.env().map().map(|m| m.snapshot()),
            guide: self.env().guide().map(|g| g.map().snapshot()),
            world: self.reweighted.then_some(self.active as u16),
        }
    }

    /// Whether [`Slot::restore`] can take `snap`: a world it names is one of the slot's,
    /// and its map (and guide's map) is one exactly where the episode's world has a map
    /// (guide) observation, of that world's size, in hex digits; else why not.
    pub fn check_snapshot(&self, snap: &SlotSnapshot) -> Result<(), String> {
        let world = self.world_of(snap);
        if world >= self.envs.len() {
            return Err(format!(
                "world {world}, in a slot of {} worlds",
                self.envs.len()
            ));
        }
        let env = &self.envs[world];
        match (env.map(), &snap.map) {
            (None, None) => Ok(()),
            (Some(_), None) => Err("no map, in a world with a map observation ([map])".into()),
            (None, Some(_)) => Err("a map, in a world without a map observation ([map])".into()),
            (Some(m), Some(s)) => m.clone().restore(s),
        }?;
        match (env.guide(), &snap.guide) {
            (None, None) => Ok(()),
            (Some(_), None) => Err("no guide's map, in a world with a guide ([guide])".into()),
            (None, Some(_)) => Err("a guide's map, in a world without a guide ([guide])".into()),
            (Some(g), Some(s)) => g.map().clone().restore(s),
        }
    }

    /// Puts the slot back in the state of `snap` (taken from a slot of the same config).
    ///
    /// # Panics
    /// If `snap`'s world or map does not fit (a snapshot of another config): check
    /// untrusted ones with [`Slot::check_snapshot`] first, as [`crate::VecEnv::restore`]
    /// does. A snapshot that names its world keeps naming it in later snapshots.
    pub fn restore(&mut self, snap: &SlotSnapshot) {
        self.seeds = snap.seeds.clone();
        self.ret = snap.ret;
        self.path = snap.path;
        self.pending_reset = snap.pending_reset;
        self.reweighted |= snap.world.is_some();
        self.active = self.world_of(snap);
        self.env_mut().reset(snap.episode_seed);
        let env = self.env_mut();
        env.restore_progress(snap.pose, snap.steps);
        if let Some([z, vz]) = snap.altitude {
            env.restore_altitude(z, vz);
        }
        if let Some(map) = &snap.map {
            env.restore_map(map)
                .unwrap_or_else(|e| panic!("Slot::restore: the snapshot's map: {e}"));
        }
        if let Some(guide) = &snap.guide {
            env.restore_guide(guide)
                .unwrap_or_else(|e| panic!("Slot::restore: the snapshot's guide: {e}"));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ScenarioKind;

    fn straight_until_end(mode: AutoReset) -> (Slot, Vec<SlotStep>) {
        let cfg = SimConfig::for_scenario(ScenarioKind::A);
        let mut slot = Slot::new(&cfg, SimRng::seed_from_u64(3));
        let (mut obs, mut fin) = (vec![0.0; 64], vec![7.0; 64]);
        let mut steps = Vec::new();
        loop {
            let s = slot.step(&[1.0, 0.0], mode, ObsMode::Relative, &mut obs, &mut fin);
            steps.push(s);
            if s.ended() {
                break;
            }
        }
        (slot, steps)
    }

    #[test]
    fn same_step_restarts_at_once_and_keeps_the_final_observation() {
        let (slot, steps) = straight_until_end(AutoReset::SameStep);
        let last = steps.last().unwrap();
        assert!(last.reset && last.ended());
        assert_eq!(slot.env().steps(), 0);
        assert_ne!(slot.env().episode_seed(), last.episode_seed);
        let total: f32 = steps.iter().map(|s| s.reward).sum();
        assert!((last.episode_return - total).abs() < 1e-6);
    }

    #[test]
    fn next_step_restarts_on_the_following_call_ignoring_its_action() {
        let (mut slot, steps) = straight_until_end(AutoReset::NextStep);
        let last = steps.last().unwrap();
        assert!(!last.reset && slot.env().steps() == last.episode_steps);
        let (mut obs, mut fin) = (vec![0.0; 64], vec![0.0; 64]);
        let s = slot.step(
            &[f32::NAN, 9.0],
            AutoReset::NextStep,
            ObsMode::Relative,
            &mut obs,
            &mut fin,
        );
        assert!(s.reset && !s.ended() && s.reward == 0.0);
        assert_eq!(
            (slot.env().steps(), s.episode_seed),
            (0, slot.env().episode_seed())
        );
        assert_eq!(
            &obs[60..],
            &[0.0, 0.0, 0.0, 0.0],
            "DRPAR starts at its own origin"
        );
    }

    #[test]
    fn never_leaves_the_episode_ended() {
        let (slot, steps) = straight_until_end(AutoReset::Never);
        assert!(!steps.last().unwrap().reset);
        assert_eq!(slot.env().steps(), steps.last().unwrap().episode_steps);
    }

    #[test]
    fn training_seeds_stay_below_the_limit() {
        let cfg = SimConfig::for_scenario(ScenarioKind::A);
        let mut slot = Slot::new(&cfg, SimRng::seed_from_u64(1));
        for _ in 0..100 {
            assert!(slot.start_next(None) < TRAIN_SEED_LIMIT);
        }
    }
}
