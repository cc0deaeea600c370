//! One environment as the Python layer sees it: a [`UavEnv`] with its own
//! episode-seed stream, the observation mode, and (when rendering) the path flown.
//!
//! # Seeding
//! `reseed(s)` sets the stream to `SimRng::seed_from_u64(derive_seed(s, 0))`, the
//! stream of env 0 of `reppo_sim::VecEnv::new(cfg, n, s, ..)`; every episode start then
//! draws its episode seed as `next_u64() >> 1` (below `TRAIN_SEED_LIMIT`, as training
//! does), through the same [`Slot`] the learner steps. Gymnasium's `reset(seed=s)` is
//! `reseed(s)` followed by an episode start.

use crate::config::EnvWorld;
use pyo3::exceptions::PyValueError;
use pyo3::PyResult;
use rand::SeedableRng;
use reppo_sim::{
    derive_seed, AutoReset, ObsMode, Outcome, SimConfig, SimRng, Slot, SlotStep, UavEnv, Vec2,
    WorldMix,
};
use reppo_viz::SceneView;

/// What a NaN action component does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum NanAction {
    /// Counts as 0, as `reppo_sim::clip_action` does (the default).
    Zero,
    /// Raises `ValueError` and leaves the env(s) unstepped.
    Raise,
}

impl NanAction {
    /// Parses `"zero"` or `"raise"`.
    pub fn parse(s: &str) -> PyResult<Self> {
        match s {
            "zero" => Ok(Self::Zero),
            "raise" => Ok(Self::Raise),
            _ => Err(PyValueError::new_err(format!(
                "invalid `nan_action` = {s:?}: expected \"zero\" or \"raise\""
            ))),
        }
    }
}

/// Parses `"absolute"` or `"relative"` (keyword `obs_mode`).
pub fn obs_mode(s: &str) -> PyResult<ObsMode> {
    ObsMode::parse(s).ok_or_else(|| {
        PyValueError::new_err(format!(
            "invalid `obs_mode` = {s:?}: expected \"relative\" (DRPAR, the default) or \"absolute\" (eq. 6)"
        ))
    })
}

/// The info values of one step or reset (Python's `info` dict).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InfoVals {
    /// `Outcome as u8`.
    pub outcome: u8,
    /// The reward terms of the step ([`reppo_sim::REWARD_TERMS`]: avoidance, step,
    /// navigation, progress).
    pub comps: [f32; 4],
    /// The running episode's seed.
    pub episode_seed: u64,
    /// Steps taken in the running episode.
    pub steps: u32,
    /// The index of the episode's world in a mixture (0 for one world).
    pub world: u16,
}

/// One env with its seed stream: a [`Slot`], the episode core every reppo loop uses.
#[derive(Clone, Debug)]
pub struct EnvCore {
    /// The world (one env per world of a mixture) and its stream.
    pub slot: Slot,
    /// The mixture the slot flies, when it flies one.
    mix: Option<WorldMix>,
    /// Observation mode.
    pub mode: ObsMode,
    seeded: bool,
    /// Positions flown in this episode, when recording for pictures.
    pub path: Option<Vec<Vec2>>,
    obs: Vec<f32>,
}

impl EnvCore {
    /// A core for a validated world (the episode is a placeholder until a reset).
    pub fn new(world: &EnvWorld, mode: ObsMode, record_path: bool) -> Self {
        let slot = match world {
            EnvWorld::One(cfg) => Slot::with_episode(cfg, 0),
            EnvWorld::Mix(mix) => Slot::with_mixed_episode(mix, 0),
        };
        Self {
            slot,
            mix: world.mixture().cloned(),
            mode,
            seeded: false,
            path: record_path.then(Vec::new),
            obs: vec![0.0; world.spec(mode).obs_dim()],
        }
    }

    /// The world of the running episode.
    pub fn env(&self) -> &UavEnv {
        self.slot.env()
    }

    /// The mixture of worlds the core flies, when it flies one.
    pub fn mixture(&self) -> Option<&WorldMix> {
        self.mix.as_ref()
    }

    /// Whether a seed stream has been set.
    pub fn seeded(&self) -> bool {
        self.seeded
    }

    /// Restarts the episode-seed stream from `seed`.
    pub fn reseed(&mut self, seed: u64) {
        self.slot.reseed(stream_of(seed));
        self.seeded = true;
    }

    /// Starts the next episode of the stream (or `episode_seed`), returning its info.
    pub fn start(&mut self, episode_seed: Option<u64>) -> InfoVals {
        let s = self.slot.start_next(episode_seed);
        let start = self.slot.env().pose().pos;
        if let Some(p) = &mut self.path {
            p.clear();
            p.push(start);
        }
        InfoVals {
            outcome: Outcome::Running as u8,
            comps: [0.0; 4],
            episode_seed: s,
            steps: 0,
            world: self.slot.world() as u16,
        }
    }

    /// One step (no auto-reset: the Python env resets).
    pub fn step(&mut self, a: &[f32]) -> (SlotStep, InfoVals) {
        let mut unused = Vec::new();
        let st = self
            .slot
            .step(a, AutoReset::Never, self.mode, &mut self.obs, &mut unused);
        if let Some(p) = &mut self.path {
            p.push(self.slot.env().pose().pos);
        }
        (st, InfoVals::of(&st))
    }

    /// Writes the observation.
    pub fn observe(&self, out: &mut [f32]) {
        self.env().observe(self.mode, out);
    }

    /// The top-down picture of the current state, RGB8 rows from the top-left.
    pub fn render(&self, width: u32, height: u32, title: &str) -> PyResult<Vec<u8>> {
        render(self.env(), self.path.as_deref(), width, height, title)
    }
}

/// Everything an [`EnvCore`] is, for pickling: with the config, the slot's state
/// determines the future exactly.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct CoreState {
    /// The simulator config (of a mixture: its first world's).
    pub config: SimConfig,
    /// The mixture of worlds, when the env flies one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worlds: Option<WorldMix>,
    /// Observation mode.
    pub mode: ObsMode,
    /// Whether the stream was seeded.
    pub seeded: bool,
    /// The slot.
    pub slot: reppo_sim::SlotSnapshot,
    /// The recorded path, if recording.
    pub path: Option<Vec<Vec2>>,
}

impl EnvCore {
    /// The state to pickle.
    pub fn state(&self) -> CoreState {
        CoreState {
            config: match &self.mix {
                Some(m) => m.first().clone(),
                None => self.env().config().clone(),
            },
            worlds: self.mix.clone(),
            mode: self.mode,
            seeded: self.seeded,
            slot: self.slot.snapshot(),
            path: self.path.clone(),
        }
    }

    /// The world of a pickled state.
    pub fn world_of(state: &CoreState) -> EnvWorld {
        match &state.worlds {
            Some(m) => EnvWorld::Mix(m.clone()),
            None => EnvWorld::One(state.config.clone()),
        }
    }

    /// A core in `state` (a validated config is re-checked first).
    pub fn from_state(state: CoreState) -> PyResult<Self> {
        match &state.worlds {
            Some(m) => m.validate(),
            None => state.config.validate(),
        }
        .map_err(|e| PyValueError::new_err(format!("pickled env: {e}")))?;
        let world = Self::world_of(&state);
        let mut core = EnvCore::new(&world, state.mode, state.path.is_some());
        core.slot
            .check_snapshot(&state.slot)
            .map_err(|e| PyValueError::new_err(format!("pickled env: its snapshot holds {e}")))?;
        core.slot.restore(&state.slot);
        core.seeded = state.seeded;
        core.path = state.path;
        Ok(core)
    }
}

/// The stream `reseed(s)` gives: that of env 0 of `VecEnv::new(cfg, n, s, ..)`.
pub fn stream_of(seed: u64) -> SimRng {
    SimRng::seed_from_u64(derive_seed(seed, 0))
}

impl InfoVals {
    /// The info of a step.
    pub fn of(st: &SlotStep) -> Self {
        InfoVals {
            outcome: st.outcome as u8,
            comps: st.components.terms(),
            episode_seed: st.episode_seed,
            steps: st.episode_steps,
            world: st.world,
        }
    }
}

/// What a front end needs to build its spaces and info from a world's [`EnvSpec`], as
/// JSON: the widths, `obs_low` / `obs_high` (every observation number's bounds), the names
/// of the ray features, state numbers, action numbers and reward terms.
pub fn spec_json(spec: &reppo_sim::EnvSpec) -> String {
    let (low, high) = spec.obs_bounds();
    let mut contract = serde_json::json!({
        "rays": spec.rays,
        "ray_features": spec.ray_feature_names(),
        "state": spec.state_names(),
        "actions": spec.action_names(),
        "reward_terms": reppo_sim::REWARD_TERMS,
        "obs_mode": spec.obs_mode.name(),
        "obs_dim": spec.obs_dim(),
        "obs_low": low,
        "obs_high": high,
    });
    // Only a world with a map observation names it, so every other contract is as before.
    if spec.map_window > 0 {
        contract["map_window"] = spec.map_window.into();
        contract["map_channels"] = reppo_sim::map::WINDOW_CHANNELS.as_slice().into();
    }
    // And only a world with a guide (`[guide]`) names its numbers.
    if spec.guide_dim > 0 {
        contract["guide"] = reppo_sim::explore::GUIDE_FEATURES.as_slice().into();
    }
    contract.to_string()
}

/// The top-down picture of `env` with the flown `path`, RGB8 rows from the top-left.
pub fn render(
    env: &UavEnv,
    path: Option<&[Vec2]>,
    width: u32,
    height: u32,
    title: &str,
) -> PyResult<Vec<u8>> {
    if !(64..=4096).contains(&width) || !(64..=4096).contains(&height) {
        return Err(PyValueError::new_err(format!(
            "render size {width}x{height} must be within 64..=4096 pixels per side"
        )));
    }
    let scene = reppo_sim::SceneDesc::of(env);
    let view = SceneView {
        uav: Some((env.pose(), env.hits().to_vec())),
        path: path.map(<[Vec2]>::to_vec).unwrap_or_default(),
        title: title.to_string(),
        width,
        height,
    };
    reppo_viz::render_scene_rgb(&scene, &view)
        .map_err(|e| PyValueError::new_err(format!("render failed: {e}")))
}

/// Checks an action batch for NaN under [`NanAction::Raise`].
pub fn check_nan(actions: &[f32], width: usize, policy: NanAction) -> PyResult<()> {
    if policy == NanAction::Raise {
        if let Some(i) = actions.iter().position(|a| a.is_nan()) {
            return Err(PyValueError::new_err(format!(
                "action of env {} has a NaN component (index {}); nan_action=\"raise\"",
                i / width,
                i % width
            )));
        }
    }
    Ok(())
}
