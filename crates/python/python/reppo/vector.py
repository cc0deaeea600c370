"""`UavVectorEnv`: N UAV worlds stepped natively, as a `gymnasium.vector.VectorEnv`.

Stepping runs in Rust on ``threads`` threads with the GIL released and writes into
NumPy arrays owned by the env; observations, rewards, flags and infos are exactly what
``gymnasium.vector.SyncVectorEnv`` over ``UavEnv`` returns for the same seeds and
actions (tested), in either autoreset mode.
"""

from __future__ import annotations

import json
from typing import Any, Optional, Sequence, Union

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _reppo
from .env import (
    RESET_OPTIONS,
    _action_array,
    _check_seed,
    _scenario,
    _worlds,
    spaces_of,
)

_MODES = {
    "next_step": AutoresetMode.NEXT_STEP,
    "same_step": AutoresetMode.SAME_STEP,
    "disabled": AutoresetMode.DISABLED,
}


def _autoreset_mode(mode: Union[str, AutoresetMode]) -> AutoresetMode:
    if isinstance(mode, AutoresetMode):
        m = mode
    else:
        s = str(mode)
        m = _MODES.get(s.lower())
        if m is None:
            try:
                m = AutoresetMode(s)
            except ValueError:
                raise ValueError(
                    f"autoreset_mode must be AutoresetMode.NEXT_STEP or SAME_STEP, got {mode!r}"
                ) from None
    if m == AutoresetMode.DISABLED:
        raise ValueError("autoreset_mode DISABLED is not supported; use NEXT_STEP or SAME_STEP")
    return m


class UavVectorEnv(VectorEnv):
    """``num_envs`` UAV worlds stepped in Rust.

    Args:
        num_envs: number of worlds.
        scenario, obs_mode, nan_action, render_mode, render_width, render_height, worlds,
            **config: as for :class:`reppo.UavEnv` (``worlds``: a mixture file; each env's
            episodes fly the worlds their seeds pick, ``info["world"]`` names them).
        threads: stepping threads (results do not depend on it).
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default, as Gymnasium's own) or
            ``AutoresetMode.SAME_STEP`` (``info["final_obs"]``, ``info["final_info"]``).
        copy: return a copy of the observation buffer (default, as ``SyncVectorEnv``);
            with ``copy=False`` the returned observation array is the env's own buffer
            and is overwritten by the next ``step``/``reset``.

    ``reset(seed=s)`` seeds env ``i`` with ``s + i`` (a list gives one seed per env;
    ``None`` keeps each env's stream, seeding unseeded ones from entropy), exactly as
    ``SyncVectorEnv`` reseeds its sub-envs.

    ``step()``, or ``render()`` with a ``render_mode``, before the first ``reset()`` raises
    ``gymnasium.error.ResetNeeded`` (what ``SyncVectorEnv`` over ``gym.make`` envs
    raises); afterwards episodes restart by autoreset. ``step(None)`` or actions that are
    not numbers raise ``TypeError``, actions of the wrong size ``ValueError``, both
    naming the expected shape ``(num_envs, action_dim)``.
    """

    def __init__(
        self,
        num_envs: int,
        scenario: Optional[str] = None,
        *,
        obs_mode: str = "relative",
        nan_action: str = "zero",
        render_mode: Optional[str] = None,
        render_width: int = 600,
        render_height: int = 630,
        threads: int = 1,
        autoreset_mode: Union[str, AutoresetMode] = AutoresetMode.NEXT_STEP,
        copy: bool = True,
        worlds: Any = None,
        **config: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        worlds = _worlds(worlds)
        if worlds is None:
            scenario = _scenario(scenario, config)
        mode = _autoreset_mode(autoreset_mode)
        self._same_step = mode == AutoresetMode.SAME_STEP
        c = _reppo.VecCore(
            None if scenario is None else str(scenario),
            int(num_envs),
            config,
            obs_mode,
            nan_action,
            int(threads),
            self._same_step,
            render_mode is not None,
            worlds,
        )
        self._core = c
        self.num_envs = c.num_envs
        self.scenario = None if worlds is not None else str(scenario).lower()
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self.render_height = int(render_height)
        self.copy = bool(copy)
        self.metadata = {
            "autoreset_mode": mode,
            "render_modes": ["rgb_array"],
            "render_fps": 4,
        }
        self._cfg_kwargs = dict(config)
        #: The resolved simulator config (as :attr:`reppo.UavEnv.config`).
        self.config: dict = json.loads(c.config_json)
        mixture = c.mixture_json
        #: The mixture of worlds, or ``None`` (as :attr:`reppo.UavEnv.mixture`).
        self.mixture: Optional[dict] = None if mixture is None else json.loads(mixture)
        #: The world's contract (as :attr:`reppo.UavEnv.contract`; ``spec`` is
        #: Gymnasium's ``EnvSpec``, set by ``gymnasium.make_vec``).
        self.contract: dict = json.loads(c.contract_json)
        self.single_observation_space, self.single_action_space = spaces_of(self.contract)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        # The native buffers (the same arrays for the env's lifetime).
        self._obs = c.obs
        self._reward = c.reward
        self._term = c.terminated
        self._trunc = c.truncated
        self._flag = c.flag
        self._entropy = np.random.SeedSequence()
        self._reset_done = False

    @property
    def threads(self) -> int:
        """Stepping threads."""
        return self._core.threads

    def reset(
        self,
        *,
        seed: Optional[Union[int, Sequence[Optional[int]]]] = None,
        options: Optional[dict] = None,
    ) -> tuple[np.ndarray, dict]:
        n = self.num_envs
        if options:
            bad = sorted(set(options) - set(RESET_OPTIONS))
            if "reset_mask" in options:
                raise ValueError("options['reset_mask'] (partial reset) is not supported")
            if bad:
                raise ValueError(f"unknown reset options {bad}; known: {list(RESET_OPTIONS)}")
            if options.get("episode_seed") is not None:
                raise ValueError("options['episode_seed'] is for the single UavEnv only")
        if seed is None:
            seeds: list = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            seeds = [_check_seed(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"reset needs {n} seeds, got {len(seeds)}")
            seeds = [None if s is None else _check_seed(s) for s in seeds]
        seeded = self._core.seeded()
        for i, s in enumerate(seeds):
            if s is None and not seeded[i]:
                seeds[i] = int(self._entropy.spawn(1)[0].generate_state(1, np.uint64)[0])
        self._core.reset(seeds)
        self._reset_done = True
        return self._obs_out(), self._core.infos()

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        if not self._reset_done:
            raise ResetNeeded("Cannot call env.step() before calling env.reset()")
        shape = (self.num_envs, self._core.action_dim)
        a = np.ascontiguousarray(_action_array(actions, shape, "actions"))
        if a.shape != shape:
            if a.size != shape[0] * shape[1]:
                raise ValueError(
                    f"actions must have shape {shape} (num_envs, action_dim), "
                    f"got shape {np.shape(actions)}"
                )
            a = a.reshape(shape)
        any_final = self._core.step(a)
        infos = self._core.infos()
        if any_final:
            infos["final_obs"] = self._core.final_obs_objects()
            infos["_final_obs"] = self._flag.copy()
            infos["final_info"] = self._core.infos(final_info=True)
            infos["_final_info"] = self._flag.copy()
        return (
            self._obs_out(),
            self._reward.copy(),
            self._term.copy(),
            self._trunc.copy(),
            infos,
        )

    def _obs_out(self) -> np.ndarray:
        return self._obs.copy() if self.copy else self._obs

    def render(self) -> Optional[tuple]:
        """One `[H, W, 3]` uint8 picture per env (as `SyncVectorEnv` returns them)."""
        if self.render_mode is None:
            return None
        if not self._reset_done:
            raise ResetNeeded("Cannot call env.render() before calling env.reset()")
        return tuple(
            self._core.render(i, self.render_width, self.render_height, f"env {i}")
            for i in range(self.num_envs)
        )

    def close_extras(self, **kwargs: Any) -> None:
        pass
