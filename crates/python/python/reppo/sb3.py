"""The native vector env for Stable-Baselines3: :class:`UavVecEnv`, an SB3 ``VecEnv``
over :class:`reppo.UavVectorEnv` (all envs stepped in Rust, GIL released), so SB3's
algorithms train on it as on ``DummyVecEnv`` over single :class:`reppo.UavEnv` s, with
the same observations, rewards, dones and infos for the same seeds and actions (tested),
without stepping each env from Python.

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    from reppo.sb3 import UavVecEnv

    venv = VecMonitor(UavVecEnv(8, "b", seed=1))        # any UavVectorEnv keyword
    PPO("MlpPolicy", venv, seed=1).learn(100_000)

SB3's ``VecEnv`` semantics: every env resets itself in the step that ends its episode
(the native env's ``AutoresetMode.SAME_STEP``); that step's info is the ending step's,
with ``terminal_observation`` (its last observation) and ``TimeLimit.truncated`` (the
step limit, not a success or a collision, ended it), and the new episode's reset info is
in ``reset_infos``. ``VecMonitor`` adds the ``episode`` statistics SB3 logs.

Needs ``stable-baselines3`` (and so PyTorch); ``import reppo`` never imports this module.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError as e:  # pragma: no cover - exercised where SB3 is absent
    raise ImportError(
        "reppo.sb3 needs stable-baselines3 (pip install stable-baselines3); "
        "reppo itself does not"
    ) from e

from gymnasium.vector import AutoresetMode

from .vector import UavVectorEnv

__all__ = ["UavVecEnv"]

#: The batched info's entries that are not per-env values.
_NOT_VALUES = ("final_obs", "final_info")


def _per_env(infos: dict, n: int) -> list[dict]:
    """A Gymnasium batched info (arrays with ``_key`` masks) as one dict per env."""
    out: list[dict] = [{} for _ in range(n)]
    for key, values in infos.items():
        if key.startswith("_") or key in _NOT_VALUES:
            continue
        mask = infos.get(f"_{key}")
        for i in range(n):
            if mask is None or mask[i]:
                v = values[i]
                out[i][key] = v.item() if isinstance(v, np.generic) else v
    return out


class UavVecEnv(VecEnv):
    """``num_envs`` UAV worlds as one Stable-Baselines3 ``VecEnv``, stepped natively.

    Args:
        num_envs: number of envs.
        scenario: as for :class:`reppo.UavEnv` (``None``: the default world, or the
            mixture of ``worlds=``).
        seed: seeds the first reset: env ``i`` gets ``seed + i`` (as SB3's
            ``make_vec_env(seed=...)``); ``None`` leaves it to SB3's ``seed()`` (which
            ``PPO(seed=...)`` calls) or to entropy.
        **kwargs: any other :class:`reppo.UavVectorEnv` keyword (``threads``,
            ``obs_mode``, ``worlds``, ``render_mode``, config fields such as
            ``sensor_rays=9``), except ``autoreset_mode`` (SB3's semantics need
            ``SAME_STEP``) and ``copy``.

    The native env is :attr:`vector_env`; its contract, config and mixture are also
    reachable through SB3's ``get_attr`` (one value per env, the same for all).
    """

    def __init__(self, num_envs: int, scenario: Optional[str] = None, *, seed: Optional[int] = None, **kwargs: Any):
        for key in ("autoreset_mode", "copy"):
            if key in kwargs:
                raise TypeError(
                    f"UavVecEnv sets `{key}` itself (SB3's VecEnv resets in the ending step: "
                    "AutoresetMode.SAME_STEP, with copied observations)"
                )
        #: The native vector env underneath.
        self.vector_env = UavVectorEnv(
            num_envs, scenario, autoreset_mode=AutoresetMode.SAME_STEP, copy=True, **kwargs
        )
        v = self.vector_env
        self._actions: Optional[np.ndarray] = None
        super().__init__(v.num_envs, v.single_observation_space, v.single_action_space)
        if seed is not None:
            self.seed(seed)

    # --- the VecEnv interface -------------------------------------------------------

    def reset(self) -> np.ndarray:
        if any(self._options):
            raise ValueError(
                f"reset options are not supported by the native vector env, got {self._options}"
            )
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        obs, infos = self.vector_env.reset(seed=seeds)
        self.reset_infos = _per_env(infos, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async(actions)")
        actions, self._actions = self._actions, None
        obs, reward, terminated, truncated, infos = self.vector_env.step(actions)
        dones = terminated | truncated
        out = _per_env(infos, self.num_envs)
        if dones.any():
            final = _per_env(infos["final_info"], self.num_envs)
            for i in np.flatnonzero(dones):
                # The new episode's first state is the env's now; the ending step's info
                # goes to SB3 with the observation it ended on.
                self.reset_infos[i] = out[i]
                out[i] = final[i]
                out[i]["terminal_observation"] = infos["final_obs"][i]
        for i in range(self.num_envs):
            out[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, reward.astype(np.float32), dones, out

    def close(self) -> None:
        self.vector_env.close()

    def get_images(self) -> Sequence[Optional[np.ndarray]]:
        if self.render_mode != "rgb_array":
            return [None] * self.num_envs
        return list(self.vector_env.render())

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        value = getattr(self.vector_env, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError(
            f"cannot set `{attr_name}` per env: the native envs share one config; "
            "make another UavVecEnv with the keyword instead"
        )

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        raise AttributeError(
            f"UavVecEnv has no per-env methods (asked for `{method_name}`): the envs are "
            "stepped natively together; use `vector_env` for the native vector env"
        )

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]
