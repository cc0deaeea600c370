//! The training loop, top to bottom as CleanRL writes it: collect a rollout, compute GAE,
//! run epochs of minibatch updates over recurrent sequence chunks, log, checkpoint.
//!
//! A run folder holds `config.toml` (the resolved [`TrainConfig`]), `metrics.csv` (one row
//! per update, CleanRL's metric names), `episodes.csv` (every finished episode) and
//! `checkpoints/` (`latest.safetensors`, plus `step_<N>.safetensors` snapshots when
//! configured). [`Trainer::resume`] continues from `latest.safetensors` and ends
//! bit-identical to an uninterrupted run.

use crate::checkpoint::{self, TrainerState};
use crate::config::TrainConfig;
use crate::io::write_atomic;
use crate::loss::{loss_and_grad, LossCoefs, LossSums, Minibatch};
use crate::rollout::RolloutBuffer;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use reppo_nn::{clip_grad_norm, ActorCritic, Adam, DiagGaussian, SeqCache, StepWorkspace};
use reppo_sim::{derive_seed, Outcome, SimRng, VecEnv};
use std::collections::VecDeque;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Columns of `metrics.csv`.
pub const METRICS_HEADER: &str = "global_step,update,charts/SPS,charts/learning_rate,losses/policy_loss,losses/value_loss,losses/entropy,losses/approx_kl,losses/clipfrac,losses/explained_variance,losses/grad_norm,charts/episodes,charts/episodic_return,charts/episodic_length,charts/success_rate,charts/timeout_rate,charts/collision_rate";
/// Columns of `episodes.csv`.
pub const EPISODES_HEADER: &str = "global_step,env,return,length,outcome,avoidance,step,navigation";

/// What one update measured (a `metrics.csv` row).
#[derive(Clone, Debug, Default)]
pub struct UpdateStats {
    /// Env steps so far.
    pub global_step: u64,
    /// Updates so far.
    pub update: u64,
    /// Updates in the whole run.
    pub total_updates: u64,
    /// Env steps per second over this update (rollout + learning).
    pub sps: f64,
    /// Learning rate used.
    pub learning_rate: f64,
    /// Mean clipped policy loss.
    pub policy_loss: f64,
    /// Mean value loss `0.5 (V - R)^2`.
    pub value_loss: f64,
    /// Entropy of the Gaussian policy.
    pub entropy: f64,
    /// Mean approximate KL.
    pub approx_kl: f64,
    /// Fraction of clipped ratios.
    pub clipfrac: f64,
    /// `1 - Var(R - V) / Var(R)` over the rollout.
    pub explained_variance: f64,
    /// Mean gradient norm before clipping.
    pub grad_norm: f64,
    /// Episodes finished in this update.
    pub episodes: u64,
    /// Their mean return (NaN if none).
    pub episodic_return: f64,
    /// Their mean length.
    pub episodic_length: f64,
    /// Their success fraction.
    pub success_rate: f64,
    /// Their timeout fraction.
    pub timeout_rate: f64,
    /// Their collision fraction.
    pub collision_rate: f64,
    /// Success fraction over the last 100 episodes (progress display).
    pub recent_success: f64,
    /// Mean return over the last 100 episodes (progress display).
    pub recent_return: f64,
}

/// Errors of training, each naming what went wrong.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// Bad configuration.
    #[error("{0}")]
    Config(String),
    /// A file or folder problem.
    #[error("{0}")]
    Io(String),
    /// A NaN or infinity in the loss, gradients or weights.
    #[error("non-finite {what} at update {update} (step {step}); training stopped, the last good checkpoint is {checkpoint}")]
    NonFinite {
        /// What was not finite.
        what: String,
        /// Update.
        update: u64,
        /// Global step.
        step: u64,
        /// Last good checkpoint path.
        checkpoint: String,
    },
}

fn io_err(e: impl std::fmt::Display) -> TrainError {
    TrainError::Io(e.to_string())
}

/// A training run in progress.
pub struct Trainer {
    cfg: TrainConfig,
    dir: PathBuf,
    model: ActorCritic<f32>,
    adam: Adam<f32>,
    venv: VecEnv,
    pool: Option<rayon::ThreadPool>,
    rng: SimRng,
    h: Vec<f32>,
    starts: Vec<bool>,
    components: Vec<[f64; 3]>,
    buf: RolloutBuffer,
    global_step: u64,
    update: u64,
    episodes: u64,
    recent: VecDeque<(bool, f64)>,
    metrics: File,
    episodes_csv: File,
}

impl Trainer {
    /// Starts a new run in `dir` (created if missing; refused if it already holds a run).
    pub fn new(cfg: TrainConfig, dir: &Path) -> Result<Self, TrainError> {
        cfg.validate().map_err(TrainError::Config)?;
        if dir.join("config.toml").exists() {
            return Err(TrainError::Io(format!(
                "{} already holds a run (config.toml exists): resume it with --resume {0} or choose another --out",
                dir.display()
            )));
        }
        std::fs::create_dir_all(dir.join("checkpoints"))
            .map_err(|e| io_err(format!("cannot create {}: {e}", dir.display())))?;
        write_atomic(&dir.join("config.toml"), cfg.to_toml().as_bytes()).map_err(io_err)?;
        let model = ActorCritic::<f32>::new(&cfg.net_config(), derive_seed(cfg.seed, 100))
            .map_err(|e| TrainError::Config(e.to_string()))?;
        let adam = Adam::<f32>::new(model.num_params(), cfg.ppo.learning_rate);
        let metrics = create_csv(&dir.join("metrics.csv"), METRICS_HEADER)?;
        let episodes_csv = create_csv(&dir.join("episodes.csv"), EPISODES_HEADER)?;
        Ok(Self::assemble(cfg, dir, model, adam, metrics, episodes_csv))
    }

    fn assemble(
        cfg: TrainConfig,
        dir: &Path,
        model: ActorCritic<f32>,
        adam: Adam<f32>,
        metrics: File,
        episodes_csv: File,
    ) -> Self {
        let p = &cfg.ppo;
        let n = p.num_envs;
        let venv = VecEnv::new(
            &cfg.sim,
            n,
            derive_seed(cfg.seed, 200),
            cfg.method.obs_mode(),
            cfg.threads,
        );
        let pool = (cfg.threads > 1).then(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(cfg.threads)
                .build()
                .expect("thread pool")
        });
        let hsz = model.hidden_size();
        let buf = RolloutBuffer::new(p.num_steps, n, venv.obs_dim(), hsz, p.seq_len);
        Self {
            rng: SimRng::seed_from_u64(derive_seed(cfg.seed, 300)),
            h: vec![0.0; n * hsz],
            starts: vec![true; n],
            components: vec![[0.0; 3]; n],
            buf,
            global_step: 0,
            update: 0,
            episodes: 0,
            recent: VecDeque::new(),
            dir: dir.to_path_buf(),
            model,
            adam,
            venv,
            pool,
            metrics,
            episodes_csv,
            cfg,
        }
    }

    /// Continues the run in `dir` from `checkpoints/latest.safetensors`. Rows of
    /// `metrics.csv` and `episodes.csv` written after that checkpoint are dropped, so the
    /// finished run is identical to one never interrupted.
    pub fn resume(dir: &Path) -> Result<Self, TrainError> {
        if !dir.is_dir() {
            return Err(TrainError::Io(format!(
                "run folder {} does not exist",
                dir.display()
            )));
        }
        let cfg_path = dir.join("config.toml");
        let text = std::fs::read_to_string(&cfg_path)
            .map_err(|e| io_err(format!("cannot read {}: {e}", cfg_path.display())))?;
        let cfg = TrainConfig::from_toml(&text)
            .map_err(|e| TrainError::Config(format!("{}: {e}", cfg_path.display())))?;
        let ckpt_path = dir.join("checkpoints").join("latest.safetensors");
        if !ckpt_path.exists() {
            // Killed before the first checkpoint: nothing to keep; start over in place.
            for f in ["metrics.csv", "episodes.csv"] {
                let _ = std::fs::remove_file(dir.join(f));
            }
            std::fs::remove_file(&cfg_path).map_err(io_err)?;
            return Trainer::new(cfg, dir);
        }
        let ck = checkpoint::load(&ckpt_path).map_err(TrainError::Io)?;
        if ck.config != cfg {
            return Err(TrainError::Config(format!(
                "{} does not match {}",
                ckpt_path.display(),
                cfg_path.display()
            )));
        }
        let state = ck.trainer.ok_or_else(|| {
            TrainError::Io(format!(
                "{} has no trainer state (a weights-only snapshot?)",
                ckpt_path.display()
            ))
        })?;
        let adam = ck.adam.ok_or_else(|| {
            TrainError::Io(format!("{} has no optimiser state", ckpt_path.display()))
        })?;
        let kept_eps = truncate_csv(
            &dir.join("episodes.csv"),
            EPISODES_HEADER,
            state.global_step,
        )?;
        truncate_csv(&dir.join("metrics.csv"), METRICS_HEADER, state.global_step)?;
        let metrics = append_csv(&dir.join("metrics.csv"))?;
        let episodes_csv = append_csv(&dir.join("episodes.csv"))?;
        let mut t = Self::assemble(cfg, dir, ck.model, adam, metrics, episodes_csv);
        t.venv
            .restore(&state.envs)
            .map_err(|e| TrainError::Io(format!("{}: {e}", ckpt_path.display())))?;
        t.rng = state.rng;
        t.starts = state.starts;
        t.components = state.components;
        t.global_step = state.global_step;
        t.update = state.update;
        t.episodes = state.episodes;
        t.h = if ck.hidden.is_empty() { t.h } else { ck.hidden };
        for (success, ret) in kept_eps.into_iter().rev().take(100).rev() {
            t.recent.push_back((success, ret));
        }
        Ok(t)
    }

    /// The run's configuration.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }
    /// The network.
    pub fn model(&self) -> &ActorCritic<f32> {
        &self.model
    }
    /// Env steps so far.
    pub fn global_step(&self) -> u64 {
        self.global_step
    }
    /// Updates in the whole run.
    pub fn total_updates(&self) -> u64 {
        let per = (self.cfg.ppo.num_envs * self.cfg.ppo.num_steps) as u64;
        self.cfg.total_steps.div_ceil(per)
    }
    /// The run folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Trains until `total_steps`, calling `on_update` after every update.
    pub fn run(&mut self, mut on_update: impl FnMut(&UpdateStats)) -> Result<(), TrainError> {
        let total = self.total_updates();
        while self.update < total {
            let stats = self.iterate()?;
            on_update(&stats);
        }
        Ok(())
    }

    /// Runs one update (rollout + learning), logs it and checkpoints when due.
    pub fn iterate(&mut self) -> Result<UpdateStats, TrainError> {
        let t0 = Instant::now();
        let start_step = self.global_step;
        let finished = self.collect_rollout()?;
        let p = self.cfg.ppo.clone();
        self.buf.compute_gae(p.gamma as f32, p.gae_lambda as f32);
        let lr = if p.anneal_lr {
            p.learning_rate * (1.0 - self.update as f64 / self.total_updates() as f64)
        } else {
            p.learning_rate
        };
        let mut stats = self.learn(lr)?;
        self.update += 1;
        stats.update = self.update;
        stats.total_updates = self.total_updates();
        stats.global_step = self.global_step;
        stats.learning_rate = lr;
        stats.sps = (self.global_step - start_step) as f64 / t0.elapsed().as_secs_f64();
        stats.explained_variance = explained_variance(&self.buf.values, &self.buf.returns);
        summarise_episodes(&finished, &mut stats);
        for &(success, ret, _, _) in &finished {
            self.recent.push_back((success, ret));
            if self.recent.len() > 100 {
                self.recent.pop_front();
            }
        }
        let k = self.recent.len().max(1) as f64;
        stats.recent_success = self.recent.iter().filter(|r| r.0).count() as f64 / k;
        stats.recent_return = self.recent.iter().map(|r| r.1).sum::<f64>() / k;
        writeln!(self.metrics, "{}", metrics_row(&stats)).map_err(io_err)?;
        self.metrics.flush().map_err(io_err)?;
        self.episodes_csv.flush().map_err(io_err)?;
        let last = self.update == self.total_updates();
        if self.update.is_multiple_of(self.cfg.checkpoint_every as u64) || last {
            self.save_latest()?;
        }
        // A snapshot for every multiple of `snapshot_every_steps` this update crossed,
        // named by that multiple (the model is the first one at or past it).
        let every = self.cfg.snapshot_every_steps;
        if let (Some(first), Some(last)) = (
            start_step.checked_div(every),
            self.global_step.checked_div(every),
        ) {
            for k in first + 1..=last {
                let path = self
                    .dir
                    .join("checkpoints")
                    .join(format!("step_{:09}.safetensors", k * every));
                checkpoint::save(&path, &self.cfg, &self.model, None, None).map_err(io_err)?;
            }
        }
        Ok(stats)
    }

    fn latest_path(&self) -> PathBuf {
        self.dir.join("checkpoints").join("latest.safetensors")
    }

    fn save_latest(&self) -> Result<(), TrainError> {
        let state = TrainerState {
            global_step: self.global_step,
            update: self.update,
            rng: self.rng.clone(),
            envs: self.venv.snapshot(),
            starts: self.starts.clone(),
            components: self.components.clone(),
            episodes: self.episodes,
        };
        checkpoint::save(
            &self.latest_path(),
            &self.cfg,
            &self.model,
            Some(&self.adam),
            Some((&state, &self.h)),
        )
        .map_err(io_err)
    }

    /// Steps the envs for one rollout; returns the episodes that finished
    /// `(success, return, length, outcome)`.
    fn collect_rollout(&mut self) -> Result<Vec<(bool, f64, u32, Outcome)>, TrainError> {
        let n = self.cfg.ppo.num_envs;
        let d = self.venv.obs_dim();
        let hs = self.model.hidden_size();
        let a = self.model.action_dim();
        let gamma = self.cfg.ppo.gamma as f32;
        let (l, t_len) = (self.buf.seq_len, self.buf.t);
        let mut ws = StepWorkspace::default();
        let mut mean = vec![0.0f32; n * a];
        let mut value = vec![0.0f32; n];
        let mut actions = vec![0.0f32; n * a];
        let mut finished = Vec::new();
        let log_std: Vec<f32> = self.model.log_std().to_vec();
        for s in 0..t_len {
            for i in 0..n {
                if self.starts[i] {
                    self.h[i * hs..(i + 1) * hs]
                        .iter_mut()
                        .for_each(|x| *x = 0.0);
                }
            }
            if s % l == 0 {
                let c = s / l;
                self.buf.chunk_h[c * n * hs..(c + 1) * n * hs].copy_from_slice(&self.h);
            }
            let row = s * n;
            self.buf.obs[row * d..(row + n) * d].copy_from_slice(self.venv.obs());
            for i in 0..n {
                self.buf.starts[row + i] = if self.starts[i] { 1.0 } else { 0.0 };
            }
            self.model.step(
                self.venv.obs(),
                &mut self.h,
                n,
                &mut mean,
                &mut value,
                &mut ws,
            );
            for i in 0..n {
                let m = &mean[i * a..(i + 1) * a];
                DiagGaussian::sample(m, &log_std, &mut self.rng, &mut actions[i * a..(i + 1) * a]);
                self.buf.logp[row + i] =
                    DiagGaussian::log_prob(m, &log_std, &actions[i * a..(i + 1) * a]);
                self.buf.values[row + i] = value[i];
            }
            self.buf.actions[row * a..(row + n) * a].copy_from_slice(&actions);
            self.venv.step(&actions);
            self.global_step += n as u64;
            for i in 0..n {
                let mut r = self.venv.reward()[i];
                let c = self.venv.components()[i];
                let acc = &mut self.components[i];
                acc[0] += c.avoidance as f64;
                acc[1] += c.step as f64;
                acc[2] += c.navigation as f64;
                if self.venv.truncated()[i] {
                    // Bootstrap the cut-off future from the final observation's value,
                    // with the hidden state that follows this step.
                    let mut h1 = self.h[i * hs..(i + 1) * hs].to_vec();
                    let (mut m1, mut v1) = (vec![0.0f32; a], [0.0f32]);
                    self.model.step(
                        &self.venv.final_obs()[i * d..(i + 1) * d],
                        &mut h1,
                        1,
                        &mut m1,
                        &mut v1,
                        &mut ws,
                    );
                    r += gamma * v1[0];
                }
                let done = self.venv.done(i);
                self.buf.rewards[row + i] = r;
                self.buf.dones[row + i] = if done { 1.0 } else { 0.0 };
                if done {
                    let outcome = self.venv.outcome()[i];
                    let ret = self.venv.episode_return()[i] as f64;
                    let len = self.venv.episode_length()[i];
                    writeln!(
                        self.episodes_csv,
                        "{},{},{},{},{},{},{},{}",
                        self.global_step,
                        i,
                        ret,
                        len,
                        outcome.name(),
                        acc[0],
                        acc[1],
                        acc[2]
                    )
                    .map_err(io_err)?;
                    *acc = [0.0; 3];
                    self.episodes += 1;
                    finished.push((outcome == Outcome::Success, ret, len, outcome));
                }
                self.starts[i] = done;
            }
            if !value.iter().all(|v| v.is_finite()) {
                return Err(self.non_finite("value estimate"));
            }
        }
        // Value of the observation after the rollout, for GAE's last step.
        for i in 0..n {
            if self.starts[i] {
                self.h[i * hs..(i + 1) * hs]
                    .iter_mut()
                    .for_each(|x| *x = 0.0);
            }
        }
        let mut h1 = self.h.clone();
        self.model
            .step(self.venv.obs(), &mut h1, n, &mut mean, &mut value, &mut ws);
        self.buf.last_value.copy_from_slice(&value);
        Ok(finished)
    }

    fn non_finite(&self, what: &str) -> TrainError {
        TrainError::NonFinite {
            what: what.into(),
            update: self.update + 1,
            step: self.global_step,
            checkpoint: if self.latest_path().exists() {
                self.latest_path().display().to_string()
            } else {
                "(none yet)".into()
            },
        }
    }

    /// Epochs of minibatch updates over the rollout's sequence chunks.
    fn learn(&mut self, lr: f64) -> Result<UpdateStats, TrainError> {
        let p = self.cfg.ppo.clone();
        let n = p.num_envs;
        let chunks = self.buf.chunks();
        let mut seqs: Vec<(usize, usize)> = (0..n)
            .flat_map(|i| (0..chunks).map(move |c| (i, c)))
            .collect();
        let coefs = LossCoefs {
            clip: p.clip_coef,
            vf: p.vf_coef,
            ent: p.ent_coef,
        };
        let np = self.model.num_params();
        let mut grads = vec![0.0f32; np];
        let mut total = LossSums::default();
        let (mut norm_sum, mut steps) = (0.0f64, 0usize);
        self.adam.lr = lr;
        let mut shards: Vec<Shard> = (0..p.grad_shards).map(|_| Shard::new(np)).collect();
        for _ in 0..p.update_epochs {
            shuffle(&mut seqs, &mut self.rng);
            for mb in seqs.chunks(p.seqs_per_minibatch) {
                let (adv_mean, adv_std) = if p.norm_adv {
                    adv_moments(&self.buf, mb)
                } else {
                    (0.0, 1.0)
                };
                let k = p.grad_shards.min(mb.len());
                let per = mb.len().div_ceil(k);
                let denom = mb.len() * self.buf.seq_len;
                for (j, part) in mb.chunks(per).enumerate() {
                    gather(&self.buf, part, adv_mean, adv_std, &mut shards[j].mb);
                }
                let used = mb.chunks(per).count();
                let model = &self.model;
                let work = |(j, s): (usize, &mut Shard)| {
                    s.grads.iter_mut().for_each(|g| *g = 0.0);
                    s.sums = loss_and_grad(
                        model,
                        &s.mb,
                        coefs,
                        denom,
                        j == 0,
                        &mut s.cache,
                        &mut s.grads,
                    );
                };
                match &self.pool {
                    Some(pool) => {
                        pool.install(|| shards[..used].par_iter_mut().enumerate().for_each(work))
                    }
                    None => shards[..used].iter_mut().enumerate().for_each(work),
                }
                // Fixed-order reduction: the result does not depend on the thread count.
                grads.copy_from_slice(&shards[0].grads);
                for s in &shards[1..used] {
                    grads.iter_mut().zip(&s.grads).for_each(|(g, x)| *g += x);
                }
                for s in &shards[..used] {
                    total.add(&s.sums);
                }
                let norm = clip_grad_norm(&mut grads, p.max_grad_norm);
                if !norm.is_finite() || !total.policy.is_finite() || !total.value.is_finite() {
                    return Err(self.non_finite("loss or gradient"));
                }
                norm_sum += norm;
                steps += 1;
                self.adam.step(self.model.params_mut(), &grads);
            }
        }
        if !self.model.params().iter().all(|x| x.is_finite()) {
            return Err(self.non_finite("network weight"));
        }
        Ok(UpdateStats {
            policy_loss: total.policy / total.rows,
            value_loss: total.value / total.rows,
            entropy: DiagGaussian::entropy(self.model.log_std()) as f64,
            approx_kl: total.approx_kl / total.rows,
            clipfrac: total.clipped / total.rows,
            grad_norm: norm_sum / steps.max(1) as f64,
            ..Default::default()
        })
    }
}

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

/// Fisher-Yates with the trainer's generator.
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
    let (l, b, d, hs, n) = (buf.seq_len, seqs.len(), buf.obs_dim, buf.hidden, buf.n);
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
                .extend_from_slice(&buf.actions[row * 2..row * 2 + 2]);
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

fn summarise_episodes(eps: &[(bool, f64, u32, Outcome)], s: &mut UpdateStats) {
    let k = eps.len() as f64;
    s.episodes = eps.len() as u64;
    if eps.is_empty() {
        s.episodic_return = f64::NAN;
        s.episodic_length = f64::NAN;
        s.success_rate = f64::NAN;
        s.timeout_rate = f64::NAN;
        s.collision_rate = f64::NAN;
        return;
    }
    s.episodic_return = eps.iter().map(|e| e.1).sum::<f64>() / k;
    s.episodic_length = eps.iter().map(|e| e.2 as f64).sum::<f64>() / k;
    let frac = |o: Outcome| eps.iter().filter(|e| e.3 == o).count() as f64 / k;
    s.success_rate = frac(Outcome::Success);
    s.timeout_rate = frac(Outcome::Timeout);
    s.collision_rate = frac(Outcome::Collision);
}

fn metrics_row(s: &UpdateStats) -> String {
    format!(
        "{},{},{:.1},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        s.global_step,
        s.update,
        s.sps,
        s.learning_rate,
        s.policy_loss,
        s.value_loss,
        s.entropy,
        s.approx_kl,
        s.clipfrac,
        s.explained_variance,
        s.grad_norm,
        s.episodes,
        s.episodic_return,
        s.episodic_length,
        s.success_rate,
        s.timeout_rate,
        s.collision_rate
    )
}

fn create_csv(path: &Path, header: &str) -> Result<File, TrainError> {
    let mut f =
        File::create(path).map_err(|e| io_err(format!("cannot create {}: {e}", path.display())))?;
    writeln!(f, "{header}").map_err(io_err)?;
    Ok(f)
}

fn append_csv(path: &Path) -> Result<File, TrainError> {
    OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| io_err(format!("cannot open {}: {e}", path.display())))
}

/// Keeps the header and the rows whose first column (global step) is at most `step`,
/// rewriting the file atomically; returns `(success, return)` of the kept rows when the
/// file is `episodes.csv`.
fn truncate_csv(path: &Path, header: &str, step: u64) -> Result<Vec<(bool, f64)>, TrainError> {
    let f = File::open(path).map_err(|e| io_err(format!("cannot read {}: {e}", path.display())))?;
    let mut out = String::new();
    let mut kept = Vec::new();
    for (k, line) in BufReader::new(f).lines().enumerate() {
        let line = line.map_err(io_err)?;
        if k == 0 {
            if line != header {
                return Err(TrainError::Io(format!(
                    "{}: unexpected header (not a reppo run file?)",
                    path.display()
                )));
            }
            out.push_str(&line);
            out.push('\n');
            continue;
        }
        let cols: Vec<&str> = line.split(',').collect();
        // A line cut short by a kill has too few columns: drop it.
        if cols.len() != header.split(',').count() {
            continue;
        }
        match cols[0].parse::<u64>() {
            Ok(s) if s <= step => {
                out.push_str(&line);
                out.push('\n');
                if header == EPISODES_HEADER {
                    kept.push((cols[4] == "success", cols[2].parse().unwrap_or(0.0)));
                }
            }
            _ => {}
        }
    }
    write_atomic(path, out.as_bytes()).map_err(io_err)?;
    Ok(kept)
}

/// One row of `episodes.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeRow {
    /// Global step at the episode's end.
    pub global_step: u64,
    /// Return.
    pub ret: f64,
    /// Length.
    pub length: u32,
    /// Outcome name.
    pub outcome: String,
}

/// Reads a run's `episodes.csv`.
pub fn read_episodes(dir: &Path) -> Result<Vec<EpisodeRow>, String> {
    let path = dir.join("episodes.csv");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut rows = Vec::new();
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        if c.len() < 5 {
            continue;
        }
        rows.push(EpisodeRow {
            global_step: c[0]
                .parse()
                .map_err(|_| format!("{}: bad row `{line}`", path.display()))?,
            ret: c[2]
                .parse()
                .map_err(|_| format!("{}: bad row `{line}`", path.display()))?,
            length: c[3]
                .parse()
                .map_err(|_| format!("{}: bad row `{line}`", path.display()))?,
            outcome: c[4].to_string(),
        });
    }
    Ok(rows)
}
