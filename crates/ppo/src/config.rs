//! The learner's settings: the method (the paper's ablations), PPO's hyperparameters in
//! one documented struct (as CleanRL's `Args`), and the whole training configuration
//! that is saved as `config.toml` next to every run.

use reppo_nn::{Body, NetConfig};
use reppo_sim::{ObsMode, ScenarioKind, SimConfig};
use serde::{Deserialize, Serialize};

/// The four methods of the paper's ablation (section 4.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// OMI (separate ray and state embeddings into a GRU) + DRPAR (start-relative state).
    RePpo,
    /// OMI with the absolute state.
    OmiPpo,
    /// One MLP over the whole observation (no GRU) with the start-relative state.
    DrparPpo,
    /// One MLP over the whole observation with the absolute state.
    Ppo,
}

impl Method {
    /// All four, in the paper's table order.
    pub const ALL: [Method; 4] = [Method::RePpo, Method::OmiPpo, Method::DrparPpo, Method::Ppo];

    /// Parses `re-ppo`, `omi-ppo`, `drpar-ppo` or `ppo`.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "re-ppo" | "reppo" => Ok(Self::RePpo),
            "omi-ppo" => Ok(Self::OmiPpo),
            "drpar-ppo" => Ok(Self::DrparPpo),
            "ppo" => Ok(Self::Ppo),
            _ => Err(format!(
                "unknown method `{s}`: expected one of re-ppo, omi-ppo, drpar-ppo, ppo"
            )),
        }
    }
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::RePpo => "re-ppo",
            Self::OmiPpo => "omi-ppo",
            Self::DrparPpo => "drpar-ppo",
            Self::Ppo => "ppo",
        }
    }
    /// The paper's label.
    pub fn label(self) -> &'static str {
        match self {
            Self::RePpo => "RE-PPO",
            Self::OmiPpo => "OMI-PPO",
            Self::DrparPpo => "DRPAR-PPO",
            Self::Ppo => "PPO",
        }
    }
    /// Which state the observation carries (DRPAR or not).
    pub fn obs_mode(self) -> ObsMode {
        match self {
            Self::RePpo | Self::DrparPpo => ObsMode::Relative,
            Self::OmiPpo | Self::Ppo => ObsMode::Absolute,
        }
    }
    /// The network body (OMI or not), Table 1's sizes.
    pub fn body(self) -> Body {
        match self {
            Self::RePpo | Self::OmiPpo => Body::omi_default(),
            Self::DrparPpo | Self::Ppo => Body::mlp_default(),
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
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
    /// Entropy bonus coefficient (CleanRL continuous: 0).
    pub ent_coef: f64,
    /// Global gradient-norm clipping (CleanRL 0.5).
    pub max_grad_norm: f64,
    /// Normalise advantages per minibatch (CleanRL: on).
    pub norm_adv: bool,
    /// Initial log standard deviation of the Gaussian policy (CleanRL 0).
    pub init_log_std: f64,
    /// Gradient shards per minibatch. The shards' gradients are summed in a fixed order,
    /// so results are identical for any thread count; with 2 threads they run in parallel.
    pub grad_shards: usize,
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
            max_grad_norm: 0.5,
            norm_adv: true,
            init_log_std: 0.0,
            grad_shards: 2,
        }
    }
}

/// The paper's training budget for a scenario, env steps: 200k in A, 300k in B (section
/// 4.2); the City, which the paper trains without saying how long, gets B's.
pub fn paper_budget(scenario: ScenarioKind) -> u64 {
    match scenario {
        ScenarioKind::A => 200_000,
        ScenarioKind::B | ScenarioKind::City => 300_000,
    }
}

/// Everything that determines a training run; saved as `config.toml` in the run folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// The method.
    pub method: Method,
    /// Environment steps to train for.
    pub total_steps: u64,
    /// Seed of everything (network init, env seeds, action sampling, minibatch order).
    pub seed: u64,
    /// Threads for env stepping and gradient shards (results do not depend on it).
    pub threads: usize,
    /// Write `checkpoints/latest.safetensors` every this many updates (and at the end).
    pub checkpoint_every: usize,
    /// Also keep a snapshot `checkpoints/step_<N>.safetensors` whenever the step count
    /// crosses a multiple of this (0 = none); the reward study evaluates them.
    pub snapshot_every_steps: u64,
    /// Evaluation episodes run at the end of training (0 = skip).
    pub eval_episodes: usize,
    /// Seed of the evaluation episodes (disjoint from training seeds by construction).
    pub eval_seed: u64,
    /// PPO hyperparameters.
    pub ppo: PpoConfig,
    /// The simulator.
    pub sim: SimConfig,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            method: Method::RePpo,
            total_steps: paper_budget(ScenarioKind::A),
            seed: 1,
            threads: 2,
            checkpoint_every: 10,
            snapshot_every_steps: 0,
            eval_episodes: 100,
            eval_seed: 1,
            ppo: PpoConfig::default(),
            sim: SimConfig::default(),
        }
    }
}

impl TrainConfig {
    /// The network of this method and simulator.
    pub fn net_config(&self) -> NetConfig {
        NetConfig {
            ray_dim: 4 * self.sim.sensor.rays as usize,
            state_dim: 4,
            action_dim: 2,
            body: self.method.body(),
            init_log_std: self.ppo.init_log_std,
            ..NetConfig::default()
        }
    }

    /// Parses TOML (unknown fields rejected) and validates.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let cfg: TrainConfig =
            toml::from_str(text).map_err(|e| e.to_string().trim().to_string())?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The fully resolved configuration as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("TrainConfig always serialises")
    }

    /// Checks every value, naming the field.
    pub fn validate(&self) -> Result<(), String> {
        let p = &self.ppo;
        let bad = |f: &str, v: &dyn std::fmt::Display, why: &str| {
            Err(format!("invalid config field `{f}` = {v}: {why}"))
        };
        if self.total_steps == 0 {
            return bad("total_steps", &self.total_steps, "must be >= 1");
        }
        if self.threads == 0 {
            return bad("threads", &self.threads, "must be >= 1");
        }
        if self.checkpoint_every == 0 {
            return bad("checkpoint_every", &self.checkpoint_every, "must be >= 1");
        }
        if p.num_envs == 0 {
            return bad("ppo.num_envs", &p.num_envs, "must be >= 1");
        }
        if p.seq_len == 0 {
            return bad("ppo.seq_len", &p.seq_len, "must be >= 1");
        }
        if p.num_steps == 0 || !p.num_steps.is_multiple_of(p.seq_len) {
            return bad(
                "ppo.num_steps",
                &p.num_steps,
                &format!("must be a positive multiple of ppo.seq_len ({})", p.seq_len),
            );
        }
        if p.seqs_per_minibatch == 0 {
            return bad(
                "ppo.seqs_per_minibatch",
                &p.seqs_per_minibatch,
                "must be >= 1",
            );
        }
        if p.update_epochs == 0 {
            return bad("ppo.update_epochs", &p.update_epochs, "must be >= 1");
        }
        if p.grad_shards == 0 || p.grad_shards > p.seqs_per_minibatch {
            return bad(
                "ppo.grad_shards",
                &p.grad_shards,
                "must be in 1..=ppo.seqs_per_minibatch",
            );
        }
        for (f, v, lo, hi) in [
            ("ppo.gamma", p.gamma, 0.0, 1.0),
            ("ppo.gae_lambda", p.gae_lambda, 0.0, 1.0),
            ("ppo.clip_coef", p.clip_coef, 0.0, 10.0),
        ] {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return bad(f, &v, &format!("must be in [{lo}, {hi}]"));
            }
        }
        for (f, v) in [
            ("ppo.learning_rate", p.learning_rate),
            ("ppo.max_grad_norm", p.max_grad_norm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(f, &v, "must be a finite number > 0");
            }
        }
        for (f, v) in [
            ("ppo.vf_coef", p.vf_coef),
            ("ppo.ent_coef", p.ent_coef),
            ("ppo.init_log_std", p.init_log_std),
        ] {
            if !v.is_finite() {
                return bad(f, &v, "must be finite");
            }
        }
        self.sim.validate().map_err(|e| {
            format!(
                "invalid config field `sim.{}` = {}: {}",
                e.field, e.value, e.reason
            )
        })?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips_and_unknown_fields_are_rejected() {
        let cfg = TrainConfig::default();
        assert_eq!(TrainConfig::from_toml(&cfg.to_toml()).unwrap(), cfg);
        let err = TrainConfig::from_toml("[ppo]\nlearning_rat = 1.0\n").unwrap_err();
        assert!(err.contains("learning_rat"), "{err}");
    }

    #[test]
    fn invalid_values_name_the_field() {
        let mut cfg = TrainConfig::default();
        cfg.ppo.num_steps = 100; // not a multiple of 16
        assert!(cfg.validate().unwrap_err().contains("ppo.num_steps"));
        let mut cfg = TrainConfig::default();
        cfg.ppo.gamma = 1.5;
        assert!(cfg.validate().unwrap_err().contains("ppo.gamma"));
        let mut cfg = TrainConfig::default();
        cfg.sim.sensor.rays = 0;
        assert!(cfg.validate().unwrap_err().contains("sim.sensor.rays"));
    }

    #[test]
    fn methods_select_body_and_state() {
        assert_eq!(Method::RePpo.obs_mode(), ObsMode::Relative);
        assert_eq!(Method::Ppo.obs_mode(), ObsMode::Absolute);
        assert!(matches!(Method::OmiPpo.body(), Body::Omi { .. }));
        assert!(matches!(Method::DrparPpo.body(), Body::Mlp { .. }));
        assert_eq!(Method::parse("DRPAR-PPO").unwrap(), Method::DrparPpo);
        assert!(Method::parse("sac").is_err());
    }
}
