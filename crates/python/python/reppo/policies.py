"""Hand-written pilots that give every learned number a ceiling and a floor.

* :class:`AStarOracle`: knows the layout, plans the shortest collision-free path of the
  UAV's disc and flies it under the world's motion limits (the ceiling; SR 100% and SPL
  about 0.998 in B and the City).
* :class:`Reactive`: no map, no learning, no memory: the env's own observation through
  a hand-written rule (steer to the target when a ray sees it, else to the freest
  direction; the floor).
* :class:`Frontier`: the classical frontier explorer (Yamauchi 1997): an occupancy map
  built from the same observation, the nearest frontier, a planned path, the target once
  a ray labels it (the bar a learned searcher must clear; it never reads the layout).

All act on a :class:`reppo.UavEnv` (or a wrapper around one)::

    env = gymnasium.make("reppo/UAV-B-v0")
    pilot = reppo.policies.AStarOracle(env)
    obs, info = env.reset(seed=0)
    while True:
        obs, reward, terminated, truncated, info = env.step(pilot(obs))
        if terminated or truncated:
            break
"""

from __future__ import annotations

import numpy as np

from . import _reppo


class _Pilot:
    _name = ""

    def __init__(self, env) -> None:
        base = getattr(env, "unwrapped", env)
        core = getattr(base, "_core", None)
        if not isinstance(core, _reppo.Env):
            raise TypeError(f"{type(self).__name__} flies a reppo.UavEnv, got {type(env).__name__}")
        self._env = base
        self._pilot = _reppo.Pilot(self._name)

    def __call__(self, obs=None) -> np.ndarray:
        """The action for the env's current state (``obs`` is not needed: the pilot reads
        the env itself; the reactive rule reads exactly the observation)."""
        return np.array(self._pilot.act(self._env._core), dtype=np.float32)


class AStarOracle(_Pilot):
    """The map-knowing shortest-path oracle (see the module docs)."""

    _name = "astar-oracle"


class Reactive(_Pilot):
    """The reactive rule on the observation alone (see the module docs)."""

    _name = "reactive"


class Frontier(_Pilot):
    """The frontier explorer on the observation alone (see the module docs). It keeps a
    map of the episode, so call it once per step."""

    _name = "frontier"


__all__ = ["AStarOracle", "Frontier", "Reactive"]
