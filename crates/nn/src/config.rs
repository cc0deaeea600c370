//! The network configuration, serialisable, with the paper's Table 1 as default.

use crate::body::{check_widths, BodyConfig};
use crate::NetError;
use serde::{Deserialize, Serialize};

/// Network shape and initialisation. `Default` is the paper's re-ppo network (Table 1).
///
/// The three widths come from the world's observation/action contract (the learner
/// fills them from `reppo_sim::EnvSpec`); the rest is the method's choice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetConfig {
    /// Leading observation entries that are ray readings (60).
    pub ray_dim: usize,
    /// Trailing observation entries that are the UAV state (4), the map window included
    /// where the world has one.
    pub state_dim: usize,
    /// Of `state_dim`, the trailing entries that are the map window (`[map]`; 0 without
    /// one). A body may embed them on their own (OMI's `map` option) or with the rest of
    /// the state. Not written when 0, so older configs and checkpoints read the same.
    #[serde(skip_serializing_if = "is_zero")]
    pub map_dim: usize,
    /// Action dimension (2).
    pub action_dim: usize,
    /// The feature extractor, by registered kind (see [`crate::body`]).
    pub body: BodyConfig,
    /// Actor hidden widths, Tanh after each (paper: [64, 64]).
    pub actor: Vec<usize>,
    /// Critic hidden widths, Tanh after each (paper: [64, 64]).
    pub critic: Vec<usize>,
    /// Initial value of every entry of the state-independent `log_std` (0.0).
    pub init_log_std: f64,
    /// Give the critic its own copy of the body (tensors named `critic_body.*`, its own
    /// recurrent state after the actor's in `h`) instead of sharing the actor's, as
    /// Stable-Baselines3 and sb3-contrib's `RecurrentPPO` do by default. Off (the paper's
    /// shared body); not written when off, so older configs and checkpoints read the same.
    #[serde(skip_serializing_if = "is_false")]
    pub separate_critic: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl Default for NetConfig {
    fn default() -> Self {
        Self {
            ray_dim: 60,
            state_dim: 4,
            map_dim: 0,
            action_dim: 2,
            body: BodyConfig::default(),
            actor: vec![64, 64],
            critic: vec![64, 64],
            init_log_std: 0.0,
            separate_critic: false,
        }
    }
}

impl NetConfig {
    /// Observation width `ray_dim + state_dim`.
    pub fn obs_dim(&self) -> usize {
        self.ray_dim + self.state_dim
    }

    /// Checks the widths this struct holds (the body checks its own options when the
    /// network is built): every width in range, so no size computed from them overflows.
    pub fn validate(&self) -> Result<(), NetError> {
        let bad = |what: String| Err(NetError::InvalidConfig(what));
        for (name, v, max) in [
            ("ray_dim", self.ray_dim, crate::MAX_WIDTH),
            ("state_dim", self.state_dim, crate::MAX_WIDTH),
            ("action_dim", self.action_dim, crate::MAX_ACTION_DIM),
        ] {
            if v > max {
                return bad(format!("`{name}` = {v} is above {max}"));
            }
        }
        if self.map_dim > self.state_dim {
            return bad(format!(
                "`map_dim` = {} is above `state_dim` = {} (the map window is the state's tail)",
                self.map_dim, self.state_dim
            ));
        }
        if self.action_dim == 0 {
            return bad("`action_dim` must be positive".into());
        }
        check_widths("heads", "actor", &self.actor, true)?;
        check_widths("heads", "critic", &self.critic, true)?;
        let (lo, hi) = crate::LOG_STD_RANGE;
        if !(self.init_log_std.is_finite() && (lo..=hi).contains(&self.init_log_std)) {
            return bad(format!(
                "`init_log_std` = {} must be in [{lo}, {hi}]",
                self.init_log_std
            ));
        }
        self.body.entry()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_round_trips_and_rejects_unknown_fields() {
        let c = NetConfig::default();
        let s = serde_json::to_string(&c).unwrap();
        assert_eq!(serde_json::from_str::<NetConfig>(&s).unwrap(), c);
        let partial: NetConfig = serde_json::from_str(r#"{"body": {"kind": "mlp"}}"#).unwrap();
        assert_eq!(partial.body.kind, "mlp");
        assert_eq!(partial.actor, vec![64, 64]);
        assert!(serde_json::from_str::<NetConfig>(r#"{"bogus": 1}"#).is_err());
        // A body's unknown option is rejected when the network is built, naming it.
        let bad: NetConfig =
            serde_json::from_str(r#"{"body": {"kind": "omi", "gru2": 3}}"#).unwrap();
        let err = crate::ActorCritic::<f32>::new(&bad, 0)
            .unwrap_err()
            .to_string();
        assert!(err.contains("gru2"), "{err}");
        let unknown: NetConfig = serde_json::from_str(r#"{"body": {"kind": "lstm"}}"#).unwrap();
        assert!(unknown.validate().unwrap_err().to_string().contains("lstm"));
    }

    #[test]
    fn the_paper_network_is_written_as_before() {
        // The JSON of checkpoints written before bodies became a registry.
        let old = r#"{"ray_dim":60,"state_dim":4,"action_dim":2,"body":{"kind":"omi","perception":[128,64],"state":[128,64],"gru":128},"actor":[64,64],"critic":[64,64],"init_log_std":0.0}"#;
        let c: NetConfig = serde_json::from_str(old).unwrap();
        assert_eq!(c, NetConfig::default());
        assert_eq!(serde_json::to_string(&c).unwrap().len(), old.len());
    }
}
