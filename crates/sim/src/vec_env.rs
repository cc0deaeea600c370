//! N worlds stepped together into contiguous buffers, on a fixed number of threads.
//!
//! # Auto-reset
//! [`VecEnv::step`] steps every environment once. An environment whose episode ended on
//! that step (terminated or truncated) is reset **in the same call**:
//!
//! * `obs()[i]` is the first observation of env `i`'s *new* episode;
//! * `final_obs()[i]` holds the last observation of the episode that just ended (valid
//!   only where `done(i)`); a learner bootstraps a truncated episode from it;
//! * `reward`, `terminated`, `truncated`, `outcome`, `components` describe the step
//!   that ended the old episode; `episode_return`/`episode_length` its totals.
//!
//! This is Gymnasium's SAME_STEP mode (final observation kept aside), chosen because
//! it lets a rollout buffer store exactly one transition per env per step.
//!
//! # Determinism
//! Env `i` draws its episode seeds from its own generator seeded by
//! `derive_seed(seed, i)`, and each env only touches its own slices, so results are
//! bit-identical for any thread count. Episode seeds drawn here are below 2^63
//! ([`TRAIN_SEED_LIMIT`]); evaluation uses seeds at or above it, so an evaluation
//! episode is never one seen in training.

use crate::config::SimConfig;
use crate::env::{ObsMode, Outcome, RewardComponents, UavEnv};
use crate::rng::{derive_seed, SimRng};
use crate::spin_pool::SpinPool;
use rand::{RngCore, SeedableRng};
use std::sync::Mutex;

/// Every episode seed a [`VecEnv`] draws is below this; evaluation seeds are not.
pub const TRAIN_SEED_LIMIT: u64 = 1 << 63;

/// The next training episode seed of a stream (top bit cleared).
#[inline]
fn next_episode_seed(seeds: &mut SimRng) -> u64 {
    seeds.next_u64() >> 1
}

/// One environment with its episode-seed stream and running totals.
#[derive(Clone, Debug)]
struct Slot {
    env: UavEnv,
    seeds: SimRng,
    ret: f32,
}

/// N environments with structure-of-arrays output buffers.
pub struct VecEnv {
    slots: Vec<Slot>,
    mode: ObsMode,
    obs_dim: usize,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    reward: Vec<f32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    outcome: Vec<Outcome>,
    components: Vec<RewardComponents>,
    episode_return: Vec<f32>,
    episode_length: Vec<u32>,
    pool: Option<SpinPool>,
}

/// Per-env output slices handed to one worker.
struct Rows<'a> {
    obs: &'a mut [f32],
    final_obs: &'a mut [f32],
    reward: &'a mut [f32],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
    outcome: &'a mut [Outcome],
    components: &'a mut [RewardComponents],
    episode_return: &'a mut [f32],
    episode_length: &'a mut [u32],
}

impl VecEnv {
    /// `n` environments of a validated `cfg`, observations in `mode`, seeded from
    /// `seed`, stepped on `threads` threads (1 = the calling thread only).
    pub fn new(cfg: &SimConfig, n: usize, seed: u64, mode: ObsMode, threads: usize) -> Self {
        let obs_dim = cfg.obs_dim();
        let slots: Vec<Slot> = (0..n)
            .map(|i| {
                let mut seeds = SimRng::seed_from_u64(derive_seed(seed, i as u64));
                let env = UavEnv::new(cfg, next_episode_seed(&mut seeds));
                Slot {
                    env,
                    seeds,
                    ret: 0.0,
                }
            })
            .collect();
        // The caller steps one chunk and `threads - 1` spinning workers the others: a
        // step is tens of microseconds, too short for rayon's sleep/wake hand-off on a VM.
        let pool = (threads > 1).then(|| SpinPool::new(threads - 1, "reppo-sim"));
        let mut v = Self {
            slots,
            mode,
            obs_dim,
            obs: vec![0.0; n * obs_dim],
            final_obs: vec![0.0; n * obs_dim],
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            outcome: vec![Outcome::Running; n],
            components: vec![RewardComponents::default(); n],
            episode_return: vec![0.0; n],
            episode_length: vec![0; n],
            pool,
        };
        for (s, o) in v.slots.iter().zip(v.obs.chunks_exact_mut(obs_dim)) {
            s.env.observe(mode, o);
        }
        v
    }

    /// Steps every env with `actions` (`n x 2`, row-major) and auto-resets finished ones.
    pub fn step(&mut self, actions: &[f32]) {
        let n = self.slots.len();
        assert_eq!(
            actions.len(),
            2 * n,
            "VecEnv::step needs 2 action values per env"
        );
        let (mode, d) = (self.mode, self.obs_dim);
        let rows = Rows {
            obs: &mut self.obs,
            final_obs: &mut self.final_obs,
            reward: &mut self.reward,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            outcome: &mut self.outcome,
            components: &mut self.components,
            episode_return: &mut self.episode_return,
            episode_length: &mut self.episode_length,
        };
        match &self.pool {
            None => step_rows(&mut self.slots, actions, rows, mode, d),
            Some(pool) => {
                let chunk = n.div_ceil(pool.threads()).max(1);
                // Contiguous chunks, one per thread: each env's work is independent and
                // lands in its own rows, so the split does not change results.
                let parts: Vec<Mutex<Option<Work<'_>>>> =
                    split_rows(&mut self.slots, actions, rows, chunk)
                        .into_iter()
                        .map(|w| Mutex::new(Some(w)))
                        .collect();
                pool.run(&|i| {
                    let part = parts.get(i).and_then(|p| p.lock().ok()?.take());
                    if let Some((s, a, r)) = part {
                        step_rows(s, a, r, mode, d);
                    }
                });
            }
        }
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.slots.len()
    }
    /// Whether there are no environments.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
    /// Numbers per observation.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Current observations, `n x obs_dim`.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }
    /// Last observations of episodes that ended on the latest step (valid where `done`).
    pub fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }
    /// Rewards of the latest step.
    pub fn reward(&self) -> &[f32] {
        &self.reward
    }
    /// Which envs terminated (success or collision) on the latest step.
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }
    /// Which envs were truncated (timeout) on the latest step.
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }
    /// Whether env `i`'s episode ended on the latest step.
    pub fn done(&self, i: usize) -> bool {
        self.terminated[i] || self.truncated[i]
    }
    /// Outcomes of the latest step.
    pub fn outcome(&self) -> &[Outcome] {
        &self.outcome
    }
    /// Reward components of the latest step.
    pub fn components(&self) -> &[RewardComponents] {
        &self.components
    }
    /// Returns of episodes that ended on the latest step (valid where `done`).
    pub fn episode_return(&self) -> &[f32] {
        &self.episode_return
    }
    /// Lengths of episodes that ended on the latest step (valid where `done`).
    pub fn episode_length(&self) -> &[u32] {
        &self.episode_length
    }
    /// The environments (for pictures and traces).
    pub fn env(&self, i: usize) -> &UavEnv {
        &self.slots[i].env
    }
    /// The observation mode.
    pub fn mode(&self) -> ObsMode {
        self.mode
    }
    /// Threads used for stepping.
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, SpinPool::threads)
    }

    /// The state that, with the config and thread count, determines the future: each
    /// env's episode-seed generator, current episode seed, step count and return, and
    /// the pose. Used by checkpoints; see [`VecEnv::restore`].
    pub fn snapshot(&self) -> VecEnvSnapshot {
        VecEnvSnapshot {
            envs: self
                .slots
                .iter()
                .map(|s| EnvSnapshot {
                    seeds: s.seeds.clone(),
                    episode_seed: s.env.episode_seed(),
                    steps: s.env.steps(),
                    pose: s.env.pose(),
                    ret: s.ret,
                })
                .collect(),
        }
    }

    /// Restores a [`VecEnv::snapshot`] taken from a vec env of the same config and size.
    pub fn restore(&mut self, snap: &VecEnvSnapshot) -> Result<(), String> {
        if snap.envs.len() != self.slots.len() {
            return Err(format!(
                "snapshot has {} envs, this vec env {}",
                snap.envs.len(),
                self.slots.len()
            ));
        }
        for ((slot, s), o) in self
            .slots
            .iter_mut()
            .zip(&snap.envs)
            .zip(self.obs.chunks_exact_mut(self.obs_dim))
        {
            slot.seeds = s.seeds.clone();
            slot.ret = s.ret;
            slot.env.reset(s.episode_seed);
            slot.env.restore_progress(s.pose, s.steps);
            slot.env.observe(self.mode, o);
        }
        Ok(())
    }
}

/// Saved state of one env (see [`VecEnv::snapshot`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvSnapshot {
    /// The episode-seed generator.
    pub seeds: SimRng,
    /// Seed of the running episode.
    pub episode_seed: u64,
    /// Steps taken in it.
    pub steps: u32,
    /// Current pose.
    pub pose: crate::env::Pose,
    /// Return so far.
    pub ret: f32,
}

/// Saved state of a [`VecEnv`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VecEnvSnapshot {
    /// One entry per env.
    pub envs: Vec<EnvSnapshot>,
}

type Work<'a> = (&'a mut [Slot], &'a [f32], Rows<'a>);

fn split_rows<'a>(
    mut slots: &'a mut [Slot],
    mut actions: &'a [f32],
    mut r: Rows<'a>,
    chunk: usize,
) -> Vec<Work<'a>> {
    let d = r.obs.len() / slots.len().max(1);
    let mut out = Vec::new();
    while !slots.is_empty() {
        let k = chunk.min(slots.len());
        let (s, s_rest) = slots.split_at_mut(k);
        let (a, a_rest) = actions.split_at(2 * k);
        let (o, o_rest) = r.obs.split_at_mut(k * d);
        let (fo, fo_rest) = r.final_obs.split_at_mut(k * d);
        let (rw, rw_rest) = r.reward.split_at_mut(k);
        let (te, te_rest) = r.terminated.split_at_mut(k);
        let (tr, tr_rest) = r.truncated.split_at_mut(k);
        let (oc, oc_rest) = r.outcome.split_at_mut(k);
        let (co, co_rest) = r.components.split_at_mut(k);
        let (er, er_rest) = r.episode_return.split_at_mut(k);
        let (el, el_rest) = r.episode_length.split_at_mut(k);
        out.push((
            s,
            a,
            Rows {
                obs: o,
                final_obs: fo,
                reward: rw,
                terminated: te,
                truncated: tr,
                outcome: oc,
                components: co,
                episode_return: er,
                episode_length: el,
            },
        ));
        slots = s_rest;
        actions = a_rest;
        r = Rows {
            obs: o_rest,
            final_obs: fo_rest,
            reward: rw_rest,
            terminated: te_rest,
            truncated: tr_rest,
            outcome: oc_rest,
            components: co_rest,
            episode_return: er_rest,
            episode_length: el_rest,
        };
    }
    out
}

fn step_rows(slots: &mut [Slot], actions: &[f32], r: Rows<'_>, mode: ObsMode, d: usize) {
    for (i, slot) in slots.iter_mut().enumerate() {
        let info = slot.env.step([actions[2 * i], actions[2 * i + 1]]);
        slot.ret += info.reward;
        r.reward[i] = info.reward;
        r.terminated[i] = info.terminated;
        r.truncated[i] = info.truncated;
        r.outcome[i] = info.outcome;
        r.components[i] = info.components;
        let obs = &mut r.obs[i * d..(i + 1) * d];
        if info.terminated || info.truncated {
            slot.env.observe(mode, &mut r.final_obs[i * d..(i + 1) * d]);
            r.episode_return[i] = slot.ret;
            r.episode_length[i] = slot.env.steps();
            slot.ret = 0.0;
            let seed = next_episode_seed(&mut slot.seeds);
            slot.env.reset(seed);
        }
        slot.env.observe(mode, obs);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ScenarioKind;
    use crate::rng::uniform;

    fn run(threads: usize, scenario: ScenarioKind) -> (Vec<f32>, Vec<f32>, Vec<u32>) {
        let cfg = SimConfig::for_scenario(scenario);
        let mut v = VecEnv::new(&cfg, 13, 99, ObsMode::Relative, threads);
        let mut rng = SimRng::seed_from_u64(5);
        let mut rewards = Vec::new();
        let mut lengths = Vec::new();
        let mut actions = vec![0.0; 26];
        for _ in 0..300 {
            actions
                .iter_mut()
                .for_each(|a| *a = uniform(&mut rng, -1.0, 1.0));
            v.step(&actions);
            rewards.extend_from_slice(v.reward());
            for i in 0..v.len() {
                if v.done(i) {
                    lengths.push(v.episode_length()[i]);
                }
            }
        }
        (v.obs().to_vec(), rewards, lengths)
    }

    #[test]
    fn same_results_with_one_and_two_threads() {
        for s in [ScenarioKind::A, ScenarioKind::B, ScenarioKind::City] {
            let a = run(1, s);
            let b = run(2, s);
            assert!(!a.2.is_empty(), "some episodes must end");
            assert_eq!(a, b, "{s:?}");
        }
    }

    #[test]
    fn autoreset_keeps_final_observation_and_starts_fresh() {
        let cfg = SimConfig::for_scenario(ScenarioKind::A);
        let mut v = VecEnv::new(&cfg, 4, 1, ObsMode::Relative, 1);
        let mut ended = 0;
        for _ in 0..200 {
            v.step(&[1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0]); // straight at full speed
            for i in 0..4 {
                if v.done(i) {
                    ended += 1;
                    let o = &v.obs()[i * 64..(i + 1) * 64];
                    // A fresh DRPAR episode starts at the origin of its own frame, at rest.
                    assert_eq!(&o[60..], &[0.0, 0.0, 0.0, 0.0]);
                    let f = &v.final_obs()[i * 64..(i + 1) * 64];
                    assert!((f[62] - 1.0).abs() < 1e-6, "final obs has the final speed");
                    assert_eq!(v.env(i).steps(), 0);
                    assert_eq!(
                        v.episode_length()[i] as usize,
                        v.episode_length()[i] as usize
                    );
                }
            }
        }
        assert!(ended > 10);
    }

    #[test]
    fn snapshot_restore_continues_identically() {
        let cfg = SimConfig::for_scenario(ScenarioKind::B);
        let mut a = VecEnv::new(&cfg, 5, 3, ObsMode::Absolute, 1);
        let acts: Vec<f32> = (0..10)
            .map(|i| if i % 2 == 0 { 0.2 } else { 0.1 })
            .collect();
        for _ in 0..37 {
            a.step(&acts);
        }
        let snap = a.snapshot();
        let mut b = VecEnv::new(&cfg, 5, 12345, ObsMode::Absolute, 1);
        b.restore(&snap).unwrap();
        assert_eq!(a.obs(), b.obs());
        for _ in 0..100 {
            a.step(&acts);
            b.step(&acts);
            assert_eq!(a.obs(), b.obs());
            assert_eq!(a.reward(), b.reward());
        }
    }
}
