"""`UavEnv`: one RE-PPO UAV world as a `gymnasium.Env`.

See the package README (crates/python/README.md) for the keyword scheme, seeding,
NaN actions and the observation layout.
"""

from __future__ import annotations

import json
import os
from typing import Any, Optional, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _reppo

#: Outcome names by code (the sim's `Outcome` enum).
OUTCOMES = ("running", "success", "collision", "timeout")
_OUTCOME_ARRAY = np.array(OUTCOMES, dtype=object)

#: Keyword arguments that are env options rather than config fields.
ENV_OPTIONS = ("obs_mode", "nan_action", "render_mode", "render_width", "render_height")

#: Keys `reset(options=...)` understands.
RESET_OPTIONS = ("episode_seed",)

_U64 = 1 << 64


def _check_seed(seed: Any, what: str = "seed") -> int:
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{what} must be an int, got {type(seed).__name__}")
    seed = int(seed)
    if not 0 <= seed < _U64:
        raise ValueError(f"{what} must be in [0, 2**64), got {seed}")
    return seed


def observation_space(obs_dim: int, obs_mode: str, state_dim: int = 4) -> spaces.Box:
    """The observation space: per ray `(void, obstacle, target, d)` in [0, 1], then
    `(x/H, y/H, v/C, theta/pi)`; x and y lie in [-1, 1] (absolute) or [-2, 2] (relative
    to the episode start), v in [0, 1], theta in [-1, 1]. At free altitude the state is
    `(x/H, y/H, z/Z, v/C, theta/pi, v_z/C_z)` with z in [0, 1] (absolute) or [-1, 1]
    (relative) and v_z in [-1, 1]."""
    rays = obs_dim - state_dim
    low = np.zeros(obs_dim, dtype=np.float32)
    high = np.ones(obs_dim, dtype=np.float32)
    rel = obs_mode == "relative"
    xy = 2.0 if rel else 1.0
    if state_dim == 6:
        low[rays:] = (-xy, -xy, -1.0 if rel else 0.0, 0.0, -1.0, -1.0)
        high[rays:] = (xy, xy, 1.0, 1.0, 1.0, 1.0)
    else:
        low[rays:] = (-xy, -xy, 0.0, -1.0)
        high[rays:] = (xy, xy, 1.0, 1.0)
    return spaces.Box(low=low, high=high, dtype=np.float32)


def action_space(action_dim: int = 2) -> spaces.Box:
    """`(a0, a1)` in [-1, 1]: speed `C (a0 + 1) / 2` and turn `a1 * max_turn` (eq. 5);
    at free altitude also `a2`, the climb `a2 * C_z`."""
    if action_dim == 3:
        return spaces.Box(low=-1.0, high=1.0, shape=(3,), dtype=np.float32)
    return spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)


def _info(outcome: int, av: float, st: float, nav: float, episode_seed: int, steps: int) -> dict:
    return {
        "outcome": OUTCOMES[outcome],
        "is_success": outcome == 1,
        "reward_avoidance": av,
        "reward_step": st,
        "reward_navigation": nav,
        "episode_seed": episode_seed,
        "steps": steps,
    }


def _scenario(scenario: Optional[str], config: dict) -> str:
    """The scenario: as given, else ``"scene"`` when a ``scene`` keyword is given, else
    ``"b"``; a ``scene`` path-like is passed on as ``str``."""
    if "scene" in config and isinstance(config["scene"], os.PathLike):
        config["scene"] = os.fspath(config["scene"])
    if scenario is None:
        return "scene" if "scene" in config else "b"
    return str(scenario)


class UavEnv(gym.Env):
    """One UAV with 15 ray sensors looking for a target (paper: RE-PPO).

    Args:
        scenario: ``"a"`` (empty arena), ``"b"`` (pillars, the default), ``"city"`` or
            ``"scene"`` (the default when ``scene`` is given).
        scene: for scenario ``"scene"``: a scene file path (TOML or JSON) or the scene
            as a dict (the file's schema, ``docs/SCENES.md``).
        obs_mode: ``"relative"`` (DRPAR, the default and the paper's method) or
            ``"absolute"`` (eq. 6).
        nan_action: ``"zero"`` (default: a NaN action component counts as 0, as the
            simulator's ``clip_action``) or ``"raise"`` (``ValueError``, env unchanged).
        render_mode: ``None`` or ``"rgb_array"``.
        render_width, render_height: picture size in pixels.
        **config: simulator config fields as ``section_field=value`` (``sensor_rays=15``,
            ``reward_lambda2=0.01``, ``episode_max_steps=500``, ``layout_seed=3``) or a
            whole section as a dict (``sensor={"rays": 15}``). Unknown names raise
            ``TypeError``; invalid values ``ValueError`` naming the field.

    Actions outside [-1, 1] are clipped. ``reset(seed=s)`` restarts the episode-seed
    stream from ``s``; ``reset(options={"episode_seed": k})`` plays episode ``k`` exactly.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        scenario: Optional[str] = None,
        *,
        obs_mode: str = "relative",
        nan_action: str = "zero",
        render_mode: Optional[str] = None,
        render_width: int = 600,
        render_height: int = 630,
        **config: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        scenario = _scenario(scenario, config)
        self._core = _reppo.Env(str(scenario), config, obs_mode, nan_action, render_mode is not None)
        self.scenario = str(scenario).lower()
        self.obs_mode = obs_mode
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self.render_height = int(render_height)
        #: The resolved simulator config (a dict of sections, as `reppo` TOML).
        self.config: dict = json.loads(self._core.config_json)
        self.observation_space = observation_space(
            self._core.obs_dim, obs_mode, self._core.state_dim
        )
        self.action_space = action_space(self._core.action_dim)

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict] = None
    ) -> tuple[np.ndarray, dict]:
        if seed is not None:
            seed = _check_seed(seed)
        super().reset(seed=seed)
        episode_seed = None
        if options:
            bad = sorted(set(options) - set(RESET_OPTIONS))
            if bad:
                raise ValueError(f"unknown reset options {bad}; known: {list(RESET_OPTIONS)}")
            if options.get("episode_seed") is not None:
                episode_seed = _check_seed(options["episode_seed"], "options['episode_seed']")
        if seed is not None:
            self._core.reseed(seed)
        elif not self._core.seeded:
            self._core.reseed(int(self.np_random.integers(0, 2**63)))
        obs, ep = self._core.reset(episode_seed)
        return obs, _info(0, 0.0, 0.0, 0.0, ep, 0)

    def step(
        self, action: Any
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict]:
        a = np.asarray(action, dtype=np.float32).reshape(-1)
        dim = self._core.action_dim
        if a.shape != (dim,):
            raise ValueError(f"action must have {dim} components, got shape {np.shape(action)}")
        obs, r, term, trunc, oc, av, st, nav, steps = self._core.step(*(float(x) for x in a))
        return obs, r, term, trunc, _info(oc, av, st, nav, self._core.episode_seed, steps)

    def render(self) -> Optional[np.ndarray]:
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array'")
            return None
        if self.scenario == "scene":
            label = f"Scene {self.config.get('scene', {}).get('name', '')}".rstrip()
        elif self.scenario == "city":
            label = "Scenario City"
        else:
            label = f"Scenario {self.scenario.upper()}"
        title = f"{label}  step {self._core.steps}"
        return self._core.render(self.render_width, self.render_height, title)

    # Read-only views of the world, for scripts and plots.
    @property
    def pose(self) -> tuple[float, float, float, float]:
        """`(x, y, heading, speed)` of the UAV."""
        return self._core.pose

    @property
    def target(self) -> tuple[float, float]:
        """`(x, y)` of the target."""
        return self._core.target

    @property
    def episode_seed(self) -> int:
        """The running episode's seed."""
        return self._core.episode_seed
