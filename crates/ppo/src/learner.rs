//! The learner, top to bottom as CleanRL writes it: collect a rollout, compute GAE, run
//! epochs of minibatch updates over recurrent sequence chunks. It owns the network, the
//! optimiser, the environments and the generators, and nothing else: no files (the run
//! lifecycle, `reppo_run::Run`, writes what an update returns), no pictures.
//!
//! Its whole state is [`Learner::state`] plus the network and the optimiser, so a
//! learner rebuilt with [`Learner::restore`] continues bit-identically.

use crate::config::{Precision, TrainConfig};
use crate::loss::{loss_and_grad, LossCoefs, LossSums, Minibatch};
use crate::metrics::{EpisodeRecord, UpdateMetrics};
use crate::novelty::EpisodicNovelty;
use crate::phases::{timed, PhaseTimes};
use crate::rollout::RolloutBuffer;
use rand::{Rng, SeedableRng};
use reppo_nn::{
    clip_factor, grad_norm, ActorCritic, Adam, DiagGaussian, NetError, SeqCache, StepWorkspace,
};
use reppo_sim::{
    derive_seed, ConfigError, Curriculum, CurriculumState, EnvSpec, Outcome, Pool, SimRng,
    SpecMismatch, VecEnv, VecEnvError, VecEnvSnapshot,
};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// How long the learner's idle workers poll before they park: longer than a minibatch's
/// serial tail (gradient sum, clipping, Adam: about 1 ms), so the worker is awake for the
/// next minibatch's shards instead of waking later than they take (BENCHMARKS.md,
/// 2026-12-21). The pool's tuner counts that polling, so it stops sharing where polling
/// slows the caller.
const LEARN_SPIN: Duration = Duration::from_millis(3);

/// Elements per pool part in a minibatch's gradient sum and Adam step (a few tens of
/// microseconds each; a network of fewer parameters runs them on the caller alone).
const TAIL_RANGE: usize = 16_384;

/// Fewest envs per block of a rollout's inference step shared by the pool ([`infer_rows`]).
const INFER_ROWS: usize = 8;

/// The learner's state besides the network and the optimiser (checkpointed as JSON;
/// unknown keys are refused).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerState {
    /// Env steps taken.
    pub global_step: u64,
    /// Updates done.
    pub update: u64,
    /// The learner's generator (action sampling, minibatch order).
    pub rng: SimRng,
    /// Every env's state.
    pub envs: VecEnvSnapshot,
    /// Whether each env's next observation starts an episode.
    pub starts: Vec<bool>,
    /// Running sums of the paper's three reward terms (avoidance, step, navigation) of
    /// each env's current episode.
    pub components: Vec<[f64; 3]>,
    /// Running sums of the progressive term of each env's current episode; absent when
    /// every sum is zero (always, unless the reward set has `P`), so checkpoints of other
    /// runs are byte for byte what they were before the term was logged. A checkpoint
    /// without it resumes with zero sums.
    #[serde(default, skip_serializing_if = "all_zero")]
    pub progress: Vec<f64>,
    /// Episodes finished so far.
    pub episodes: u64,
    /// Every env's novelty counts of its current episode (`ppo.novelty_coef`; absent
    /// when the bonus is off).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub novelty: Vec<crate::novelty::SavedCounts>,
    /// The same over 3D cells (`ppo.novelty_cell_height`; absent otherwise, so
    /// checkpoints of every other run are unchanged).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub novelty3: Vec<crate::novelty::SavedCounts3>,
    /// The curriculum's running success per world (a mixture with `[curriculum]`;
    /// absent otherwise, so checkpoints of every other run are unchanged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curriculum: Option<CurriculumState>,
}

fn all_zero(v: &[f64]) -> bool {
    v.iter().all(|x| *x == 0.0)
}

/// Why a learner could not be built, restored or updated.
#[derive(Debug, thiserror::Error)]
pub enum LearnerError {
    /// An invalid configuration value.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The network cannot be built.
    #[error("building the network: {0}")]
    Net(#[from] NetError),
    /// The network or a state does not fit the world's contract.
    #[error(transparent)]
    Spec(#[from] SpecMismatch),
    /// The environments cannot be built or restored.
    #[error("environments: {0}")]
    Envs(#[from] VecEnvError),
    /// A saved state that cannot belong to this configuration.
    #[error("saved learner state does not fit the config: {0}")]
    State(String),
    /// A NaN or infinity in the loss, gradients, weights or optimiser.
    #[error("non-finite {what} at update {update} (step {step}); training stopped")]
    NonFinite {
        /// What was not finite.
        what: &'static str,
        /// The update that failed (1-based).
        update: u64,
        /// Env steps taken.
        step: u64,
    },
}

/// What one [`Learner::update`] produced.
#[derive(Clone, Debug)]
pub struct Update {
    /// The `metrics.csv` row.
    pub metrics: UpdateMetrics,
    /// The training episodes that finished during its rollout, in order.
    pub episodes: Vec<EpisodeRecord>,
}

/// A PPO learner in progress.
pub struct Learner {
    cfg: TrainConfig,
    spec: EnvSpec,
    model: ActorCritic<f32>,
    adam: Adam<f32>,
    envs: VecEnv,
    pool: Pool,
    rng: SimRng,
    h: Vec<f32>,
    starts: Vec<bool>,
    /// Running sums of each reward term ([`reppo_sim::REWARD_TERMS`]) of each env's
    /// current episode.
    components: Vec<[f64; 4]>,
    novelty: EpisodicNovelty,
    buf: RolloutBuffer,
    global_step: u64,
    update: u64,
    episodes: u64,
    shards: Vec<Shard>,
    times: PhaseTimes,
    /// Whether the epochs' products run in bf16 (`ppo.precision = "bf16"` on a CPU that
    /// has it and not forced off, [`reppo_nn::bf16::available`]).
    bf16: bool,
    /// A mixture's curriculum and its running success per world ([`Curriculum`]).
    curriculum: Option<(Curriculum, CurriculumState)>,
}

impl Learner {
    /// A fresh learner: the network initialised from the seed, the environments at the
    /// start of their first episodes.
    pub fn new(cfg: TrainConfig) -> Result<Self, LearnerError> {
        cfg.validate()?;
        let model = ActorCritic::<f32>::new(&cfg.net_config(), derive_seed(cfg.seed, 100))?;
        let mut adam = Adam::<f32>::new(model.num_params(), cfg.ppo.learning_rate);
        adam.eps = cfg.ppo.adam_eps;
        Self::assemble(cfg, model, adam)
    }

    /// A fresh learner whose network starts from `model` (another run's weights,
    /// `TrainConfig::init_from`) instead of the seed's initialisation: the optimiser,
    /// the environments, the generators and the step count are those of
    /// [`Learner::new`]. `model` must be the network `cfg` describes.
    pub fn with_weights(cfg: TrainConfig, model: ActorCritic<f32>) -> Result<Self, LearnerError> {
        cfg.validate()?;
        if model.config() != &cfg.net_config() {
            return Err(LearnerError::State(
                "the network differs from the one the config describes".into(),
            ));
        }
        let mut adam = Adam::<f32>::new(model.num_params(), cfg.ppo.learning_rate);
        adam.eps = cfg.ppo.adam_eps;
        Self::assemble(cfg, model, adam)
    }

    fn assemble(
        cfg: TrainConfig,
        model: ActorCritic<f32>,
        adam: Adam<f32>,
    ) -> Result<Self, LearnerError> {
        let spec = cfg.env_spec();
        check_net_fits(&spec, model.config())?;
        if adam.m.len() != model.num_params() || adam.v.len() != model.num_params() {
            return Err(LearnerError::State(format!(
                "the optimiser holds {} moments for {} parameters",
                adam.m.len(),
                model.num_params()
            )));
        }
        let p = &cfg.ppo;
        let n = p.num_envs;
        let env_seed = derive_seed(cfg.seed, 200);
        let envs = match &cfg.worlds {
            Some(mix) => VecEnv::new_mixed(mix, n, env_seed, spec.obs_mode, cfg.threads)?,
            None => VecEnv::new(&cfg.sim, n, env_seed, spec.obs_mode, cfg.threads)?,
        };
        let curriculum = cfg.worlds.as_ref().and_then(|m| {
            m.curriculum
                .map(|c| (c, Curriculum::start(m.entries.len())))
        });
        let hsz = model.hidden_size();
        let buf = RolloutBuffer::new(p.num_steps, n, spec, hsz, p.seq_len);
        let np = model.num_params();
        Self {
            rng: SimRng::seed_from_u64(derive_seed(cfg.seed, 300)),
            h: vec![0.0; n * hsz],
            starts: vec![true; n],
            components: vec![[0.0; 4]; n],
            novelty: EpisodicNovelty::new(n, p.novelty_coef, p.novelty_cell, p.novelty_cell_height),
            buf,
            global_step: 0,
            update: 0,
            episodes: 0,
            pool: Pool::new(cfg.threads, "reppo-learn").with_spin(LEARN_SPIN),
            shards: (0..p.grad_shards).map(|_| Shard::new(np)).collect(),
            times: PhaseTimes::default(),
            bf16: cfg.ppo.precision == Precision::Bf16 && reppo_nn::bf16::available(),
            curriculum,
            spec,
            model,
            adam,
            envs,
            cfg,
        }
        .with_curriculum_weights()
    }

    /// Sets the envs' weights from the curriculum's state (nothing without one).
    fn with_curriculum_weights(mut self) -> Result<Self, LearnerError> {
        self.reweigh()?;
        Ok(self)
    }

    fn reweigh(&mut self) -> Result<(), LearnerError> {
        if let (Some((c, state)), Some(mix)) = (&self.curriculum, &self.cfg.worlds) {
            self.envs.set_weights(&c.weights(&mix.weights(), state))?;
        }
        Ok(())
    }

    /// The weights new episodes' worlds are drawn by, as shares (a mixture's; empty for
    /// one world).
    pub fn world_shares(&self) -> Vec<f64> {
        let Some(mix) = &self.cfg.worlds else {
            return Vec::new();
        };
        let w = match &self.curriculum {
            Some((c, state)) => c.weights(&mix.weights(), state),
            None => mix.weights(),
        };
        let total: f64 = w.iter().sum();
        w.iter().map(|x| x / total).collect()
    }

    /// A learner continuing from a saved state: `model`, `adam`, `state` and the GRU
    /// states `hidden` (`[num_envs, hidden]`, empty for a memoryless network) as
    /// [`Learner::state`] and friends returned them. Everything is checked against `cfg`.
    pub fn restore(
        cfg: TrainConfig,
        model: ActorCritic<f32>,
        adam: Adam<f32>,
        state: LearnerState,
        hidden: Vec<f32>,
    ) -> Result<Self, LearnerError> {
        cfg.validate()?;
        let n = cfg.ppo.num_envs;
        let bad = |what: String| Err(LearnerError::State(what));
        if model.config() != &cfg.net_config() {
            return bad("the network differs from the one the config describes".into());
        }
        let progress_given = !state.progress.is_empty();
        if state.starts.len() != n
            || state.components.len() != n
            || (progress_given && state.progress.len() != n)
        {
            return bad(format!(
                "it holds {} envs' episode flags and {} envs' reward sums, the config {n} envs",
                state.starts.len(),
                state.components.len()
            ));
        }
        if hidden.len() != n * model.hidden_size() {
            return bad(format!(
                "it holds {} GRU state numbers, the config needs {n} x {}",
                hidden.len(),
                model.hidden_size()
            ));
        }
        let per = cfg.steps_per_update();
        if state.update > cfg.total_updates() || state.global_step != state.update * per {
            return bad(format!(
                "step {} at update {} is not a point of a {}-update run of {per} steps each",
                state.global_step,
                state.update,
                cfg.total_updates()
            ));
        }
        if !hidden.iter().all(|x| x.is_finite())
            || !state.components.iter().flatten().all(|x| x.is_finite())
            || !state.progress.iter().all(|x| x.is_finite())
        {
            return bad("a GRU state or reward sum is not finite".into());
        }
        let mut l = Self::assemble(cfg, model, adam)?;
        l.envs.restore(&state.envs)?;
        l.rng = state.rng;
        l.starts = state.starts;
        l.components = (0..n)
            .map(|i| {
                let [a, s, nav] = state.components[i];
                [a, s, nav, state.progress.get(i).copied().unwrap_or(0.0)]
            })
            .collect();
        l.novelty
            .load(&state.novelty, &state.novelty3)
            .map_err(LearnerError::State)?;
        match (&mut l.curriculum, state.curriculum) {
            (None, None) => {}
            (Some((c, mine)), Some(saved)) => {
                c.check_state(&saved, mine.success.len())
                    .map_err(LearnerError::State)?;
                *mine = saved;
            }
            (Some(_), None) => {
                return bad("no curriculum state, in a run whose mixture has [curriculum]".into())
            }
            (None, Some(_)) => {
                return bad("a curriculum state, in a run whose mixture has no [curriculum]".into())
            }
        }
        l.reweigh()?;
        l.global_step = state.global_step;
        l.update = state.update;
        l.episodes = state.episodes;
        if !hidden.is_empty() {
            l.h = hidden;
        }
        Ok(l)
    }

    /// The state to save besides [`Learner::model`], [`Learner::adam`] and
    /// [`Learner::hidden`].
    pub fn state(&self) -> LearnerState {
        LearnerState {
            global_step: self.global_step,
            update: self.update,
            rng: self.rng.clone(),
            envs: self.envs.snapshot(),
            starts: self.starts.clone(),
            components: self.components.iter().map(|c| [c[0], c[1], c[2]]).collect(),
            progress: self.components.iter().map(|c| c[3]).collect(),
            episodes: self.episodes,
            novelty: self.novelty.save(),
            novelty3: self.novelty.save3(),
            curriculum: self.curriculum.as_ref().map(|(_, s)| s.clone()),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }
    /// The world's contract the network was checked against.
    pub fn spec(&self) -> EnvSpec {
        self.spec
    }
    /// The network.
    pub fn model(&self) -> &ActorCritic<f32> {
        &self.model
    }
    /// The optimiser.
    pub fn adam(&self) -> &Adam<f32> {
        &self.adam
    }
    /// The policy's GRU state per env (`[num_envs, hidden]`).
    pub fn hidden(&self) -> &[f32] {
        &self.h
    }
    /// Env steps so far.
    pub fn global_step(&self) -> u64 {
        self.global_step
    }
    /// The arithmetic the epochs' products use, in words: `f32`, or for
    /// `ppo.precision = "bf16"` what this machine gives ([`reppo_nn::bf16::describe`]).
    pub fn arithmetic(&self) -> &'static str {
        match self.cfg.ppo.precision {
            Precision::F32 => "f32",
            Precision::Bf16 => reppo_nn::bf16::describe(),
        }
    }
    /// Jobs of more than one part (gradient shards, their sum and Adam, in ranges) the
    /// learner's pool ran shared with its workers and on the calling thread alone
    /// (`Pool::job_modes` of `reppo-pool`).
    pub fn pool_job_modes(&self) -> (u64, u64) {
        self.pool.job_modes()
    }
    /// Threads actually used (the config's, at most the machine's cores).
    pub fn threads(&self) -> usize {
        self.envs.threads().max(self.pool.threads())
    }
    /// Updates so far.
    pub fn updates_done(&self) -> u64 {
        self.update
    }
    /// Updates in the whole run.
    pub fn total_updates(&self) -> u64 {
        self.cfg.total_updates()
    }

    /// Wall time of each phase, summed over the updates this learner ran (not saved in
    /// checkpoints: a restored learner starts from zero).
    pub fn phase_times(&self) -> &PhaseTimes {
        &self.times
    }

    /// Whether every update of the run is done.
    pub fn finished(&self) -> bool {
        self.update >= self.total_updates()
    }

    /// Runs one update: a rollout, GAE, and the PPO epochs.
    pub fn update(&mut self) -> Result<Update, LearnerError> {
        let t0 = Instant::now();
        let start_step = self.global_step;
        let novelty = self
            .cfg
            .ppo
            .novelty_coef_at(self.update, self.total_updates());
        self.novelty.set_coef(novelty);
        // The phases are timed into a local copy (returned to `self.times` even when a
        // step fails), so each step below can borrow the learner whole.
        let mut times = std::mem::take(&mut self.times);
        let result = self.rollout_and_learn(&mut times);
        self.times = times;
        let (episodes, lr, mut metrics) = result?;
        if let Some((c, state)) = &mut self.curriculum {
            for e in &episodes {
                c.observe(state, e.world as usize, e.outcome == Outcome::Success);
            }
        }
        self.reweigh()?;
        self.update += 1;
        metrics.update = self.update;
        metrics.global_step = self.global_step;
        metrics.learning_rate = lr;
        metrics.sps = (self.global_step - start_step) as f64 / t0.elapsed().as_secs_f64();
        metrics.explained_variance = explained_variance(&self.buf.values, &self.buf.returns);
        metrics.summarise_episodes(&episodes);
        let worlds = self.cfg.worlds.as_ref().map_or(1, |m| m.entries.len());
        metrics.summarise_worlds(&episodes, worlds);
        if self.curriculum.is_some() {
            metrics.world_weights = self.world_shares();
        }
        self.times.updates += 1;
        Ok(Update { metrics, episodes })
    }

    /// The update's work: the rollout, GAE and the epochs; returns the finished episodes,
    /// the learning rate used and the epochs' metrics.
    fn rollout_and_learn(
        &mut self,
        times: &mut PhaseTimes,
    ) -> Result<(Vec<EpisodeRecord>, f64, UpdateMetrics), LearnerError> {
        // The rollout's only products are its inference steps.
        let products = reppo_nn::product_clock::totals();
        let episodes = self.collect_rollout(times)?;
        let products = reppo_nn::product_clock::totals() - products;
        times.inference_products += products.time;
        times.inference_product_flops += products.flops;
        let p = &self.cfg.ppo;
        timed(&mut times.gae, || {
            self.buf.compute_gae(p.gamma as f32, p.gae_lambda as f32)
        });
        let lr = p.learning_rate_at(self.update, self.total_updates());
        let ent = p.ent_coef_at(self.update, self.total_updates());
        let metrics = self.learn(lr, ent, times)?;
        Ok((episodes, lr, metrics))
    }

    fn non_finite(&self, what: &'static str) -> LearnerError {
        LearnerError::NonFinite {
            what,
            update: self.update + 1,
            step: self.global_step,
        }
    }

    /// Steps the envs for one rollout; returns the episodes that finished. Each step of
    /// the loop is one line, timed into its phase of `times` (the phases only measure).
    fn collect_rollout(
        &mut self,
        times: &mut PhaseTimes,
    ) -> Result<Vec<EpisodeRecord>, LearnerError> {
        let n = self.cfg.ppo.num_envs;
        let mut io = StepIo::new(
            n,
            self.spec.action_dim,
            self.model.hidden_size(),
            self.envs.threads(),
        );
        let mut finished = Vec::new();
        for s in 0..self.buf.t {
            let row = s * n;
            timed(&mut times.rollout_other, || self.record_observation(s));
            timed(&mut times.rollout_inference, || {
                infer_rows(
                    self.envs.pool(),
                    &self.model,
                    self.envs.obs(),
                    &mut self.h,
                    &mut io.mean,
                    &mut io.value,
                    &mut io.workspaces,
                )
            });
            timed(&mut times.rollout_other, || {
                self.sample_actions(row, &mut io)
            });
            timed(&mut times.env_step, || self.envs.step(&io.actions));
            self.global_step += n as u64;
            timed(&mut times.rollout_other, || self.record_rewards(row));
            timed(&mut times.rollout_inference, || {
                self.bootstrap_truncated(row, &mut io)
            });
            timed(&mut times.rollout_other, || self.add_novelty_bonus(row));
            timed(&mut times.rollout_other, || {
                self.finish_episodes(row, &mut finished)
            });
            if !io.value.iter().all(|v| v.is_finite()) {
                return Err(self.non_finite("value estimate"));
            }
        }
        // Value of the observation after the rollout, for GAE's last step.
        timed(&mut times.rollout_inference, || {
            self.reset_started_hidden();
            let mut h_next = self.h.clone();
            infer_rows(
                self.envs.pool(),
                &self.model,
                self.envs.obs(),
                &mut h_next,
                &mut io.mean,
                &mut io.value,
                &mut io.workspaces,
            );
            self.buf.last_value.copy_from_slice(&io.value);
        });
        Ok(finished)
    }

    /// Zeroes the hidden state of every env whose next observation starts an episode.
    fn reset_started_hidden(&mut self) {
        let hs = self.model.hidden_size();
        for (i, &start) in self.starts.iter().enumerate() {
            if start {
                self.h[i * hs..(i + 1) * hs].fill(0.0);
            }
        }
    }

    /// Rollout step `s`'s observations into the buffer: the hidden states at the start of
    /// a sequence chunk, the observations and which rows start an episode.
    fn record_observation(&mut self, s: usize) {
        let (n, d, hs) = (
            self.cfg.ppo.num_envs,
            self.spec.obs_dim(),
            self.model.hidden_size(),
        );
        self.reset_started_hidden();
        if s.is_multiple_of(self.buf.seq_len) {
            let c = s / self.buf.seq_len;
            self.buf.chunk_h[c * n * hs..(c + 1) * n * hs].copy_from_slice(&self.h);
        }
        let row = s * n;
        self.buf.obs[row * d..(row + n) * d].copy_from_slice(self.envs.obs());
        for i in 0..n {
            self.buf.starts[row + i] = if self.starts[i] { 1.0 } else { 0.0 };
        }
    }

    /// Samples every env's action from the policy's Gaussian and records it with its
    /// log-probability and the value estimate.
    fn sample_actions(&mut self, row: usize, io: &mut StepIo) {
        let a = self.spec.action_dim;
        let log_std = self.model.log_std();
        for i in 0..self.cfg.ppo.num_envs {
            let m = &io.mean[i * a..(i + 1) * a];
            let act = &mut io.actions[i * a..(i + 1) * a];
            DiagGaussian::sample(m, log_std, &mut self.rng, act);
            self.buf.logp[row + i] = DiagGaussian::log_prob(m, log_std, act);
            self.buf.values[row + i] = io.value[i];
        }
        self.buf.actions[row * a..(row + self.cfg.ppo.num_envs) * a].copy_from_slice(&io.actions);
    }

    /// The env's rewards into the buffer, and each term into its episode's running sums.
    fn record_rewards(&mut self, row: usize) {
        for (i, st) in self.envs.steps().iter().enumerate() {
            let (c, acc) = (st.components, &mut self.components[i]);
            acc[0] += c.avoidance as f64;
            acc[1] += c.step as f64;
            acc[2] += c.navigation as f64;
            acc[3] += c.progress as f64;
            self.buf.rewards[row + i] = st.reward;
        }
    }

    /// A truncated episode's cut-off future, bootstrapped from its final observation's
    /// value (with the hidden state that follows this step): `r += gamma V(final)`.
    fn bootstrap_truncated(&mut self, row: usize, io: &mut StepIo) {
        let (d, hs) = (self.spec.obs_dim(), self.model.hidden_size());
        let gamma = self.cfg.ppo.gamma as f32;
        for i in 0..self.cfg.ppo.num_envs {
            if !self.envs.steps()[i].truncated {
                continue;
            }
            io.h1.copy_from_slice(&self.h[i * hs..(i + 1) * hs]);
            self.model.step(
                &self.envs.final_obs()[i * d..(i + 1) * d],
                &mut io.h1,
                1,
                &mut io.m1,
                &mut io.v1,
                &mut io.workspace,
            );
            self.buf.rewards[row + i] += gamma * io.v1[0];
        }
    }

    /// The episodic novelty bonus (`ppo.novelty_coef`, a learning aid on the env's reward):
    /// each step's cell counted and rewarded; an ended episode's counts forgotten.
    fn add_novelty_bonus(&mut self, row: usize) {
        if !self.novelty.on() {
            return;
        }
        for i in 0..self.cfg.ppo.num_envs {
            if self.envs.steps()[i].ended() {
                self.novelty.end_episode(i);
            } else {
                let env = self.envs.env(i);
                let rel = env.pose().pos - env.start().pos;
                // The altitude above the start's (0 in the plane): the bands' frame.
                let up = match (env.altitude(), env.space_heights()) {
                    (Some((z, _)), Some((start_z, _))) => z - start_z,
                    _ => 0.0,
                };
                self.buf.rewards[row + i] += self.novelty.visit(i, [rel.x, rel.y, up]);
            }
        }
    }

    /// Done flags into the buffer; every ended episode's record, its sums restarted.
    fn finish_episodes(&mut self, row: usize, finished: &mut Vec<EpisodeRecord>) {
        for (i, st) in self.envs.steps().iter().enumerate() {
            let done = st.ended();
            self.buf.dones[row + i] = if done { 1.0 } else { 0.0 };
            if done {
                let acc = &mut self.components[i];
                finished.push(EpisodeRecord {
                    global_step: self.global_step,
                    env: i,
                    ret: st.episode_return as f64,
                    length: st.episode_steps,
                    outcome: st.outcome,
                    components: *acc,
                    world: st.world,
                });
                *acc = [0.0; 4];
                self.episodes += 1;
            }
            self.starts[i] = done;
        }
    }

    /// Epochs of minibatch updates over the rollout's sequence chunks: for each
    /// minibatch, the shards' gradients, their fixed-order sum, the clipped norm and Adam.
    fn learn(
        &mut self,
        lr: f64,
        ent: f64,
        times: &mut PhaseTimes,
    ) -> Result<UpdateMetrics, LearnerError> {
        let p = self.cfg.ppo.clone();
        let chunks = self.buf.chunks();
        let mut seqs: Vec<(usize, usize)> = (0..p.num_envs)
            .flat_map(|i| (0..chunks).map(move |c| (i, c)))
            .collect();
        let coefs = LossCoefs {
            clip: p.clip_coef,
            vf: p.vf_coef,
            ent,
        };
        let mut grads = vec![0.0f32; self.model.num_params()];
        let mut total = LossSums::default();
        let (mut norm_sum, mut steps) = (0.0f64, 0usize);
        self.adam.lr = lr;
        for _ in 0..p.update_epochs {
            timed(&mut times.gather, || shuffle(&mut seqs, &mut self.rng));
            for mb in seqs.chunks(p.seqs_per_minibatch) {
                let used = timed(&mut times.gather, || self.gather_shards(mb));
                let denom = mb.len() * self.buf.seq_len;
                let products = reppo_nn::product_clock::totals();
                timed(&mut times.shards, || {
                    self.shard_gradients(used, coefs, denom)
                });
                let products = reppo_nn::product_clock::totals() - products;
                times.shard_products += products.time;
                times.shard_product_flops += products.flops;
                timed(&mut times.reduce, || {
                    self.sum_shards(used, &mut grads, &mut total)
                });
                // The norm is one sum in index order (its bits fix the clipping); the
                // scaling is folded into Adam's pass, the same multiply per element.
                let (norm, scale) = timed(&mut times.clip, || {
                    let norm = grad_norm(&grads);
                    (norm, clip_factor(norm, p.max_grad_norm) as f32)
                });
                if !norm.is_finite() || !total.policy.is_finite() || !total.value.is_finite() {
                    return Err(self.non_finite("loss or gradient"));
                }
                norm_sum += norm;
                steps += 1;
                timed(&mut times.adam, || self.adam_step(&grads, scale));
                times.minibatches += 1;
            }
        }
        if !self.model.params().iter().all(|x| x.is_finite()) {
            return Err(self.non_finite("network weight"));
        }
        if !self
            .adam
            .m
            .iter()
            .chain(&self.adam.v)
            .all(|x| x.is_finite())
        {
            return Err(self.non_finite("optimiser moment"));
        }
        Ok(UpdateMetrics {
            policy_loss: total.policy / total.rows,
            value_loss: total.value / total.rows,
            entropy: DiagGaussian::entropy(self.model.log_std()) as f64,
            approx_kl: total.approx_kl / total.rows,
            clipfrac: total.clipped / total.rows,
            grad_norm: norm_sum / steps.max(1) as f64,
            ..Default::default()
        })
    }

    /// Minibatch `mb`'s sequences split into up to `ppo.grad_shards` shards, each copied
    /// out of the buffer with the minibatch's advantage moments; returns the shards used.
    fn gather_shards(&mut self, mb: &[(usize, usize)]) -> usize {
        let (adv_mean, adv_std) = if self.cfg.ppo.norm_adv {
            adv_moments(&self.buf, mb)
        } else {
            (0.0, 1.0)
        };
        let per = mb.len().div_ceil(self.cfg.ppo.grad_shards.min(mb.len()));
        for (j, part) in mb.chunks(per).enumerate() {
            gather(&self.buf, part, adv_mean, adv_std, &mut self.shards[j].mb);
        }
        mb.chunks(per).count()
    }

    /// Each shard's loss and gradient (the shards in parallel on the learner's pool; each
    /// divides by the whole minibatch's `denom` rows, so their sum is the minibatch's).
    fn shard_gradients(&mut self, used: usize, coefs: LossCoefs, denom: usize) {
        let model = &self.model;
        let bf16 = self.bf16;
        let work = |j: usize, s: &mut Shard| {
            s.grads.fill(0.0);
            let mut shard = || {
                loss_and_grad(
                    model,
                    &s.mb,
                    coefs,
                    denom,
                    j == 0,
                    &mut s.cache,
                    &mut s.grads,
                )
            };
            s.sums = if bf16 {
                // Each thread enters the scope for its own shard; the weights are
                // borrowed for it, so their packed copies stay valid.
                reppo_nn::bf16::with_bf16(model.params(), shard)
            } else {
                shard()
            };
        };
        let parts: Vec<&mut Shard> = self.shards[..used].iter_mut().collect();
        self.pool.for_each(parts, work);
    }

    /// The shards' gradients summed into `grads` and their loss sums into `total`, in
    /// shard order: ranges of elements are shared by the pool, but every element is
    /// summed in the same order, so the result depends neither on the thread count nor on
    /// the ranges.
    fn sum_shards(&mut self, used: usize, grads: &mut [f32], total: &mut LossSums) {
        let shards = &self.shards[..used];
        let parts: Vec<&[f32]> = shards.iter().map(|s| &s.grads[..]).collect();
        let ranges: Vec<&mut [f32]> = grads.chunks_mut(TAIL_RANGE).collect();
        self.pool.for_each(ranges, |i, g| {
            let lo = i * TAIL_RANGE;
            let hi = lo + g.len();
            g.copy_from_slice(&parts[0][lo..hi]);
            for x in &parts[1..] {
                g.iter_mut().zip(&x[lo..hi]).for_each(|(g, x)| *g += x);
            }
        });
        for s in shards {
            total.add(&s.sums);
        }
    }

    /// Adam with the clip factor `scale` folded in (ranges on the pool; the same bits as
    /// one piece), then the log-std clamp.
    fn adam_step(&mut self, grads: &[f32], scale: f32) {
        let step = self.adam.begin_step();
        let ranges: Vec<_> = self
            .model
            .params_mut()
            .chunks_mut(TAIL_RANGE)
            .zip(grads.chunks(TAIL_RANGE))
            .zip(
                self.adam
                    .m
                    .chunks_mut(TAIL_RANGE)
                    .zip(self.adam.v.chunks_mut(TAIL_RANGE)),
            )
            .collect();
        self.pool
            .for_each(ranges, |_, ((w, g), (m, v))| step.apply(w, g, scale, m, v));
        // A no-op in every run so far (log_std stays near 0); it keeps a run's
        // checkpoints inside what `checkpoint::load` accepts.
        self.model.clamp_log_std();
        if let Some(floor) = self.cfg.ppo.min_log_std {
            self.model.raise_log_std(floor as f32);
        }
    }
}

/// A rollout step's scratch: the policy's means and values for every env, the sampled
/// actions, per-thread inference workspaces, and one env's bootstrap step.
struct StepIo {
    mean: Vec<f32>,
    value: Vec<f32>,
    actions: Vec<f32>,
    workspaces: Vec<StepWorkspace<f32>>,
    workspace: StepWorkspace<f32>,
    h1: Vec<f32>,
    m1: Vec<f32>,
    v1: [f32; 1],
}

impl StepIo {
    /// Scratch for `n` envs of `a` action numbers and `hs` hidden-state numbers.
    fn new(n: usize, a: usize, hs: usize, threads: usize) -> Self {
        Self {
            mean: vec![0.0; n * a],
            value: vec![0.0; n],
            actions: vec![0.0; n * a],
            workspaces: (0..threads).map(|_| StepWorkspace::default()).collect(),
            workspace: StepWorkspace::default(),
            h1: vec![0.0; hs],
            m1: vec![0.0; a],
            v1: [0.0],
        }
    }
}

/// One gradient shard's minibatch, scratch and result.
struct Shard {
    mb: Minibatch<f32>,
    cache: SeqCache<f32>,
    grads: Vec<f32>,
    sums: LossSums,
}

impl Shard {
    fn new(np: usize) -> Self {
        Self {
            mb: Minibatch::default(),
            cache: SeqCache::default(),
            grads: vec![0.0; np],
            sums: LossSums::default(),
        }
    }
}

/// Fisher-Yates with the learner's generator.
fn shuffle<T>(v: &mut [T], rng: &mut SimRng) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}

/// Mean and standard deviation (Bessel-corrected, as `torch.std`) of the advantages of
/// a minibatch of chunks.
fn adv_moments(buf: &RolloutBuffer, seqs: &[(usize, usize)]) -> (f32, f32) {
    let mut vals = Vec::with_capacity(seqs.len() * buf.seq_len);
    for &(i, c) in seqs {
        for tt in 0..buf.seq_len {
            vals.push(buf.advantages[(c * buf.seq_len + tt) * buf.n + i] as f64);
        }
    }
    let m = vals.iter().sum::<f64>() / vals.len() as f64;
    let var = vals.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (vals.len().max(2) - 1) as f64;
    (m as f32, (var.sqrt() + 1e-8) as f32)
}

/// Copies the chunks `seqs` (env, chunk) out of the rollout into a time-major minibatch.
fn gather(
    buf: &RolloutBuffer,
    seqs: &[(usize, usize)],
    adv_mean: f32,
    adv_std: f32,
    mb: &mut Minibatch<f32>,
) {
    let (l, b, d, a, hs, n) = (
        buf.seq_len,
        seqs.len(),
        buf.obs_dim,
        buf.action_dim,
        buf.hidden,
        buf.n,
    );
    mb.t = l;
    mb.b = b;
    mb.obs.clear();
    mb.starts.clear();
    mb.actions.clear();
    mb.old_logp.clear();
    mb.advantages.clear();
    mb.returns.clear();
    mb.h0.clear();
    for &(i, c) in seqs {
        mb.h0
            .extend_from_slice(&buf.chunk_h[(c * n + i) * hs..(c * n + i + 1) * hs]);
    }
    for tt in 0..l {
        for &(i, c) in seqs {
            let row = (c * l + tt) * n + i;
            mb.obs.extend_from_slice(&buf.obs[row * d..(row + 1) * d]);
            mb.starts.push(buf.starts[row]);
            mb.actions
                .extend_from_slice(&buf.actions[row * a..(row + 1) * a]);
            mb.old_logp.push(buf.logp[row]);
            mb.advantages
                .push((buf.advantages[row] - adv_mean) / adv_std);
            mb.returns.push(buf.returns[row]);
        }
    }
}

/// `1 - Var(R - V) / Var(R)` (NaN when the returns do not vary).
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f64 {
    let n = values.len() as f64;
    let mr = returns.iter().map(|&r| r as f64).sum::<f64>() / n;
    let var_r = returns
        .iter()
        .map(|&r| (r as f64 - mr).powi(2))
        .sum::<f64>()
        / n;
    let diff: Vec<f64> = returns
        .iter()
        .zip(values)
        .map(|(&r, &v)| r as f64 - v as f64)
        .collect();
    let md = diff.iter().sum::<f64>() / n;
    let var_d = diff.iter().map(|d| (d - md).powi(2)).sum::<f64>() / n;
    if var_r == 0.0 {
        f64::NAN
    } else {
        1.0 - var_d / var_r
    }
}

/// Checks that a network reads and writes what the world observes and accepts.
pub fn check_net_fits(spec: &EnvSpec, net: &reppo_nn::NetConfig) -> Result<(), SpecMismatch> {
    let pairs = [
        (
            "ray readings width of the network",
            spec.ray_dim(),
            net.ray_dim,
        ),
        (
            "state (and map window) width of the network",
            spec.net_state_dim(),
            net.state_dim,
        ),
        (
            "action width of the network",
            spec.action_dim,
            net.action_dim,
        ),
    ];
    for (what, want, got) in pairs {
        if want != got {
            return Err(SpecMismatch {
                what: what.into(),
                expected: want.to_string(),
                got: got.to_string(),
            });
        }
    }
    // A network that names its map window (0: read with the state, as before the field
    // existed) must name the world's.
    if net.map_dim != 0 && net.map_dim != spec.map_dim() {
        return Err(SpecMismatch {
            what: "map window width of the network".into(),
            expected: spec.map_dim().to_string(),
            got: net.map_dim.to_string(),
        });
    }
    Ok(())
}

/// One inference step of the rollout for all envs, their rows split into one block per
/// thread of `pool` (each with its own workspace in `wss`): every row's arithmetic is the
/// same whatever rows it is computed with (`ActorCritic::step`'s rows are independent;
/// a test in `reppo-nn` holds it bit for bit), so the split changes no result, and the
/// rollout's inference no longer leaves the second core idle. `pool` is the env's: its
/// workers are the ones awake between steps (the learner's poll 3 ms after each job,
/// which under a competing process slowed the rollout when they ran these blocks). Its
/// tuner then times steps and inference blocks together; they alternate, so each of its
/// windows holds both in the same proportion whichever mode it tries.
fn infer_rows(
    pool: &Pool,
    model: &ActorCritic<f32>,
    obs: &[f32],
    h: &mut [f32],
    mean: &mut [f32],
    value: &mut [f32],
    wss: &mut [StepWorkspace<f32>],
) {
    let n = value.len();
    let (d, hs, a) = (model.obs_dim(), model.hidden_size(), model.action_dim());
    // Blocks of at least INFER_ROWS rows: fewer rows would cost more in smaller products
    // than the second core gives back.
    let blocks = wss.len().min(n / INFER_ROWS).max(1);
    let rows = n.div_ceil(blocks);
    // Cut row by row counts (not `chunks`, which refuses the zero width of a memoryless
    // body's state).
    let mut parts = Vec::with_capacity(blocks);
    let (mut obs, mut h, mut mean, mut value) = (obs, h, mean, value);
    for ws in wss.iter_mut() {
        let r = rows.min(value.len());
        if r == 0 {
            break;
        }
        let (o, o_rest) = obs.split_at(r * d);
        let (hh, h_rest) = h.split_at_mut(r * hs);
        let (m, m_rest) = mean.split_at_mut(r * a);
        let (v, v_rest) = value.split_at_mut(r);
        parts.push((((o, hh), (m, v)), ws));
        (obs, h, mean, value) = (o_rest, h_rest, m_rest, v_rest);
    }
    pool.for_each(parts, |_, (((obs, h), (mean, value)), ws)| {
        model.step(obs, h, value.len(), mean, value, ws);
    });
}
