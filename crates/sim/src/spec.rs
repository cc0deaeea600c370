//! The observation and action contract between the world and whatever acts in it.
//!
//! The simulator produces an [`EnvSpec`]; the network and the learner are built from it
//! and check it, so every width in the system comes from one place and a mismatch is an
//! error when things are put together, never a silent misalignment of rows.
//!
//! It depends on nothing else in the crate, so the config, the env and the front ends
//! all import it without a circle.

use serde::{Deserialize, Serialize};

/// Which state part the observation carries (eq. 6 or DRPAR's eqs. 19-20).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObsMode {
    /// `(x, y, v, theta)` in world coordinates (eq. 6).
    #[default]
    Absolute,
    /// `(x - x0, y - y0, v, wrap(theta - theta0))` relative to the episode's start (DRPAR).
    Relative,
}

impl ObsMode {
    /// Both modes.
    pub const ALL: [ObsMode; 2] = [ObsMode::Absolute, ObsMode::Relative];

    /// The name in configs, checkpoints' metadata, ONNX metadata and Python (`absolute`,
    /// `relative`): the one spelling of the mode.
    pub fn name(self) -> &'static str {
        match self {
            ObsMode::Absolute => "absolute",
            ObsMode::Relative => "relative",
        }
    }

    /// The mode of an [`ObsMode::name`].
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// Numbers per ray reading of the paper's encoding (eq. 2): the one-hot `(void,
/// obstacle, target)` and the distance over the ray length. Another encoding
/// (`sensor.encoding`) has its own width: [`EnvSpec::ray_features`].
pub const RAY_FEATURES: usize = 4;

/// Numbers in the planar UAV state (eq. 6): `(x, y, v, theta)`.
pub const PLANAR_STATE_DIM: usize = 4;

/// Numbers in a planar action (eq. 5): speed and turn, each in `[-1, 1]`.
pub const PLANAR_ACTION_DIM: usize = 2;

/// Numbers in the space UAV state (free altitude): `(x, y, z, v, theta, v_z)`.
pub const SPACE_STATE_DIM: usize = 6;

/// Numbers in a space action: speed, turn and climb, each in `[-1, 1]`.
pub const SPACE_ACTION_DIM: usize = 3;

/// Names of the numbers of one ray reading of the paper's encoding, in order.
pub const RAY_FEATURE_NAMES: [&str; RAY_FEATURES] = ["void", "obstacle", "target", "distance"];

/// Names of the reward terms, in the order of [`crate::RewardComponents::terms`]: the
/// paper's three (eqs. 22-24) and the progressive term. Python's `info` has them as
/// `reward_<name>`, `episodes.csv` as columns.
pub const REWARD_TERMS: [&str; 4] = ["avoidance", "step", "navigation", "progress"];

/// Shapes of what a world observes and accepts.
///
/// An observation is `[rays * ray_features | state_dim | guide_dim | map_dim]`: the ray
/// readings first (ray order in [`crate::RaySensor`]), then the UAV state, then (with
/// `[guide]`) the guide's waypoint, then (with `[map]`) the map window, last so that a
/// body that reads the window apart finds it at the end. An action is `action_dim`
/// numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct EnvSpec {
    /// Rays of the sensor.
    pub rays: usize,
    /// Numbers per ray.
    pub ray_features: usize,
    /// Numbers in the state part.
    pub state_dim: usize,
    /// Numbers per action.
    pub action_dim: usize,
    /// Which state the observation carries (eq. 6 or DRPAR's start-relative state).
    pub obs_mode: ObsMode,
    /// How the ray readings are written (`ray_features` is its width).
    pub encoding: crate::ray_encoding::RayEncodingKind,
    /// The bound on the absolute `|x / S|` and `|y / S|` (twice it relative to the start):
    /// 1 at the paper's scale `S = H`, more when `state.position_scale` is below the
    /// world's half size (see [`crate::SimConfig::position_scale`]). Not a width.
    #[serde(default = "one")]
    pub position_reach: u32,
    /// Cells a side of the map window after the state (`[map]`,
    /// [`crate::map::MapObsConfig`]); 0, and not written, without one.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub map_window: u32,
    /// Numbers of the guide's waypoint after the state (`[guide]`,
    /// [`crate::explore::GUIDE_DIM`]); 0, and not written, without one.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub guide_dim: u32,
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

fn one() -> u32 {
    1
}

/// Two contracts that should agree do not.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{what}: expected {expected}, got {got}")]
pub struct SpecMismatch {
    /// Which width, e.g. `observation width of the network`.
    pub what: String,
    /// The value the world's spec gives.
    pub expected: String,
    /// The value found.
    pub got: String,
}

impl EnvSpec {
    /// Numbers of the ray part of an observation.
    pub fn ray_dim(&self) -> usize {
        self.rays * self.ray_features
    }
    /// Numbers per observation.
    pub fn obs_dim(&self) -> usize {
        self.ray_dim() + self.net_state_dim()
    }

    /// Numbers of the map window (`4 * map_window^2`; 0 without a map observation).
    pub fn map_dim(&self) -> usize {
        crate::map::WINDOW_CHANNELS.len() * (self.map_window as usize).pow(2)
    }

    /// Numbers a network reads after the rays: the state, the guide's waypoint, then the
    /// map window (a body embeds them together, so a map- or guide-reading pilot needs no
    /// new body).
    pub fn net_state_dim(&self) -> usize {
        self.state_dim + self.guide_dim as usize + self.map_dim()
    }

    /// Whether this is the free-altitude contract (state `(x, y, z, v, theta, v_z)`,
    /// actions `(speed, turn, climb)`) rather than the plane's.
    pub fn is_space(&self) -> bool {
        self.state_dim == SPACE_STATE_DIM
    }

    /// Names of the numbers of one ray reading, in order (the encoding's).
    pub fn ray_feature_names(&self) -> &'static [&'static str] {
        self.encoding.encoding().features()
    }

    /// Names of the state numbers, in order (`x`, `y`, `v`, `theta`; at free altitude
    /// `x`, `y`, `z`, `v`, `theta`, `v_z`), each divided by its scale
    /// (docs/ENVIRONMENT.md).
    pub fn state_names(&self) -> &'static [&'static str] {
        if self.is_space() {
            &["x", "y", "z", "v", "theta", "v_z"]
        } else {
            &["x", "y", "v", "theta"]
        }
    }

    /// Names of the action numbers, in order: `speed` and `turn` (eq. 5), at free
    /// altitude also `climb`; each lies in `[-1, 1]`.
    pub fn action_names(&self) -> &'static [&'static str] {
        if self.action_dim == SPACE_ACTION_DIM {
            &["speed", "turn", "climb"]
        } else {
            &["speed", "turn"]
        }
    }

    /// The bounds of every observation number, `(low, high)`, each [`Self::obs_dim`]
    /// long: ray readings within their encoding's bounds (`[0, 1]` for the paper's); `x / S` and `y / S` in `[-R, R]` (absolute) or
    /// `[-2R, 2R]` (relative to the episode's start), `R` the [`Self::position_reach`]
    /// (1 at the paper's scale `S = H`); `v / C` in `[0, 1]`; `theta / pi` in
    /// `[-1, 1]`; at free altitude `z / Z` in `[0, 1]` (absolute) or `[-1, 1]` (relative)
    /// and `v_z / C_z` in `[-1, 1]`. Every observation the env produces lies inside
    /// (tested over random flights in every world and mode).
    pub fn obs_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let per_ray = self.encoding.encoding().bounds();
        let (mut low, mut high) = (Vec::new(), Vec::new());
        for _ in 0..self.rays {
            low.extend(per_ray.iter().map(|b| b.0));
            high.extend(per_ray.iter().map(|b| b.1));
        }
        let rel = self.obs_mode == ObsMode::Relative;
        let reach = self.position_reach as f32;
        let xy = if rel { 2.0 * reach } else { reach };
        for name in self.state_names() {
            let (lo, hi) = match *name {
                "x" | "y" => (-xy, xy),
                "z" if rel => (-1.0, 1.0),
                "z" | "v" => (0.0, 1.0),
                _ => (-1.0, 1.0), // theta, v_z
            };
            low.push(lo);
            high.push(hi);
        }
        // The guide: a flag, the bearing's cosine and sine, a distance share, a flag.
        let guide = self.guide_dim as usize;
        if guide > 0 {
            debug_assert_eq!(guide, crate::explore::GUIDE_DIM);
            low.extend([0.0, -1.0, -1.0, 0.0, 0.0]);
            high.extend([1.0; crate::explore::GUIDE_DIM]);
        }
        // The map window's flags are 0 or 1.
        low.resize(low.len() + self.map_dim(), 0.0);
        high.resize(high.len() + self.map_dim(), 1.0);
        (low, high)
    }

    /// Checks that `other` (e.g. what a network or checkpoint was built for) has the same
    /// widths, naming the first that differs; `whose` says whose spec `other` is.
    pub fn check_widths(&self, other: &EnvSpec, whose: &str) -> Result<(), SpecMismatch> {
        let pairs = [
            ("ray readings", self.ray_dim(), other.ray_dim()),
            ("state", self.state_dim, other.state_dim),
            ("guide", self.guide_dim as usize, other.guide_dim as usize),
            ("map window", self.map_dim(), other.map_dim()),
            ("action", self.action_dim, other.action_dim),
        ];
        for (what, want, got) in pairs {
            if want != got {
                return Err(SpecMismatch {
                    what: format!("{what} width of {whose}"),
                    expected: want.to_string(),
                    got: got.to_string(),
                });
            }
        }
        if self.encoding != other.encoding {
            return Err(SpecMismatch {
                what: format!("ray encoding (sensor.encoding) of {whose}"),
                expected: self.encoding.name().to_string(),
                got: other.encoding.name().to_string(),
            });
        }
        Ok(())
    }
}
