//! N worlds stepped together into contiguous buffers, on a fixed number of threads.
//!
//! Each env is a [`Slot`] (the one episode-stepping core, see [`crate::episode`]); a
//! step writes every env's observation into one `n x obs_dim` buffer (what the network
//! reads) and its [`SlotStep`] into one `n`-long buffer. The auto-reset mode is the
//! slots' ([`AutoReset::SameStep`] by default: after a step, `obs()[i]` is the first
//! observation of env `i`'s new episode and `final_obs()[i]` the last of the one that
//! ended, valid where `steps()[i].reset`).
//!
//! # Determinism
//! Env `i` draws its episode seeds from its own generator seeded by
//! `derive_seed(seed, i)`, and each env only touches its own rows, so results are
//! bit-identical for any thread count.

use crate::config::SimConfig;
use crate::env::{ObsMode, UavEnv};
use crate::episode::{AutoReset, Slot, SlotSnapshot, SlotStep};
use crate::mixture::WorldMix;
use crate::rng::{derive_seed, SimRng};
use crate::spec::EnvSpec;
use rand::SeedableRng;
use reppo_pool::Pool;

pub use crate::episode::TRAIN_SEED_LIMIT;

/// The most environments one vector env may hold (a bound on what a config can ask for:
/// a B env is about 4 KB, so this is at most a few hundred MB).
pub const MAX_ENVS: usize = 65_536;

/// Parts per pool thread in a step: more than one, so a thread that the operating
/// system does not schedule leaves its share to the others; few, since each claim of a
/// part is a contended atomic increment.
const PARTS_PER_THREAD: usize = 2;

/// N environments with structure-of-arrays output buffers.
pub struct VecEnv {
    slots: Vec<Slot>,
    spec: EnvSpec,
    autoreset: AutoReset,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    steps: Vec<SlotStep>,
    pool: Pool,
}

/// Why a vector env could not be built or restored.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum VecEnvError {
    /// Zero or too many environments.
    #[error("a vector env holds 1 to {MAX_ENVS} environments, not {0}")]
    EnvCount(usize),
    /// A snapshot of another size.
    #[error("the snapshot holds {snapshot} envs, this vector env {envs}")]
    SnapshotSize {
        /// Envs in the snapshot.
        snapshot: usize,
        /// Envs here.
        envs: usize,
    },
    /// A snapshot whose env is past the episode's step limit.
    #[error("env {env} of the snapshot has taken {steps} steps, beyond the limit of {limit}")]
    SnapshotSteps {
        /// Env index.
        env: usize,
        /// Its step count.
        steps: u32,
        /// The config's `episode.max_steps`.
        limit: u32,
    },
    /// A snapshot with a non-finite number.
    #[error("env {0} of the snapshot has a non-finite pose or return")]
    SnapshotNotFinite(usize),
    /// A snapshot whose map does not fit the env's world (`[map]`, `[guide]`).
    #[error("env {env} of the snapshot holds {reason}")]
    SnapshotMap {
        /// Env index.
        env: usize,
        /// What does not fit.
        reason: String,
    },
    /// A snapshot whose running episode's world is not one of the mixture's.
    #[error("env {env} of the snapshot flies world {world}; the mixture has {worlds}")]
    SnapshotWorld {
        /// Env index.
        env: usize,
        /// The snapshot's world.
        world: usize,
        /// The mixture's worlds.
        worlds: usize,
    },
    /// Weights that cannot be a mixture's ([`VecEnv::set_weights`]).
    #[error("mixture weights: {0}")]
    Weights(String),
}

impl VecEnv {
    /// `n` environments of a validated `cfg`, observations in `mode`, seeded from
    /// `seed`, stepped on `threads` threads (the calling thread included; never more than
    /// the machine's cores).
    pub fn new(
        cfg: &SimConfig,
        n: usize,
        seed: u64,
        mode: ObsMode,
        threads: usize,
    ) -> Result<Self, VecEnvError> {
        Self::of_slots(n, seed, cfg.spec(mode), threads, |seeds| {
            Slot::new(cfg, seeds)
        })
    }

    /// `n` environments of a validated, feasible mixture `mix` (each episode in the
    /// world its seed picks, [`crate::mixture`]), otherwise as [`VecEnv::new`]. A
    /// mixture of one world steps exactly as [`VecEnv::new`] of its config.
    pub fn new_mixed(
        mix: &WorldMix,
        n: usize,
        seed: u64,
        mode: ObsMode,
        threads: usize,
    ) -> Result<Self, VecEnvError> {
        Self::of_slots(n, seed, mix.spec(mode), threads, |seeds| {
            Slot::new_mixed(mix, seeds)
        })
    }

    fn of_slots(
        n: usize,
        seed: u64,
        spec: EnvSpec,
        threads: usize,
        slot: impl Fn(SimRng) -> Slot,
    ) -> Result<Self, VecEnvError> {
        if n == 0 || n > MAX_ENVS {
            return Err(VecEnvError::EnvCount(n));
        }
        let slots: Vec<Slot> = (0..n)
            .map(|i| slot(SimRng::seed_from_u64(derive_seed(seed, i as u64))))
            .collect();
        let d = spec.obs_dim();
        let mut v = Self {
            slots,
            spec,
            autoreset: AutoReset::SameStep,
            obs: vec![0.0; n * d],
            final_obs: vec![0.0; n * d],
            steps: vec![SlotStep::default(); n],
            pool: Pool::new(threads, "reppo-env"),
        };
        v.observe_all();
        Ok(v)
    }

    /// The same vector env with another auto-reset mode.
    pub fn with_autoreset(mut self, autoreset: AutoReset) -> Self {
        self.autoreset = autoreset;
        self
    }

    fn observe_all(&mut self) {
        let (d, mode) = (self.spec.obs_dim(), self.spec.obs_mode);
        for (s, o) in self.slots.iter().zip(self.obs.chunks_exact_mut(d)) {
            s.env().observe(mode, o);
        }
    }

    /// Steps every env with `actions` (`n x action_dim`, row-major).
    ///
    /// # Panics
    /// If `actions` is not `n x action_dim` long (check against [`VecEnv::spec`]).
    pub fn step(&mut self, actions: &[f32]) {
        let (n, a, d) = (self.slots.len(), self.spec.action_dim, self.spec.obs_dim());
        assert_eq!(
            actions.len(),
            a * n,
            "VecEnv::step needs {a} action values per env"
        );
        let (mode, autoreset) = (self.spec.obs_mode, self.autoreset);
        let k = n.div_ceil(PARTS_PER_THREAD * self.pool.threads()).max(1);
        let parts: Vec<_> = self
            .slots
            .chunks_mut(k)
            .zip(actions.chunks(k * a))
            .zip(self.obs.chunks_mut(k * d))
            .zip(self.final_obs.chunks_mut(k * d))
            .zip(self.steps.chunks_mut(k))
            .collect();
        let step_part = |_: usize, ((((slots, acts), obs), fin), out): Part<'_>| {
            for (i, slot) in slots.iter_mut().enumerate() {
                out[i] = slot.step(
                    &acts[i * a..(i + 1) * a],
                    autoreset,
                    mode,
                    &mut obs[i * d..(i + 1) * d],
                    &mut fin[i * d..(i + 1) * d],
                );
            }
        };
        if self.pool.threads() == 1 {
            parts.into_iter().for_each(|p| step_part(0, p));
        } else {
            self.pool.for_each(parts, step_part);
        }
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.slots.len()
    }
    /// Whether there are no environments (never: construction needs at least one).
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
    /// The observation and action contract.
    pub fn spec(&self) -> EnvSpec {
        self.spec
    }
    /// The auto-reset mode.
    pub fn autoreset(&self) -> AutoReset {
        self.autoreset
    }
    /// Current observations, `n x obs_dim`.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }
    /// Last observations of episodes that ended on the latest step under SAME_STEP
    /// (valid where `steps()[i].reset`).
    pub fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }
    /// What the latest step did, per env.
    pub fn steps(&self) -> &[SlotStep] {
        &self.steps
    }
    /// Whether env `i`'s episode ended on the latest step.
    pub fn done(&self, i: usize) -> bool {
        self.steps[i].ended()
    }
    /// Env `i` (for pictures and traces): the one flying its running episode.
    pub fn env(&self, i: usize) -> &UavEnv {
        self.slots[i].env()
    }
    /// The index, in the mixture, of env `i`'s running episode's world (0 for one world).
    pub fn world(&self, i: usize) -> usize {
        self.slots[i].world()
    }
    /// Threads used for stepping.
    pub fn threads(&self) -> usize {
        self.pool.threads()
    }
    /// The pool that steps the envs, for other per-step work of the same loop (the
    /// learner's rollout inference): its workers are awake between steps, and its tuner
    /// already measures jobs of this size on this machine.
    pub fn pool(&self) -> &Pool {
        &self.pool
    }

    /// Replaces env `i`'s episode-seed stream with the one of `stream_seed`
    /// (`SimRng::seed_from_u64(stream_seed)`); see [`VecEnv::start_next`].
    pub fn reseed(&mut self, i: usize, stream_seed: u64) {
        self.slots[i].reseed(SimRng::seed_from_u64(stream_seed));
    }

    /// Starts env `i`'s next episode now (the stream's next seed) and writes its first
    /// observation; returns the episode's seed.
    pub fn start_next(&mut self, i: usize) -> u64 {
        let d = self.spec.obs_dim();
        let seed = self.slots[i].start_next(None);
        self.steps[i] = SlotStep {
            episode_seed: seed,
            world: self.slots[i].world() as u16,
            ..SlotStep::default()
        };
        self.slots[i]
            .env()
            .observe(self.spec.obs_mode, &mut self.obs[i * d..(i + 1) * d]);
        seed
    }

    /// The state that, with the config, determines the future: each env's episode-seed
    /// generator, current episode seed, step count, return and pose. Used by
    /// checkpoints; see [`VecEnv::restore`].
    pub fn snapshot(&self) -> VecEnvSnapshot {
        VecEnvSnapshot {
            envs: self.slots.iter().map(Slot::snapshot).collect(),
        }
    }

    /// Draws new episodes' worlds by `weights` (one per world of the mixture, positive)
    /// instead of the mixture's own: a curriculum ([`crate::Curriculum`]). Running
    /// episodes keep their worlds, and from now on snapshots name each one's world, so a
    /// restore does not re-draw it under other weights.
    pub fn set_weights(&mut self, weights: &[f64]) -> Result<(), VecEnvError> {
        let worlds = self.slots[0].worlds();
        if weights.len() != worlds || worlds < 2 {
            return Err(VecEnvError::Weights(format!(
                "{} weights for a mixture of {worlds} worlds",
                weights.len()
            )));
        }
        if !weights.iter().all(|w| w.is_finite() && *w > 0.0) {
            return Err(VecEnvError::Weights(format!(
                "{weights:?} are not all positive and finite"
            )));
        }
        let cumulative: std::sync::Arc<[f64]> = crate::mixture::cumulative(weights).into();
        for slot in &mut self.slots {
            slot.set_cumulative(cumulative.clone());
        }
        Ok(())
    }

    /// Restores a [`VecEnv::snapshot`] taken from a vector env of the same config and
    /// size; a snapshot that cannot be from one is an error and changes nothing.
    pub fn restore(&mut self, snap: &VecEnvSnapshot) -> Result<(), VecEnvError> {
        if snap.envs.len() != self.slots.len() {
            return Err(VecEnvError::SnapshotSize {
                snapshot: snap.envs.len(),
                envs: self.slots.len(),
            });
        }
        for (i, s) in snap.envs.iter().enumerate() {
            let worlds = self.slots[i].worlds();
            if let Some(w) = s.world.map(usize::from).filter(|&w| w >= worlds) {
                return Err(VecEnvError::SnapshotWorld {
                    env: i,
                    world: w,
                    worlds,
                });
            }
            let limit = self.slots[i].config_of(s).episode.max_steps;
            if s.steps > limit {
                return Err(VecEnvError::SnapshotSteps {
                    env: i,
                    steps: s.steps,
                    limit,
                });
            }
            let p = s.pose;
            if ![p.pos.x, p.pos.y, p.heading, p.speed, s.ret]
                .iter()
                .all(|v| v.is_finite())
            {
                return Err(VecEnvError::SnapshotNotFinite(i));
            }
            self.slots[i]
                .check_snapshot(s)
                .map_err(|reason| VecEnvError::SnapshotMap { env: i, reason })?;
        }
        for (slot, s) in self.slots.iter_mut().zip(&snap.envs) {
            slot.restore(s);
        }
        self.observe_all();
        Ok(())
    }
}

type Part<'a> = (
    (((&'a mut [Slot], &'a [f32]), &'a mut [f32]), &'a mut [f32]),
    &'a mut [SlotStep],
);

/// Saved state of a [`VecEnv`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VecEnvSnapshot {
    /// One entry per env.
    pub envs: Vec<SlotSnapshot>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ScenarioKind;
    use crate::rng::uniform;

    fn run(threads: usize, scenario: ScenarioKind) -> (Vec<f32>, Vec<f32>, Vec<u32>) {
        let cfg = SimConfig::for_scenario(scenario);
        let mut v = VecEnv::new(&cfg, 13, 99, ObsMode::Relative, threads).unwrap();
        let mut rng = SimRng::seed_from_u64(5);
        let mut rewards = Vec::new();
        let mut lengths = Vec::new();
        let mut actions = vec![0.0; 26];
        for _ in 0..300 {
            actions
                .iter_mut()
                .for_each(|a| *a = uniform(&mut rng, -1.0, 1.0));
            v.step(&actions);
            rewards.extend(v.steps().iter().map(|s| s.reward));
            for s in v.steps() {
                if s.ended() {
                    lengths.push(s.episode_steps);
                }
            }
        }
        (v.obs().to_vec(), rewards, lengths)
    }

    #[test]
    fn same_results_with_one_and_two_threads() {
        for s in [ScenarioKind::A, ScenarioKind::B, ScenarioKind::City] {
            let a = run(1, s);
            let b = {
                let cfg = SimConfig::for_scenario(s);
                let mut v = VecEnv::new(&cfg, 13, 99, ObsMode::Relative, 1).unwrap();
                v.pool = Pool::with_exact_threads(3, "t");
                let mut rng = SimRng::seed_from_u64(5);
                let (mut rewards, mut lengths, mut actions) =
                    (Vec::new(), Vec::new(), vec![0.0; 26]);
                for _ in 0..300 {
                    actions
                        .iter_mut()
                        .for_each(|a| *a = uniform(&mut rng, -1.0, 1.0));
                    v.step(&actions);
                    rewards.extend(v.steps().iter().map(|s| s.reward));
                    lengths.extend(
                        v.steps()
                            .iter()
                            .filter(|s| s.ended())
                            .map(|s| s.episode_steps),
                    );
                }
                (v.obs().to_vec(), rewards, lengths)
            };
            assert!(!a.2.is_empty(), "some episodes must end");
            assert_eq!(a, b, "{s:?}");
            assert_eq!(a, run(2, s), "{s:?}");
        }
    }

    #[test]
    fn autoreset_keeps_final_observation_and_starts_fresh() {
        let cfg = SimConfig::for_scenario(ScenarioKind::A);
        let mut v = VecEnv::new(&cfg, 4, 1, ObsMode::Relative, 1).unwrap();
        let mut ended = 0;
        for _ in 0..200 {
            v.step(&[1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0]); // straight at full speed
            for i in 0..4 {
                if v.done(i) {
                    ended += 1;
                    assert!(v.steps()[i].reset);
                    let o = &v.obs()[i * 64..(i + 1) * 64];
                    // A fresh DRPAR episode starts at the origin of its own frame, at rest.
                    assert_eq!(&o[60..], &[0.0, 0.0, 0.0, 0.0]);
                    let f = &v.final_obs()[i * 64..(i + 1) * 64];
                    assert!((f[62] - 1.0).abs() < 1e-6, "final obs has the final speed");
                    assert_eq!(v.env(i).steps(), 0);
                }
            }
        }
        assert!(ended > 10);
    }

    #[test]
    fn snapshot_restore_continues_identically() {
        let cfg = SimConfig::for_scenario(ScenarioKind::B);
        let mut a = VecEnv::new(&cfg, 5, 3, ObsMode::Absolute, 1).unwrap();
        let acts: Vec<f32> = (0..10)
            .map(|i| if i % 2 == 0 { 0.2 } else { 0.1 })
            .collect();
        for _ in 0..37 {
            a.step(&acts);
        }
        let snap = a.snapshot();
        let mut b = VecEnv::new(&cfg, 5, 12345, ObsMode::Absolute, 1).unwrap();
        b.restore(&snap).unwrap();
        assert_eq!(a.obs(), b.obs());
        for _ in 0..100 {
            a.step(&acts);
            b.step(&acts);
            assert_eq!(a.obs(), b.obs());
            assert_eq!(a.steps(), b.steps());
        }
    }

    #[test]
    fn bad_sizes_and_snapshots_are_errors() {
        let cfg = SimConfig::for_scenario(ScenarioKind::A);
        assert!(matches!(
            VecEnv::new(&cfg, 0, 1, ObsMode::Absolute, 1),
            Err(VecEnvError::EnvCount(0))
        ));
        assert!(VecEnv::new(&cfg, MAX_ENVS + 1, 1, ObsMode::Absolute, 1).is_err());
        let mut v = VecEnv::new(&cfg, 3, 1, ObsMode::Absolute, 1).unwrap();
        let mut snap = v.snapshot();
        snap.envs.pop();
        assert!(matches!(
            v.restore(&snap),
            Err(VecEnvError::SnapshotSize { .. })
        ));
        let mut snap = v.snapshot();
        snap.envs[1].steps = 5000;
        assert!(matches!(
            v.restore(&snap),
            Err(VecEnvError::SnapshotSteps { env: 1, .. })
        ));
        let mut snap = v.snapshot();
        snap.envs[2].ret = f32::NAN;
        assert!(matches!(
            v.restore(&snap),
            Err(VecEnvError::SnapshotNotFinite(2))
        ));
    }
}
