//! The learner's settings: the method (the paper's ablations), PPO's hyperparameters in
//! one documented struct (as CleanRL's `Args`), and the whole training configuration
//! that is saved as `config.toml` next to every run.

use reppo_nn::{BodyConfig, NetConfig};
use reppo_sim::{ConfigError, EnvSpec, ObsMode, ScenarioKind, SimConfig, WorldMix};
use serde::{Deserialize, Serialize};

/// One row of the method table: what a method name stands for.
#[derive(Debug)]
pub struct MethodInfo {
    /// The command-line and config name.
    pub name: &'static str,
    /// The paper's label.
    pub label: &'static str,
    /// Which state the observation carries (DRPAR or not).
    pub obs_mode: ObsMode,
    /// The network body (Table 1's sizes).
    pub body: fn() -> BodyConfig,
    /// One line for help texts.
    pub summary: &'static str,
}

/// The methods: the paper's four ablations (section 4.3). A method is data, a body and
/// an observation mode; adding one is a row here (and its body, if new, a file in
/// `reppo_nn::body`). A run's `[net]` table can override everything a row sets.
pub static METHODS: &[MethodInfo] = &[
    MethodInfo {
        name: "re-ppo",
        label: "RE-PPO",
        obs_mode: ObsMode::Relative,
        body: BodyConfig::omi_default,
        summary: "OMI (ray and state embeddings into a GRU) + DRPAR (start-relative state)",
    },
    MethodInfo {
        name: "omi-ppo",
        label: "OMI-PPO",
        obs_mode: ObsMode::Absolute,
        body: BodyConfig::omi_default,
        summary: "OMI with the absolute state",
    },
    MethodInfo {
        name: "drpar-ppo",
        label: "DRPAR-PPO",
        obs_mode: ObsMode::Relative,
        body: BodyConfig::mlp_default,
        summary: "one MLP over the whole observation (no GRU) with the start-relative state",
    },
    MethodInfo {
        name: "ppo",
        label: "PPO",
        obs_mode: ObsMode::Absolute,
        body: BodyConfig::mlp_default,
        summary: "one MLP over the whole observation with the absolute state",
    },
    MethodInfo {
        name: "re-ppo-attn",
        label: "RE-PPO-Attn",
        obs_mode: ObsMode::Relative,
        body: reppo_nn::body::omi::attention_default,
        summary: "RE-PPO with attention-weighted fusion of the perception and state features (the paper's section 5)",
    },
];

/// A method of [`METHODS`], by position (cheap to copy and compare; written by name).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Method(u8);

impl Method {
    /// OMI + DRPAR.
    pub const RE_PPO: Method = Method(0);
    /// OMI only.
    pub const OMI_PPO: Method = Method(1);
    /// DRPAR only.
    pub const DRPAR_PPO: Method = Method(2);
    /// Neither.
    pub const PPO: Method = Method(3);
    /// RE-PPO with attention fusion (beyond the paper).
    pub const RE_PPO_ATTN: Method = Method(4);
    /// The paper's four, in its table order.
    pub const ALL: [Method; 4] = [
        Method::RE_PPO,
        Method::OMI_PPO,
        Method::DRPAR_PPO,
        Method::PPO,
    ];

    /// Every method of the table.
    pub fn every() -> impl Iterator<Item = Method> {
        (0..METHODS.len() as u8).map(Method)
    }
    /// Its row.
    pub fn info(self) -> &'static MethodInfo {
        &METHODS[self.0 as usize]
    }
    /// Parses a method name (case-insensitive; `reppo` is accepted for `re-ppo`).
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        let want = s.to_ascii_lowercase();
        let want = if want == "reppo" {
            "re-ppo".to_string()
        } else {
            want
        };
        Method::every().find(|m| m.name() == want).ok_or_else(|| {
            let names: Vec<&str> = METHODS.iter().map(|m| m.name).collect();
            ConfigError::new("method", s, format!("expected one of {}", names.join(", ")))
        })
    }
    /// The command-line name.
    pub fn name(self) -> &'static str {
        self.info().name
    }
    /// The paper's label.
    pub fn label(self) -> &'static str {
        self.info().label
    }
    /// Which state the observation carries (DRPAR or not).
    pub fn obs_mode(self) -> ObsMode {
        self.info().obs_mode
    }
    /// The network body.
    pub fn body(self) -> BodyConfig {
        (self.info().body)()
    }
    /// The method's network: its body and observation mode, Table 1's heads.
    pub fn net(self) -> NetSpec {
        NetSpec {
            obs_mode: self.obs_mode(),
            body: self.body(),
            actor: vec![64, 64],
            critic: vec![64, 64],
            separate_critic: false,
        }
    }
}

impl std::fmt::Debug for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for Method {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Method {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Method::parse(&s).map_err(|e| serde::de::Error::custom(e.reason))
    }
}

/// The network of a run: what the method stands for unless a config says otherwise
/// (`[net]` in the TOML). The widths of its input and output come from the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetSpec {
    /// Which state the observation carries.
    pub obs_mode: ObsMode,
    /// The body, by registered kind and options.
    pub body: BodyConfig,
    /// Actor hidden widths (Tanh after each).
    #[serde(default = "default_head")]
    pub actor: Vec<usize>,
    /// Critic hidden widths (Tanh after each).
    #[serde(default = "default_head")]
    pub critic: Vec<usize>,
    /// The critic gets its own copy of the body instead of sharing the actor's (see
    /// `reppo_nn::NetConfig::separate_critic`); off by default, not written when off.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub separate_critic: bool,
}

fn default_head() -> Vec<usize> {
    vec![64, 64]
}

/// PPO's hyperparameters. Table 2's values where the paper gives them; the rest follow
/// the known implementation details of PPO (CleanRL / "The 37 implementation details"),
/// with the reason next to each.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    /// Environments stepped together. Not in the paper; 16 gives 2048-step rollouts.
    pub num_envs: usize,
    /// Steps per env per rollout. Not in the paper; `num_envs * num_steps` = 2048 is
    /// CleanRL's continuous-control batch.
    pub num_steps: usize,
    /// Length of the sequence chunks for truncated BPTT. Not in the paper; 16 steps
    /// covers several sensor sweeps at 2.8 m/step (ML-Agents' default is 64).
    pub seq_len: usize,
    /// Sequences per minibatch (32 x 16 = 512 steps, the "W1" benchmark unit).
    pub seqs_per_minibatch: usize,
    /// Table 2: actor and critic iterations per rollout.
    pub update_epochs: usize,
    /// Table 2: learning rate of Adam (actor and critic share one optimiser).
    pub learning_rate: f64,
    /// Linearly anneal the learning rate to 0 over training (CleanRL's default).
    pub anneal_lr: bool,
    /// Table 2: reward discount factor.
    pub gamma: f64,
    /// Table 2: GAE lambda.
    pub gae_lambda: f64,
    /// Table 2: PPO clip epsilon.
    pub clip_coef: f64,
    /// Value-loss coefficient (CleanRL 0.5); the value loss is `0.5 (V - R)^2`.
    pub vf_coef: f64,
    /// Entropy bonus coefficient (CleanRL continuous: 0); with `ent_coef_final`, the
    /// coefficient of the first update.
    pub ent_coef: f64,
    /// An entropy schedule: the coefficient moves linearly from `ent_coef` at the first
    /// update to this value at the last (as `anneal_lr` moves the learning rate to 0), so
    /// that a policy explores early and settles late. `None` (the default, not written to
    /// `config.toml`): a constant `ent_coef`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ent_coef_final: Option<f64>,
    /// Global gradient-norm clipping (CleanRL 0.5).
    pub max_grad_norm: f64,
    /// Normalise advantages per minibatch (CleanRL: on).
    pub norm_adv: bool,
    /// Initial log standard deviation of the Gaussian policy (CleanRL 0).
    pub init_log_std: f64,
    /// A floor under the policy's learned log standard deviation: after each optimiser
    /// step a value below it is raised to it (a projected step), so the policy cannot
    /// collapse to a near-deterministic one whose probability ratios swing with every
    /// update (the late collapse of long memoryless runs, docs/results/generalist-v4).
    /// `None` (the default, not written to `config.toml`): only the checkpoints' range.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_log_std: Option<f64>,
    /// Gradient shards per minibatch. The shards' gradients are summed in a fixed order,
    /// so results are identical for any thread count; with 2 threads they run in parallel.
    pub grad_shards: usize,
    /// Adam's denominator epsilon: PyTorch's default 1e-8 (the paper's settings); CleanRL
    /// and Stable-Baselines3 use 1e-5. Written to `config.toml` only when it differs from
    /// 1e-8, so configs from before this option stay byte for byte the same.
    #[serde(skip_serializing_if = "is_default_adam_eps")]
    pub adam_eps: f64,
    /// The episodic novelty bonus (a learning aid beyond the paper, [`crate::novelty`]):
    /// each step that leaves the episode running adds `novelty_coef / sqrt(n)` to the
    /// reward the learner trains on, `n` the steps of this episode that ended in the UAV's
    /// current cell. 0 (the default, not written to `config.toml`) turns it off.
    #[serde(skip_serializing_if = "is_zero")]
    pub novelty_coef: f64,
    /// A schedule for the novelty bonus: its coefficient moves linearly from
    /// `novelty_coef` at the first update to this value at the last (as `ent_coef_final`
    /// moves the entropy bonus), so that a pilot that searched early is trained late on
    /// the env's rewards alone. `None` (the default, not written to `config.toml`): a
    /// constant `novelty_coef`. Needs `novelty_coef > 0`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub novelty_coef_final: Option<f64>,
    /// The novelty bonus's cell side, metres (default 2, about one step at full speed);
    /// written only when it differs.
    #[serde(skip_serializing_if = "is_default_novelty_cell")]
    pub novelty_cell: f64,
    /// At free altitude, the novelty cells cut into altitude bands of this height, metres
    /// (issue 44: columns do not reward searching the target's altitude), counted from
    /// the start's altitude. 0 (the default, not written to `config.toml`): columns.
    /// Needs `novelty_coef > 0` and a free-altitude world.
    #[serde(skip_serializing_if = "is_zero")]
    pub novelty_cell_height: f64,
    /// The arithmetic of the epochs' products (forward and backward): `f32` (the
    /// default, not written to `config.toml`), or `bf16`: operands rounded to bfloat16 and
    /// summed in `f32` where the CPU has `avx512_bf16` ([`reppo_nn::bf16`]), `f32`
    /// elsewhere. Weights, gradients, Adam and the rollout stay `f32`. Beyond the paper.
    #[serde(skip_serializing_if = "Precision::is_f32")]
    pub precision: Precision,
}

/// The arithmetic of the learner's products ([`PpoConfig::precision`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// `f32` products (bit-identical for any thread count).
    #[default]
    F32,
    /// bf16 operands with `f32` sums, where the CPU has them.
    Bf16,
}

impl Precision {
    /// Whether this is the default, `f32`.
    pub fn is_f32(&self) -> bool {
        *self == Precision::F32
    }

    /// Parses `f32` or `bf16` (any case).
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s.to_ascii_lowercase().as_str() {
            "f32" => Ok(Precision::F32),
            "bf16" => Ok(Precision::Bf16),
            _ => Err(ConfigError::new(
                "ppo.precision",
                s,
                "expected `f32` or `bf16`",
            )),
        }
    }

    /// `f32` or `bf16`.
    pub fn name(&self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::Bf16 => "bf16",
        }
    }
}

impl PpoConfig {
    /// The learning rate of update `update` (0-based) of `total`: `learning_rate`, or
    /// with `anneal_lr` its linear decay to 0 (CleanRL's `1 - update / total`).
    pub fn learning_rate_at(&self, update: u64, total: u64) -> f64 {
        if self.anneal_lr {
            self.learning_rate * (1.0 - update as f64 / total.max(1) as f64)
        } else {
            self.learning_rate
        }
    }

    /// The entropy coefficient of update `update` (0-based) of `total`: `ent_coef`, or
    /// with `ent_coef_final` the straight line from `ent_coef` at the first update to
    /// `ent_coef_final` at the last.
    pub fn ent_coef_at(&self, update: u64, total: u64) -> f64 {
        linear_schedule(self.ent_coef, self.ent_coef_final, update, total)
    }

    /// The novelty bonus's coefficient at update `update` (0-based) of `total`:
    /// `novelty_coef`, or with `novelty_coef_final` the straight line from `novelty_coef`
    /// at the first update to `novelty_coef_final` at the last.
    pub fn novelty_coef_at(&self, update: u64, total: u64) -> f64 {
        linear_schedule(self.novelty_coef, self.novelty_coef_final, update, total)
    }
}

/// `start`, or with `end` the straight line from `start` at update 0 to `end` at update
/// `total - 1` (and `end` after it).
fn linear_schedule(start: f64, end: Option<f64>, update: u64, total: u64) -> f64 {
    match end {
        None => start,
        Some(end) => {
            let frac = if total <= 1 {
                1.0
            } else {
                update.min(total - 1) as f64 / (total - 1) as f64
            };
            start + (end - start) * frac
        }
    }
}

/// PyTorch's Adam epsilon, the default of [`PpoConfig::adam_eps`].
pub const DEFAULT_ADAM_EPS: f64 = 1e-8;

fn is_default_adam_eps(v: &f64) -> bool {
    *v == DEFAULT_ADAM_EPS
}

/// The default side of the novelty bonus's cells, metres.
pub const DEFAULT_NOVELTY_CELL: f64 = 2.0;

fn is_default_novelty_cell(v: &f64) -> bool {
    *v == DEFAULT_NOVELTY_CELL
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            num_envs: 16,
            num_steps: 128,
            seq_len: 16,
            seqs_per_minibatch: 32,
            update_epochs: 10,
            learning_rate: 1e-4,
            anneal_lr: false,
            gamma: 0.9,
            gae_lambda: 0.97,
            clip_coef: 0.2,
            vf_coef: 0.5,
            ent_coef: 0.0,
            ent_coef_final: None,
            min_log_std: None,
            max_grad_norm: 0.5,
            norm_adv: true,
            init_log_std: 0.0,
            grad_shards: 2,
            adam_eps: DEFAULT_ADAM_EPS,
            novelty_coef: 0.0,
            novelty_coef_final: None,
            novelty_cell: DEFAULT_NOVELTY_CELL,
            novelty_cell_height: 0.0,
            precision: Precision::F32,
        }
    }
}

/// The paper's training budget for a scenario, env steps: 200k in A, 300k in B (section
/// 4.2); the City, which the paper trains without saying how long, gets B's.
pub fn paper_budget(scenario: ScenarioKind) -> u64 {
    scenario.world().paper_budget()
}

/// Most snapshots one run may write (`total_steps / snapshot_every_steps`): a bound on
/// the disk a config can ask for.
pub const MAX_SNAPSHOTS: u64 = 100;
/// Most transitions one rollout may hold (`num_envs * num_steps`).
pub const MAX_ROLLOUT_ROWS: usize = 1 << 20;
/// Most environment steps one run may ask for.
pub const MAX_TOTAL_STEPS: u64 = 10_000_000_000;

/// Everything that determines a training run; saved as `config.toml` in the run folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// The method (a preset of [`METHODS`]); it names the run and gives the network
    /// unless `net` is set.
    pub method: Method,
    /// The network, when it differs from the method's (bodies, widths, observation mode).
    /// Written out in full in every run's `config.toml`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub net: Option<NetSpec>,
    /// Environment steps to train for (rounded up to whole updates).
    pub total_steps: u64,
    /// Seed of everything in training (network init, env seeds, action sampling,
    /// minibatch order).
    pub seed: u64,
    /// Threads for env stepping and gradient shards (results do not depend on it; more
    /// than the machine's cores are not started). An execution setting, not part of the
    /// run's identity: it is read from a config file but not written to `config.toml` or
    /// checkpoints, so runs on any thread count give byte-identical files.
    #[serde(skip_serializing)]
    pub threads: usize,
    /// Write `checkpoints/latest.safetensors` every this many updates (and at the end).
    pub checkpoint_every: usize,
    /// Also keep a snapshot `checkpoints/step_<N>.safetensors` whenever the step count
    /// crosses a multiple of this (0 = none); the reward study evaluates them. At most
    /// [`MAX_SNAPSHOTS`] per run.
    pub snapshot_every_steps: u64,
    /// Evaluation episodes run at the end of training (0 = skip).
    pub eval_episodes: usize,
    /// Seed of the evaluation episodes (disjoint from training seeds by construction).
    pub eval_seed: u64,
    /// Start from another run's network (`reppo train --init-from`): a run folder (its
    /// latest checkpoint) or a checkpoint file whose weights replace the seed's
    /// initialisation. The optimiser, the environments and the step count start fresh;
    /// the network must be this run's (method, widths, observation width). Read once,
    /// when the run is created (a resumed run has the weights in its own checkpoint);
    /// absent, and not written, for a run that starts from its seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_from: Option<String>,
    /// PPO hyperparameters.
    pub ppo: PpoConfig,
    /// The simulator: the world, or with `worlds` the mixture's first world (which gives
    /// the widths; kept equal to it by [`TrainConfig::set_worlds`] and checked).
    pub sim: SimConfig,
    /// A mixture of worlds each episode draws from (`reppo train --worlds`,
    /// [`reppo_sim::mixture`]); absent, and not written, for a run in one world.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worlds: Option<WorldMix>,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            method: Method::RE_PPO,
            net: None,
            total_steps: paper_budget(ScenarioKind::A),
            seed: 1,
            threads: 2,
            checkpoint_every: 10,
            snapshot_every_steps: 0,
            eval_episodes: 100,
            eval_seed: 1,
            init_from: None,
            ppo: PpoConfig::default(),
            sim: SimConfig::default(),
            worlds: None,
        }
    }
}

impl TrainConfig {
    /// The network of the run: `net` if set, else the method's.
    pub fn net_spec(&self) -> NetSpec {
        self.net.clone().unwrap_or_else(|| self.method.net())
    }

    /// The observation and action contract of the run's world (or mixture), in the
    /// network's observation mode.
    pub fn env_spec(&self) -> EnvSpec {
        let mode = self.net_spec().obs_mode;
        match &self.worlds {
            Some(mix) => mix.spec(mode),
            None => self.sim.spec(mode),
        }
    }

    /// Trains in the mixture `mix`: `worlds` is set and `sim` becomes its first world.
    pub fn set_worlds(&mut self, mix: WorldMix) {
        self.sim = mix.first().clone();
        self.worlds = Some(mix);
    }

    /// The name of the run's world in run names: the mixture's name, else the world's
    /// ([`SimConfig::world_label`]).
    pub fn world_label(&self) -> String {
        match &self.worlds {
            Some(mix) => mix.name.clone(),
            None => self.sim.world_label(),
        }
    }

    /// The network config: the run's network with the widths of its world.
    pub fn net_config(&self) -> NetConfig {
        let spec = self.env_spec();
        let net = self.net_spec();
        NetConfig {
            ray_dim: spec.ray_dim(),
            // The map window (`[map]`) is the state's tail: a body reads it with the state
            // or on its own (OMI's `map` option).
            state_dim: spec.net_state_dim(),
            map_dim: spec.map_dim(),
            action_dim: spec.action_dim,
            body: net.body,
            actor: net.actor,
            critic: net.critic,
            init_log_std: self.ppo.init_log_std,
            separate_critic: net.separate_critic,
        }
    }

    /// Env steps of one update (`num_envs * num_steps`).
    pub fn steps_per_update(&self) -> u64 {
        (self.ppo.num_envs * self.ppo.num_steps) as u64
    }

    /// Updates of the whole run (`total_steps` rounded up to whole updates).
    pub fn total_updates(&self) -> u64 {
        self.total_steps.div_ceil(self.steps_per_update().max(1))
    }

    /// Env steps the run really takes (whole updates).
    pub fn planned_steps(&self) -> u64 {
        self.total_updates() * self.steps_per_update()
    }

    /// Parses TOML (unknown fields rejected) and validates.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let cfg: TrainConfig = toml::from_str(text)
            .map_err(|e| ConfigError::new("(toml)", "", e.to_string().trim().to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The fully resolved configuration as TOML (`net` written out).
    pub fn to_toml(&self) -> String {
        let mut full = self.clone();
        full.net = Some(self.net_spec());
        toml::to_string(&full).expect("TrainConfig always serialises")
    }

    /// Checks every value against its documented range (`docs/LIMITS.md`), naming the
    /// field; the simulator's fields are named `sim.<field>`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let p = &self.ppo;
        let int = |f: &str, v: u64, lo: u64, hi: u64| -> Result<(), ConfigError> {
            if v < lo || v > hi {
                Err(ConfigError::new(f, v, format!("must be in {lo}..={hi}")))
            } else {
                Ok(())
            }
        };
        int("total_steps", self.total_steps, 1, MAX_TOTAL_STEPS)?;
        int("threads", self.threads as u64, 1, 1024)?;
        int(
            "checkpoint_every",
            self.checkpoint_every as u64,
            1,
            1_000_000,
        )?;
        int("eval_episodes", self.eval_episodes as u64, 0, 100_000)?;
        if self
            .init_from
            .as_deref()
            .is_some_and(|p| p.trim().is_empty())
        {
            return Err(ConfigError::new(
                "init_from",
                "\"\"",
                "must name a run folder or a checkpoint file",
            ));
        }
        int("ppo.num_envs", p.num_envs as u64, 1, 4096)?;
        int("ppo.seq_len", p.seq_len as u64, 1, 1024)?;
        int("ppo.num_steps", p.num_steps as u64, 1, 65_536)?;
        if !p.num_steps.is_multiple_of(p.seq_len) {
            return Err(ConfigError::new(
                "ppo.num_steps",
                p.num_steps,
                format!("must be a multiple of ppo.seq_len ({})", p.seq_len),
            ));
        }
        if p.num_envs * p.num_steps > MAX_ROLLOUT_ROWS {
            return Err(ConfigError::new(
                "ppo.num_steps",
                p.num_steps,
                format!(
                    "ppo.num_envs * ppo.num_steps = {} is above {MAX_ROLLOUT_ROWS}",
                    p.num_envs * p.num_steps
                ),
            ));
        }
        int(
            "ppo.seqs_per_minibatch",
            p.seqs_per_minibatch as u64,
            1,
            65_536,
        )?;
        int("ppo.update_epochs", p.update_epochs as u64, 1, 1000)?;
        int(
            "ppo.grad_shards",
            p.grad_shards as u64,
            1,
            p.seqs_per_minibatch as u64,
        )?;
        let real = |f: &str, v: f64, lo: f64, lo_open: bool, hi: f64| -> Result<(), ConfigError> {
            let above_lo = if lo_open { v > lo } else { v >= lo };
            if v.is_finite() && above_lo && v <= hi {
                Ok(())
            } else {
                let open = if lo_open { "(" } else { "[" };
                Err(ConfigError::new(
                    f,
                    v,
                    format!("must be in {open}{lo}, {hi}]"),
                ))
            }
        };
        real("ppo.learning_rate", p.learning_rate, 0.0, true, 1.0)?;
        real("ppo.gamma", p.gamma, 0.0, false, 1.0)?;
        real("ppo.gae_lambda", p.gae_lambda, 0.0, false, 1.0)?;
        real("ppo.clip_coef", p.clip_coef, 0.0, true, 10.0)?;
        real("ppo.vf_coef", p.vf_coef, 0.0, false, 1000.0)?;
        real("ppo.ent_coef", p.ent_coef, 0.0, false, 10.0)?;
        if let Some(f) = p.ent_coef_final {
            real("ppo.ent_coef_final", f, 0.0, false, 10.0)?;
        }
        real("ppo.max_grad_norm", p.max_grad_norm, 0.0, true, 1e6)?;
        real("ppo.init_log_std", p.init_log_std, -10.0, false, 2.0)?;
        if let Some(f) = p.min_log_std {
            real("ppo.min_log_std", f, -10.0, false, 2.0)?;
        }
        real("ppo.adam_eps", p.adam_eps, 0.0, true, 1.0)?;
        real("ppo.novelty_coef", p.novelty_coef, 0.0, false, 1.0)?;
        if let Some(f) = p.novelty_coef_final {
            real("ppo.novelty_coef_final", f, 0.0, false, 1.0)?;
            if p.novelty_coef == 0.0 {
                return Err(ConfigError::new(
                    "ppo.novelty_coef_final",
                    f.to_string(),
                    "a schedule for the novelty bonus needs ppo.novelty_coef > 0 (its first value)",
                ));
            }
        }
        real("ppo.novelty_cell", p.novelty_cell, 0.1, false, 100.0)?;
        real(
            "ppo.novelty_cell_height",
            p.novelty_cell_height,
            0.0,
            false,
            100.0,
        )?;
        if p.novelty_cell_height > 0.0 {
            let why = if p.novelty_coef == 0.0 {
                Some("altitude bands need the novelty bonus (ppo.novelty_coef > 0)")
            } else if !self.sim.scenario.is_space() {
                Some("altitude bands need a free-altitude world (b3d, city3d)")
            } else {
                None
            };
            if let Some(why) = why {
                return Err(ConfigError::new(
                    "ppo.novelty_cell_height",
                    p.novelty_cell_height,
                    why,
                ));
            }
            if p.novelty_cell_height < 0.1 {
                return Err(ConfigError::new(
                    "ppo.novelty_cell_height",
                    p.novelty_cell_height,
                    "must be 0 (columns) or at least 0.1 m",
                ));
            }
        }
        if let Some(count) = self.planned_steps().checked_div(self.snapshot_every_steps) {
            if count > MAX_SNAPSHOTS {
                return Err(ConfigError::new(
                    "snapshot_every_steps",
                    self.snapshot_every_steps,
                    format!(
                        "would write {count} snapshots over {} steps; at most {MAX_SNAPSHOTS} per run",
                        self.planned_steps()
                    ),
                ));
            }
        }
        self.sim.validate().map_err(|e| e.within("sim"))?;
        if let Some(mix) = &self.worlds {
            mix.validate()?;
            if mix.first() != &self.sim {
                return Err(ConfigError::new(
                    "sim",
                    "(differs)",
                    format!(
                        "must be the first world of `worlds` (`{}`) in a run on a mixture",
                        mix.entries[0].name
                    ),
                ));
            }
        }
        let rw = &self.sim.reward;
        if rw.set.progress && (rw.progress_gamma as f64 - p.gamma).abs() > 1e-6 {
            return Err(ConfigError::new(
                "sim.reward.progress_gamma",
                rw.progress_gamma,
                format!(
                    "must equal ppo.gamma ({}) when the reward set has P: potential-based shaping keeps the optimal policy only with the learner's discount",
                    p.gamma
                ),
            ));
        }
        let net = self.net_config();
        reppo_nn::param_count(&net)
            .map_err(|e| ConfigError::new("net", "(the network)", e.to_string()))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips_and_unknown_fields_are_rejected() {
        let cfg = TrainConfig::default();
        let back = TrainConfig::from_toml(&cfg.to_toml()).unwrap();
        assert_eq!(back.net_spec(), cfg.net_spec());
        assert_eq!(back.net_config(), cfg.net_config());
        let err = TrainConfig::from_toml("[ppo]\nlearning_rat = 1.0\n").unwrap_err();
        assert!(err.to_string().contains("learning_rat"), "{err}");
    }

    #[test]
    fn a_net_table_sets_body_widths_and_observation_mode() {
        let text = "method = \"ppo\"\n[net]\nobs_mode = \"relative\"\nbody = { kind = \"mlp\", hidden = [32] }\nactor = [16]\n";
        let cfg = TrainConfig::from_toml(text).unwrap();
        let net = cfg.net_config();
        assert_eq!(net.body.kind, "mlp");
        assert_eq!(net.actor, vec![16]);
        assert_eq!(net.critic, vec![64, 64]);
        assert_eq!(cfg.env_spec().obs_mode, ObsMode::Relative);
        let err = TrainConfig::from_toml(
            "[net]\nobs_mode = \"relative\"\nbody = { kind = \"mlp\", hiden = [3] }\n",
        )
        .unwrap_err();
        assert!(err.to_string().contains("hiden"), "{err}");
    }

    #[test]
    fn invalid_values_name_the_field() {
        let mut cfg = TrainConfig::default();
        cfg.ppo.num_steps = 100; // not a multiple of 16
        assert_eq!(cfg.validate().unwrap_err().field, "ppo.num_steps");
        let mut cfg = TrainConfig::default();
        cfg.ppo.gamma = 1.5;
        assert_eq!(cfg.validate().unwrap_err().field, "ppo.gamma");
        let mut cfg = TrainConfig::default();
        cfg.sim.sensor.rays = 0;
        assert_eq!(cfg.validate().unwrap_err().field, "sim.sensor.rays");
    }

    #[test]
    fn altitude_bands_need_the_bonus_and_a_free_altitude_world() {
        let mut cfg = TrainConfig::default();
        cfg.ppo.novelty_cell_height = 2.0;
        let err = cfg.validate().unwrap_err();
        assert_eq!(err.field, "ppo.novelty_cell_height");
        assert!(err.to_string().contains("novelty_coef > 0"), "{err}");
        cfg.ppo.novelty_coef = 0.01;
        let err = cfg.validate().unwrap_err();
        assert!(err.to_string().contains("free-altitude"), "{err}");
        cfg.sim = SimConfig::for_scenario(ScenarioKind::B3d);
        cfg.validate().unwrap();
        for bad in [0.05, -1.0, f64::NAN] {
            cfg.ppo.novelty_cell_height = bad;
            assert_eq!(
                cfg.validate().unwrap_err().field,
                "ppo.novelty_cell_height",
                "{bad}"
            );
        }
    }

    #[test]
    fn a_novelty_schedule_runs_from_novelty_coef_to_its_final_value_and_needs_one() {
        let mut p = PpoConfig {
            novelty_coef: 0.01,
            ..PpoConfig::default()
        };
        assert_eq!(p.novelty_coef_at(3, 5), 0.01, "no schedule: constant");
        p.novelty_coef_final = Some(0.0);
        assert_eq!(p.novelty_coef_at(0, 5), 0.01);
        assert!((p.novelty_coef_at(2, 5) - 0.005).abs() < 1e-15);
        assert_eq!(p.novelty_coef_at(4, 5), 0.0);
        let mut cfg = TrainConfig::default();
        cfg.ppo.novelty_coef_final = Some(0.0);
        let err = cfg.validate().unwrap_err();
        assert_eq!(err.field, "ppo.novelty_coef_final");
        assert!(err.to_string().contains("novelty_coef > 0"), "{err}");
        cfg.ppo.novelty_coef = 0.01;
        cfg.validate().unwrap();
        cfg.ppo.novelty_coef_final = Some(2.0);
        assert_eq!(cfg.validate().unwrap_err().field, "ppo.novelty_coef_final");
    }

    #[test]
    fn an_entropy_schedule_runs_from_ent_coef_to_its_final_value() {
        let mut p = PpoConfig {
            ent_coef: 0.01,
            ..PpoConfig::default()
        };
        assert_eq!(p.ent_coef_at(0, 5), 0.01);
        assert_eq!(p.ent_coef_at(4, 5), 0.01, "no schedule: constant");
        p.ent_coef_final = Some(0.0);
        assert_eq!(p.ent_coef_at(0, 5), 0.01);
        assert!((p.ent_coef_at(2, 5) - 0.005).abs() < 1e-15);
        assert_eq!(p.ent_coef_at(4, 5), 0.0);
        assert_eq!(p.ent_coef_at(9, 5), 0.0, "past the end: the final value");
        assert_eq!(
            p.ent_coef_at(0, 1),
            0.0,
            "a one-update run: the final value"
        );
        // The learning rate's annealing is CleanRL's `1 - update / total`.
        p.learning_rate = 1e-3;
        p.anneal_lr = true;
        assert_eq!(p.learning_rate_at(0, 4), 1e-3);
        assert_eq!(p.learning_rate_at(2, 4), 5e-4);
    }

    #[test]
    fn an_entropy_schedule_is_written_only_when_set_and_checked() {
        let cfg = TrainConfig::default();
        assert!(
            !cfg.to_toml().contains("ent_coef_final"),
            "old configs stay byte-equal"
        );
        let cfg =
            TrainConfig::from_toml("[ppo]\nent_coef = 0.01\nent_coef_final = 0.001\n").unwrap();
        assert_eq!(cfg.ppo.ent_coef_final, Some(0.001));
        let back = TrainConfig::from_toml(&cfg.to_toml()).unwrap();
        assert_eq!(back.ppo.ent_coef_final, Some(0.001));
        let err = TrainConfig::from_toml("[ppo]\nent_coef_final = -1.0\n").unwrap_err();
        assert_eq!(err.field, "ppo.ent_coef_final");
    }

    #[test]
    fn methods_select_body_and_state() {
        assert_eq!(Method::RE_PPO.obs_mode(), ObsMode::Relative);
        assert_eq!(Method::PPO.obs_mode(), ObsMode::Absolute);
        assert_eq!(Method::OMI_PPO.body().kind, "omi");
        assert_eq!(Method::DRPAR_PPO.body().kind, "mlp");
        assert_eq!(Method::parse("DRPAR-PPO").unwrap(), Method::DRPAR_PPO);
        assert!(Method::parse("sac").is_err());
        for (m, name) in Method::ALL
            .iter()
            .zip(["re-ppo", "omi-ppo", "drpar-ppo", "ppo"])
        {
            assert_eq!(m.name(), name);
            assert_eq!(Method::parse(name).unwrap(), *m);
        }
    }
}
