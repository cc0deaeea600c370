//! The network configuration, serialisable, with the paper's Table 1 as default.

use serde::{Deserialize, Serialize};

/// What turns an observation into the features the actor and critic heads read.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Body {
    /// The OMI body: the ray part of the observation through the perception MLP, the state
    /// part through the state MLP (ReLU after every layer of both), the two feature vectors
    /// concatenated (perception first) and fed to a GRU whose state is the feature.
    Omi {
        /// Perception MLP widths (paper: 60 -> 128 -> 64).
        #[serde(default = "default_perception")]
        perception: Vec<usize>,
        /// State MLP widths (paper: 4 -> 128 -> 64).
        #[serde(default = "default_state")]
        state: Vec<usize>,
        /// GRU hidden size (paper: 128).
        #[serde(default = "default_gru")]
        gru: usize,
    },
    /// No OMI: the whole observation through one MLP (ReLU after every layer); no GRU, no
    /// hidden state.
    Mlp {
        /// Widths (paper: 64 -> 128 -> 128).
        #[serde(default = "default_mlp")]
        hidden: Vec<usize>,
    },
}

fn default_perception() -> Vec<usize> {
    vec![128, 64]
}
fn default_state() -> Vec<usize> {
    vec![128, 64]
}
fn default_gru() -> usize {
    128
}
fn default_mlp() -> Vec<usize> {
    vec![128, 128]
}

impl Body {
    /// The paper's OMI body: perception [128, 64], state [128, 64], GRU 128.
    pub fn omi_default() -> Self {
        Body::Omi {
            perception: default_perception(),
            state: default_state(),
            gru: default_gru(),
        }
    }
    /// The paper's non-OMI body: one MLP [128, 128].
    pub fn mlp_default() -> Self {
        Body::Mlp {
            hidden: default_mlp(),
        }
    }
}

impl Default for Body {
    fn default() -> Self {
        Body::omi_default()
    }
}

/// Network shape and initialisation. `Default` is the paper's re-ppo network (Table 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetConfig {
    /// Number of leading observation entries that are ray readings (60).
    pub ray_dim: usize,
    /// Number of trailing observation entries that are the UAV state (4).
    pub state_dim: usize,
    /// Action dimension (2).
    pub action_dim: usize,
    /// The feature extractor.
    pub body: Body,
    /// Actor hidden widths, Tanh after each (paper: [64, 64]).
    pub actor: Vec<usize>,
    /// Critic hidden widths, Tanh after each (paper: [64, 64]).
    pub critic: Vec<usize>,
    /// Initial value of every entry of the state-independent `log_std` (0.0).
    pub init_log_std: f64,
}

impl Default for NetConfig {
    fn default() -> Self {
        Self {
            ray_dim: 60,
            state_dim: 4,
            action_dim: 2,
            body: Body::default(),
            actor: vec![64, 64],
            critic: vec![64, 64],
            init_log_std: 0.0,
        }
    }
}

impl NetConfig {
    /// Observation width `ray_dim + state_dim`.
    pub fn obs_dim(&self) -> usize {
        self.ray_dim + self.state_dim
    }

    /// Checks that every width is positive and the layer lists are usable.
    pub fn validate(&self) -> Result<(), crate::NetError> {
        let bad = |what: &str| Err(crate::NetError::InvalidConfig(what.to_string()));
        if self.action_dim == 0 {
            return bad("action_dim must be positive");
        }
        if self.actor.contains(&0) || self.critic.contains(&0) {
            return bad("actor/critic widths must be positive");
        }
        match &self.body {
            Body::Omi {
                perception,
                state,
                gru,
            } => {
                if self.ray_dim == 0 || self.state_dim == 0 {
                    return bad("the OMI body needs ray_dim > 0 and state_dim > 0");
                }
                if perception.is_empty()
                    || state.is_empty()
                    || perception.contains(&0)
                    || state.contains(&0)
                {
                    return bad("perception/state MLPs need at least one positive width");
                }
                if *gru == 0 {
                    return bad("gru must be positive");
                }
            }
            Body::Mlp { hidden } => {
                if self.obs_dim() == 0 {
                    return bad("obs_dim must be positive");
                }
                if hidden.is_empty() || hidden.contains(&0) {
                    return bad("the MLP body needs at least one positive width");
                }
            }
        }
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
        assert_eq!(partial.body, Body::mlp_default());
        assert_eq!(partial.actor, vec![64, 64]);
        assert!(serde_json::from_str::<NetConfig>(r#"{"bogus": 1}"#).is_err());
        assert!(
            serde_json::from_str::<NetConfig>(r#"{"body": {"kind": "omi", "gru2": 3}}"#).is_err()
        );
    }
}
