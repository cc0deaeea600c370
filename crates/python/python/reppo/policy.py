"""`Policy`: a `reppo train` checkpoint acting from Python (inference in Rust)."""

from __future__ import annotations

import json
import os
from typing import Any, Optional, Union

import numpy as np

from . import _reppo


def _flatten(sim: dict) -> dict:
    """A simulator config dict as `UavEnv` keyword arguments (`section_field=value`)."""
    out: dict = {}
    for key, value in sim.items():
        if key == "scenario":
            continue
        if isinstance(value, dict):
            for f, v in value.items():
                out[f"{key}_{f}"] = v
        else:
            out[key] = value
    return out


class Policy:
    """A trained network: mean action and value for a batch of observations.

    ``act(obs, hidden)`` takes ``obs`` of shape ``[n, obs_dim]`` (or ``[obs_dim]``) and
    the GRU state ``[n, hidden_size]`` (``None`` = zeros, an episode start) and returns
    ``(mean, value, hidden)``. Methods without a GRU have ``hidden_size == 0``.
    """

    #: A pretrained model's card (``models/<name>/card.json``); ``None`` for a checkpoint.
    card: Optional[dict] = None

    @classmethod
    def pretrained(cls, name: str) -> "Policy":
        """A pretrained model shipped in the repository's ``models/`` (``"generalist"``,
        ``"guided"``, or the specialists ``"a"``, ``"b"``, ``"city"``), looked up in ``$REPPO_MODELS``,
        ``./models`` and the repository the package was built from. ``card`` holds its
        model card: how it was trained and its held-out scores."""
        path = _reppo.model_path(name)
        policy = cls(path)
        with open(os.path.join(os.path.dirname(path), "card.json")) as f:
            policy.card = json.load(f)
        return policy

    def __init__(self, path: Union[str, "os.PathLike[str]"]) -> None:
        self._p = _reppo.Policy(os.fspath(path))
        self.method: str = self._p.method
        self.obs_mode: str = self._p.obs_mode
        self.obs_dim: int = self._p.obs_dim
        self.action_dim: int = self._p.action_dim
        self.hidden_size: int = self._p.hidden_size
        self.log_std: np.ndarray = self._p.log_std
        self.net_config: dict = json.loads(self._p.net_config_json)
        self.sim_config: dict = json.loads(self._p.sim_config_json)
        self.scenario: str = self._p.scenario

    def act(
        self, obs: Any, hidden: Optional[np.ndarray] = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        o = np.ascontiguousarray(obs, dtype=np.float32)
        single = o.ndim == 1
        if single:
            o = o[None, :]
        h = None if hidden is None else np.ascontiguousarray(hidden, dtype=np.float32)
        if h is not None and h.ndim == 1:
            h = h[None, :]
        mean, value, h2 = self._p.act(o, h)
        if single:
            return mean[0], value[0], h2[0]
        return mean, value, h2

    def env_kwargs(self) -> dict:
        """Keyword arguments for `UavEnv`/`gymnasium.make` reproducing the training
        simulator and observation mode (with ``scenario``)."""
        kw = _flatten(self.sim_config)
        kw["scenario"] = self.scenario
        kw["obs_mode"] = self.obs_mode
        return kw


def write_init_checkpoint(
    path: Union[str, "os.PathLike[str]"],
    method: str = "re-ppo",
    seed: int = 0,
    scenario: str = "b",
    separate_critic: bool = False,
) -> None:
    """Writes an untrained checkpoint (random weights) in `reppo train`'s format;
    ``separate_critic`` gives the critic its own copy of the method's body."""
    _reppo.write_init_checkpoint(os.fspath(path), method, seed, scenario, separate_critic)
