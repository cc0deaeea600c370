"""Ray Tune integration: :class:`Trainable`, a ``ray.tune.Trainable`` over a reppo run.

Requires ``ray[tune]`` (not a dependency of the package)::

    from ray import tune
    from reppo.ray import Trainable

    tuner = tune.Tuner(
        Trainable,
        param_space={"scenario": "b", "steps": 300_000,
                     "config": {"ppo": {"learning_rate": tune.loguniform(3e-5, 1e-3)}}},
        tune_config=tune.TuneConfig(metric="recent_success", mode="max", num_samples=8),
    )
    print(tuner.fit().get_best_result().config)

The trial's config takes :func:`reppo.train`'s options (``scenario``, ``method``,
``rewards``, ``steps``, ``seed``, ``threads``, ``eval_seed``, ``eval_episodes``),
``config`` (a dict of the TOML's sections, where search spaces may sit) and
``updates_per_step`` (updates per Tune iteration, default 4). Each iteration reports the
last update's ``metrics.csv`` columns plus ``recent_success`` / ``recent_return`` (last
100 training episodes); the final one adds ``eval/success_rate`` and the other
``eval.json`` figures. Checkpoints are the run's own (``latest.safetensors`` with the
logs cut to it), so a restored trial continues exactly where it was saved: ASHA's
pausing, fault recovery and Tune's restore all resume the same run. PBT's exploit step
(another trial's checkpoint restored under this trial's mutated hyperparameters) forks
the run: weights, optimiser, environments and step carry over, and the PPO settings
that a fork may change (``learning_rate``, ``ent_coef``, ``ent_coef_final``, ``clip_coef``, ``gamma``,
``gae_lambda``, ``vf_coef``, ``max_grad_norm``, ``update_epochs``, ``seq_len``,
``seqs_per_minibatch``, ``norm_adv``, ``anneal_lr``) take effect from the next update;
mutating anything else (the network, the world, ``num_envs``, the seed) is refused with
an error naming the field.
"""

from __future__ import annotations

import json
import os
import shutil
from typing import Any, Optional

from ray import tune

from . import _reppo
from .run import Run, _config_arg

#: Keys of a trial's config other than ``config``.
OPTION_KEYS = (
    "scenario",
    "scene",
    "method",
    "rewards",
    "steps",
    "seed",
    "threads",
    "eval_seed",
    "eval_episodes",
)
_RUN = "run"
_LOCK = ".reppo.lock"


def resolve(config: dict) -> tuple[str, int]:
    """A trial's config as the run's TOML and the updates per iteration; unknown keys
    raise naming them."""
    rest = dict(config)
    updates = rest.pop("updates_per_step", 4)
    if not isinstance(updates, int) or isinstance(updates, bool) or updates < 1:
        raise ValueError(f"invalid `updates_per_step` = {updates!r}: must be an int >= 1")
    options = {k: rest.pop(k) for k in OPTION_KEYS if k in rest}
    train_config, label, config_dir = _config_arg(rest.pop("config", None))
    if rest:
        raise TypeError(
            f"unknown key(s) in the trial config: {', '.join(sorted(rest))} "
            f"(keys: {', '.join(OPTION_KEYS)}, config, updates_per_step)"
        )
    if options.get("scene") is not None:
        options["scene"] = os.fspath(options["scene"])
    toml_text, _ = _reppo.resolve_train_config(
        train_config, config_label=label, config_dir=config_dir, **options
    )
    return toml_text, updates


class Trainable(tune.Trainable):
    """One reppo run as a Tune trial (see the module's doc)."""

    def setup(self, config: dict) -> None:
        self._toml, self._updates = resolve(config)
        self._dir = os.path.join(self.logdir, _RUN)
        # Made at the first step unless a checkpoint is restored first: Tune restarts a
        # trial's actor in the same folder to restore it (PBT, fault recovery).
        self._trainer: Optional[Any] = None

    def _open(self, create: bool) -> None:
        if self._trainer is not None:
            self._trainer.close()
        if create:
            # A fresh start: whatever an earlier actor of this trial left is not resumed.
            shutil.rmtree(self._dir, ignore_errors=True)
            self._trainer = _reppo.Trainer.create(self._toml, self._dir)
        else:
            self._trainer = _reppo.Trainer.resume(self._dir)

    def step(self) -> dict:
        if self._trainer is None:
            self._open(create=True)
        t = self._trainer
        rows = t.step(self._updates)
        result = dict(rows[-1]) if rows else {"global_step": t.global_step}
        # Tune's own `done` ends the trial when the run has done every update.
        result["done"] = t.finished
        if t.finished:
            report = t.finish()
            if report is not None:
                r = json.loads(report)
                for k in ("success_rate", "timeout_rate", "collision_rate", "spl", "mean_return"):
                    result[f"eval/{k}"] = r[k]
        return result

    def save_checkpoint(self, checkpoint_dir: str) -> None:
        if self._trainer is None:
            self._open(create=True)
        self._trainer.save_checkpoint()
        dst = os.path.join(checkpoint_dir, _RUN)
        shutil.copytree(self._dir, dst, ignore=shutil.ignore_patterns(_LOCK))

    def load_checkpoint(self, checkpoint: Any) -> None:
        src = os.path.join(os.fspath(checkpoint), _RUN)
        if self._trainer is not None:
            self._trainer.close()
            self._trainer = None
        shutil.rmtree(self._dir, ignore_errors=True)
        if Run(src).config == json.loads(_reppo.train_config_json(self._toml)):
            # This trial's own run (Tune's restore, ASHA's resume, fault recovery).
            shutil.copytree(src, self._dir)
            self._open(create=False)
        else:
            # Another trial's run under this trial's hyperparameters (PBT's exploit):
            # weights, optimiser and environments carry over, the PPO settings change.
            self._trainer = _reppo.Trainer.fork(src, self._toml, self._dir)

    def cleanup(self) -> None:
        if self._trainer is not None:
            self._trainer.close()
            self._trainer = None

