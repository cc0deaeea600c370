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
from gymnasium.error import ResetNeeded

from . import _reppo

#: Outcome names by code (the sim's `Outcome` enum).
OUTCOMES = tuple(_reppo.OUTCOMES)
_OUTCOME_ARRAY = np.array(OUTCOMES, dtype=object)

#: Keyword arguments that are env options rather than config fields.
ENV_OPTIONS = ("obs_mode", "nan_action", "render_mode", "render_width", "render_height", "worlds")

#: Keys `reset(options=...)` understands.
RESET_OPTIONS = ("episode_seed",)

#: The reward terms, in order: each step's ``info`` has ``reward_<term>`` for each, and
#: they sum to the reward (the simulator's ``REWARD_TERMS``; ``progress`` is zero unless
#: the reward set has ``P``).
REWARD_TERMS = tuple(_reppo.REWARD_TERMS)

_U64 = 1 << 64

#: The scene of ``reppo/UAV-Scene-v0`` (scenario ``"scene"``) when no ``scene=`` is
#: given: the corridor maze of ``examples/scenes/maze.toml``, shipped in the package.
DEFAULT_SCENE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "scenes", "maze.toml")

#: The mixture of ``reppo/UAV-Mix-v0`` when no ``worlds=`` is given: the five worlds of
#: ``examples/worlds/mix.toml`` (b, b-far, maze, forest, city), shipped in the package.
DEFAULT_WORLDS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "worlds", "mix.toml")


def _check_seed(seed: Any, what: str = "seed") -> int:
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{what} must be an int, got {type(seed).__name__}")
    seed = int(seed)
    if not 0 <= seed < _U64:
        raise ValueError(f"{what} must be in [0, 2**64), got {seed}")
    return seed


def spaces_of(contract: dict) -> tuple[spaces.Box, spaces.Box]:
    """The observation and action spaces of a world, built from its native contract
    (``EnvSpec``, :attr:`UavEnv.contract`): every observation number's bounds as the
    simulator states them (per ray ``(void, obstacle, target, d)`` in [0, 1], then the
    state, e.g. ``x/H, y/H`` in [-1, 1] absolute or [-2, 2] relative to the episode start,
    ``v/C`` in [0, 1], ``theta/pi`` in [-1, 1]; docs/ENVIRONMENT.md), and one [-1, 1]
    number per action component (``speed``, ``turn``, at free altitude ``climb``)."""
    if isinstance(contract, str):
        contract = json.loads(contract)
    obs = spaces.Box(
        low=np.asarray(contract["obs_low"], dtype=np.float32),
        high=np.asarray(contract["obs_high"], dtype=np.float32),
        dtype=np.float32,
    )
    act = spaces.Box(low=-1.0, high=1.0, shape=(len(contract["actions"]),), dtype=np.float32)
    return obs, act


def _info(outcome: int, terms: tuple, episode_seed: int, steps: int) -> dict:
    """A step's ``info``: its outcome, each reward term as ``reward_<term>`` (the
    simulator's ``REWARD_TERMS``: avoidance, step, navigation, progress; they sum to the
    reward), the episode's seed and steps so far."""
    info = {"outcome": OUTCOMES[outcome], "is_success": outcome == 1}
    for name, value in zip(REWARD_TERMS, terms):
        info[f"reward_{name}"] = value
    info["episode_seed"] = episode_seed
    info["steps"] = steps
    return info


def _worlds(worlds: Any) -> Optional[str]:
    """A ``worlds`` keyword (a mixture file's path, ``str`` or ``os.PathLike``) as
    ``str``; ``None`` is not given."""
    if worlds is None:
        return None
    if isinstance(worlds, os.PathLike):
        return os.fspath(worlds)
    if not isinstance(worlds, str):
        raise TypeError(
            f"keyword `worlds` takes a mixture file path (docs/WORLDS.md), got {type(worlds).__name__}"
        )
    return worlds


def _scenario(scenario: Optional[str], config: dict) -> str:
    """The scenario: as given, else ``"scene"`` when a ``scene`` keyword is given, else
    ``_reppo.DEFAULT_SCENARIO`` (``"b"``, the default of ``reppo train`` and ``reppo env``
    too); a ``scene`` path-like is passed on as ``str``. ``scene=None`` counts as not
    given, and scenario ``"scene"`` without a scene gets :data:`DEFAULT_SCENE`."""
    if "scene" in config and config["scene"] is None:
        del config["scene"]
    if "scene" in config and isinstance(config["scene"], os.PathLike):
        config["scene"] = os.fspath(config["scene"])
    if scenario is None:
        return "scene" if "scene" in config else _reppo.DEFAULT_SCENARIO
    scenario = str(scenario)
    if scenario.lower() == "scene" and "scene" not in config:
        config["scene"] = DEFAULT_SCENE
    return scenario


def _not_numbers(action: Any, shape: tuple, what: str) -> TypeError:
    shown = repr(action)
    if len(shown) > 80:
        shown = shown[:77] + "..."
    return TypeError(
        f"{what} must be numbers of shape {shape} (float32 in [-1, 1]), "
        f"got {type(action).__name__}: {shown}"
    )


def _action_array(action: Any, shape: tuple, what: str = "action") -> np.ndarray:
    """``action`` as a float32 array. ``None``, strings, booleans, objects and ``None``
    components (which NumPy would turn into NaN) raise ``TypeError`` naming ``what`` and
    the expected shape."""
    if isinstance(action, np.ndarray) and action.dtype.kind in "fiu":
        return np.asarray(action, dtype=np.float32)
    if action is None:
        raise TypeError(f"{what} must be numbers of shape {shape} (float32 in [-1, 1]), got None")
    try:
        raw = np.asarray(action)
    except (TypeError, ValueError):  # ragged sequences
        raise _not_numbers(action, shape, what) from None
    if raw.dtype.kind not in "fiu":
        raise _not_numbers(action, shape, what)
    return raw.astype(np.float32, copy=False)


class UavEnv(gym.Env):
    """One UAV with 15 ray sensors looking for a target (paper: RE-PPO).

    Args:
        scenario: ``"a"`` (empty arena), ``"b"`` (pillars, the default), ``"city"`` or
            ``"scene"`` (the default when ``scene`` is given), or any other registered
            world (``reppo env worlds``).
        scene: for scenario ``"scene"``: a scene file path (TOML or JSON) or the scene
            as a dict (the file's schema, ``docs/SCENES.md``). Without it (or with
            ``scene=None``), scenario ``"scene"`` (``reppo/UAV-Scene-v0``) plays the
            embedded example :data:`DEFAULT_SCENE`, the corridor maze of
            ``examples/scenes/maze.toml`` (40 m x 40 m, name ``"maze"``).
        obs_mode: ``"relative"`` (DRPAR, the default and the paper's method) or
            ``"absolute"`` (eq. 6).
        nan_action: ``"zero"`` (default: a NaN action component counts as 0, as the
            simulator's ``clip_action``) or ``"raise"`` (``ValueError``, env unchanged).
        render_mode: ``None`` or ``"rgb_array"``.
        render_width, render_height: picture size in pixels.
        worlds: a mixture file (docs/WORLDS.md, as ``reppo train --worlds``): every
            episode flies the world its seed picks, in proportion to the weights. It names
            its own worlds: no ``scenario``, ``scene`` or config keyword goes with it.
            ``info["world"]`` names the episode's world; :attr:`mixture` lists them.
        **config: simulator config fields as ``section_field=value`` (``sensor_rays=15``,
            ``reward_lambda2=0.01``, ``episode_max_steps=500``, ``layout_seed=3``) or a
            whole section as a dict (``sensor={"rays": 15}``). Unknown names raise
            ``TypeError``; invalid values ``ValueError`` naming the field.

    Attributes:
        contract: the world's contract (the simulator's ``EnvSpec``): widths, every
            observation number's bounds (``obs_low``, ``obs_high``) and the names of the
            ray features, state numbers, action components and reward terms; the spaces
            and ``info`` are built from it. (``spec`` is Gymnasium's ``EnvSpec``: ``None``
            for an env built directly, the registration's after ``gymnasium.make``.)
        config: the resolved simulator config (a dict of sections; of a mixture, its
            first world's, whose contract every other world matches).
        mixture: the mixture of worlds (``name``, ``entries``: each world's ``name``,
            ``weight`` and ``sim`` config), or ``None``.

    Actions outside [-1, 1] are clipped; an action that is not numbers (``None``, a
    string, ``None`` components) raises ``TypeError`` and one with the wrong number of
    components ``ValueError``, both naming the expected shape. ``reset(seed=s)``
    restarts the episode-seed stream from ``s``; ``reset(options={"episode_seed": k})``
    plays episode ``k`` exactly.

    Order (Gymnasium's ``OrderEnforcing``, here on the unwrapped env too): ``step()``, or
    ``render()`` with a ``render_mode``, before the first ``reset()`` raises
    ``gymnasium.error.ResetNeeded``.
    Stepping on after an episode ended (``terminated`` or ``truncated``) without a reset
    is allowed, as in Gymnasium's own envs: it warns once per episode and keeps scoring
    the final pose (the simulator's ``UavEnv::step``); call ``reset()`` instead.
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
        worlds: Any = None,
        **config: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        worlds = _worlds(worlds)
        if worlds is None:
            scenario = _scenario(scenario, config)
        record = render_mode is not None
        self._core = _reppo.Env(
            None if scenario is None else str(scenario), config, obs_mode, nan_action, record, worlds
        )
        #: The scenario (``None`` for a mixture of worlds: see :attr:`mixture`).
        self.scenario: Optional[str] = None if worlds is not None else str(scenario).lower()
        self.obs_mode = obs_mode
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self.render_height = int(render_height)
        #: The resolved simulator config (a dict of sections, as `reppo` TOML).
        self.config: dict = json.loads(self._core.config_json)
        mixture = self._core.mixture_json
        #: The mixture of worlds, or ``None``.
        self.mixture: Optional[dict] = None if mixture is None else json.loads(mixture)
        self._world_names = None if self.mixture is None else [e["name"] for e in self.mixture["entries"]]
        #: The world's contract: widths, bounds, and the names of the ray features,
        #: state numbers, action components and reward terms.
        self.contract: dict = json.loads(self._core.contract_json)
        self.observation_space, self.action_space = spaces_of(self.contract)
        # Order enforcement: whether reset() was called, and whether the running
        # episode has ended (terminated or truncated) and been warned about.
        self._has_reset = False
        self._ended = False
        self._warned_ended = False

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
        self._has_reset = True
        self._ended = False
        self._warned_ended = False
        return obs, self._with_world(_info(0, (0.0,) * len(REWARD_TERMS), ep, 0))

    def _with_world(self, info: dict) -> dict:
        """``info`` with the name of the episode's world, in a mixture."""
        if self._world_names is not None:
            info["world"] = self._world_names[self._core.world]
        return info

    def step(
        self, action: Any
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict]:
        if not self._has_reset:
            raise ResetNeeded("Cannot call env.step() before calling env.reset()")
        dim = self._core.action_dim
        a = _action_array(action, (dim,)).reshape(-1)
        if a.shape != (dim,):
            raise ValueError(
                f"action must have {dim} components (shape ({dim},)), got shape {np.shape(action)}"
            )
        if self._ended and not self._warned_ended:
            self._warned_ended = True
            gym.logger.warn(
                "step() called after the episode ended (terminated or truncated) without "
                "reset(): the UAV keeps its final pose and the step is scored there; call "
                "reset() to start the next episode"
            )
        obs, r, term, trunc, oc, av, st, nav, prog, steps = self._core.step(*(float(x) for x in a))
        if term or trunc:
            self._ended = True
        info = _info(oc, (av, st, nav, prog), self._core.episode_seed, steps)
        return obs, r, term, trunc, self._with_world(info)

    def render(self) -> Optional[np.ndarray]:
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array'")
            return None
        if not self._has_reset:
            raise ResetNeeded("Cannot call env.render() before calling env.reset()")
        if self.mixture is not None:
            label = f"Mixture {self.mixture['name']}: {self.world}"
        elif self.scenario == "scene":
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

    @property
    def world(self) -> Optional[str]:
        """The name of the running episode's world in a mixture (``None`` for one world)."""
        return None if self._world_names is None else self._world_names[self._core.world]
