"""reppo: the RE-PPO UAV navigation simulator for Python.

* :class:`UavEnv`: one world as a ``gymnasium.Env``
  (``gymnasium.make("reppo/UAV-B-v0")``; ids for A, B and City, and
  ``gymnasium.make("reppo/UAV-Scene-v0", scene="my-scene.toml")`` for your own world;
  without ``scene=`` it plays the embedded example maze, ``reppo.env.DEFAULT_SCENE``).
* :class:`UavVectorEnv`: N worlds stepped natively in Rust, a
  ``gymnasium.vector.VectorEnv`` (``gymnasium.make_vec("reppo/UAV-B-v0", num_envs=64)``).
* A mixture of worlds (docs/WORLDS.md): ``UavEnv(worlds="mix.toml")``, also vectorised,
  and ``gymnasium.make("reppo/UAV-Mix-v0")`` (the embedded example mixture
  ``reppo.env.DEFAULT_WORLDS`` without ``worlds=``).
* :mod:`reppo.sb3`: the native vector env as a Stable-Baselines3 ``VecEnv`` (needs
  ``stable-baselines3``).
* :class:`Policy`: a ``reppo train`` checkpoint acting from Python (Rust inference);
  :mod:`reppo.torch_policy` loads the same checkpoint into ``torch.nn`` modules.
* :func:`train` / :class:`Run`: the trainer of ``reppo train`` (Rust, GIL released),
  its run folder, metrics, evaluation and policy; :func:`train_config` the config it
  would run (``reppo train --print-config``).
* :mod:`reppo.ray` (a Ray Tune ``Trainable``) and ``python -m reppo.sweep`` (the
  reproduce / study grids as Ray tasks) need ``ray`` installed.
* :mod:`reppo.stats`: the reports' statistics (IQM, probability of improvement, their
  stratified-bootstrap intervals, the two-level bootstrap), computed in Rust.

The package does not require PyTorch.
"""

from __future__ import annotations

import os

import gymnasium

from . import _reppo, policies
from .env import DEFAULT_WORLDS, OUTCOMES, UavEnv
from .policy import Policy, write_init_checkpoint
from .run import Run, train, train_config


def export_onnx(path, out) -> None:
    """Writes the actor of the checkpoint at ``path`` (a checkpoint file, or a run folder
    for its latest checkpoint) as an ONNX model to ``out`` (inputs ``obs`` and, for
    memory methods, ``h``; outputs ``mean``, ``log_std`` and ``h_out``; opset 17; see
    ``reppo export``)."""
    path = os.fspath(path)
    if os.path.isdir(path):
        path = os.fspath(_reppo.latest_checkpoint(path))
    _reppo.export_onnx(path, os.fspath(out))
from .vector import UavVectorEnv


def eval_episode_seeds(eval_seed: int, episodes: int) -> list[int]:
    """The episode seeds of ``episodes`` held-out evaluation episodes under ``eval_seed``:
    exactly those ``reppo eval --seed`` and ``eval.json`` fly (each >= 2**63, so never a
    training episode). ``UavEnv.reset(options={"episode_seed": s})`` plays one, so another
    learner can be flown on the same episodes."""
    return _reppo.eval_episode_seeds(int(eval_seed), int(episodes))


__version__ = _reppo.__version__

#: Registered env ids and their scenarios.
ENV_IDS = {
    "reppo/UAV-A-v0": "a",
    "reppo/UAV-B-v0": "b",
    "reppo/UAV-City-v0": "city",
    # Your own world: gymnasium.make("reppo/UAV-Scene-v0", scene="my.toml" or a dict);
    # without scene= the embedded example maze (reppo.env.DEFAULT_SCENE).
    "reppo/UAV-Scene-v0": "scene",
    # Free altitude (45 rays, state (x, y, z, v, theta, v_z), actions (speed, turn, climb)).
    "reppo/UAV-B3D-v0": "b3d",
    "reppo/UAV-City3D-v0": "city3d",
    # Procedural generators; their numbers as world_<name>=... (e.g. world_cell=5.0).
    "reppo/UAV-Maze-v0": "maze",
    "reppo/UAV-Forest-v0": "forest",
    "reppo/UAV-Clutter-v0": "clutter",
    "reppo/UAV-Blocks-v0": "blocks",
}

#: The registered id of a mixture of worlds: ``gymnasium.make(MIX_ID, worlds="mix.toml")``
#: (without ``worlds=``, the embedded example mixture :data:`reppo.env.DEFAULT_WORLDS`).
MIX_ID = "reppo/UAV-Mix-v0"


def _register() -> None:
    ids = [(env_id, {"scenario": scenario}) for env_id, scenario in ENV_IDS.items()]
    for env_id, kwargs in ids + [(MIX_ID, {"worlds": DEFAULT_WORLDS})]:
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="reppo.env:UavEnv",
            vector_entry_point="reppo.vector:UavVectorEnv",
            kwargs=kwargs,
        )


_register()

__all__ = [
    "ENV_IDS",
    "MIX_ID",
    "OUTCOMES",
    "Policy",
    "Run",
    "UavEnv",
    "UavVectorEnv",
    "eval_episode_seeds",
    "export_onnx",
    "policies",
    "train",
    "train_config",
    "write_init_checkpoint",
]
