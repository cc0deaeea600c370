"""Training from Python: :func:`train` and :class:`Run`, a thin binding over the Rust
run lifecycle that ``reppo train`` uses (same config rule, same folder, same files, the
same checkpoint bytes for the same seed).
"""

from __future__ import annotations

import csv
import json
import os
import sys
import time
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Union

from . import _reppo
from .policy import Policy

PathLike = Union[str, "os.PathLike[str]"]
#: ``callback(metrics)`` after each update; returning ``False`` stops the run cleanly.
Callback = Callable[[dict], Optional[bool]]

_EVAL_KEYS = ("success_rate", "timeout_rate", "collision_rate", "spl", "mean_return")


def _config_arg(config: Any) -> tuple[Any, str, Optional[str]]:
    """The ``config`` argument as what the native resolver takes, its name for errors,
    and the folder a relative ``sim.scene.file`` is read from (a file's own folder)."""
    if config is None or isinstance(config, Mapping):
        return (dict(config) if config is not None else None), "`config`", None
    if isinstance(config, (str, os.PathLike)):
        path = Path(config)
        try:
            return path.read_text(encoding="utf-8"), str(path), os.fspath(path.parent)
        except OSError as e:
            raise FileNotFoundError(f"cannot read config file {path}: {e.strerror}") from None
    raise TypeError(
        f"`config` takes a dict of the config's sections or a TOML file's path, "
        f"not {type(config).__name__}"
    )


class _Progress:
    """A progress bar: tqdm where installed, else a line per 10% on stderr."""

    def __init__(self, total: int, start: int, enabled: bool) -> None:
        self.total, self.enabled, self.bar = total, enabled, None
        self.next_report = 0.1 * (int(10 * start / max(total, 1)) + 1)
        if not enabled:
            return
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return
        self.bar = tqdm(total=total, initial=start, unit="step", unit_scale=True)

    def update(self, m: dict) -> None:
        if not self.enabled:
            return
        step = int(m["global_step"])
        text = f"success {100 * m['recent_success']:.0f}%  return {m['recent_return']:.3f}"
        if self.bar is not None:
            self.bar.n = step
            self.bar.set_postfix_str(text, refresh=False)
            self.bar.refresh()
        elif step / max(self.total, 1) + 1e-9 >= self.next_report:
            print(f"step {step:>8}/{self.total}  {text}  SPS {m['charts/SPS']:.0f}", file=sys.stderr)
            while self.next_report <= step / max(self.total, 1) + 1e-9:
                self.next_report += 0.1

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _train_loop(trainer: Any, callback: Optional[Callback], progress: bool) -> bool:
    """Updates until the run ends or the callback says stop; True if every update is done.

    Each update runs in Rust with the GIL released; a Ctrl-C arrives as KeyboardInterrupt
    right after the update it interrupted, and is re-raised after a checkpoint.
    """
    bar = _Progress(trainer.planned_steps, trainer.global_step, progress)
    try:
        while not trainer.finished:
            try:
                (m,) = trainer.step(1)
            except KeyboardInterrupt:
                # Raised between updates (the update itself does not see signals).
                trainer.save_checkpoint()
                print(
                    f"stopped at step {trainer.global_step} with a checkpoint; continue with "
                    f"reppo.Run.resume({str(trainer.path)!r})",
                    file=sys.stderr,
                )
                raise
            bar.update(m)
            if callback is not None:
                try:
                    keep_going = callback(m)
                except BaseException:
                    trainer.save_checkpoint()
                    raise
                if keep_going is False and not trainer.finished:
                    trainer.save_checkpoint()
                    return False
        return True
    finally:
        bar.close()


class Run:
    """A run folder (``reppo train``'s or :func:`train`'s): its config, logs, evaluation
    and policy. ``Run(path)`` opens one; :meth:`resume` continues it."""

    def __init__(self, path: PathLike) -> None:
        self.path = Path(path)
        summary = json.loads(_reppo.run_summary(os.fspath(self.path)))
        #: The fully resolved training config (the folder's ``config.toml``) as a dict.
        self.config: dict = summary["config"]
        #: Env steps of the whole run.
        self.planned_steps: int = summary["planned_steps"]

    def __repr__(self) -> str:
        return f"reppo.Run({str(self.path)!r}, step {self.global_step} of {self.planned_steps})"

    @property
    def metrics(self) -> list[dict]:
        """The ``metrics.csv`` rows (one per update) as dicts of numbers."""
        path = self.path / "metrics.csv"
        with open(path, newline="", encoding="utf-8") as f:
            return [
                {k: (int(v) if k in ("global_step", "update") else float(v)) for k, v in row.items()}
                for row in csv.DictReader(f)
            ]

    @property
    def global_step(self) -> int:
        """Env steps in the logs (those of the last update written)."""
        rows = self.metrics
        return int(rows[-1]["global_step"]) if rows else 0

    @property
    def finished(self) -> bool:
        """Whether every update is done."""
        return self.global_step >= self.planned_steps

    @property
    def eval(self) -> Optional[dict]:
        """The final evaluation (``eval.json``), once the run is finished."""
        path = self.path / "eval.json"
        return json.loads(path.read_text(encoding="utf-8")) if path.exists() else None

    @property
    def checkpoint(self) -> Path:
        """The resumable checkpoint (``checkpoints/latest.safetensors``)."""
        return Path(_reppo.latest_checkpoint(self.path))

    def evaluate(
        self,
        episodes: int = 100,
        seed: Optional[int] = None,
        stochastic: bool = False,
        scenario: Optional[str] = None,
        scene: Optional[PathLike] = None,
    ) -> dict:
        """Flies ``episodes`` held-out episodes with the latest model (mean actions unless
        ``stochastic``) on the run's world, on ``scenario``, or zero-shot in the scene
        file ``scene``; ``seed`` defaults to the run's ``eval_seed``. Returns the
        ``eval.json`` dict (nothing is written)."""
        if seed is None:
            seed = int(self.config["eval_seed"])
        return json.loads(
            _reppo.evaluate_checkpoint(
                os.fspath(self.checkpoint),
                episodes,
                seed,
                stochastic,
                scenario,
                os.fspath(scene) if scene is not None else None,
            )
        )

    def policy(self) -> Policy:
        """The latest model as a :class:`reppo.Policy`."""
        return Policy(self.checkpoint)

    @classmethod
    def resume(
        cls,
        path: PathLike,
        callback: Optional[Callback] = None,
        progress: bool = True,
        threads: Optional[int] = None,
    ) -> "Run":
        """Continues the run in ``path`` from its latest checkpoint to the end (or until
        ``callback`` returns False), exactly as ``reppo train --resume``."""
        trainer = _reppo.Trainer.resume(os.fspath(path), threads)
        return _drive(trainer, callback, progress)


def _drive(trainer: Any, callback: Optional[Callback], progress: bool) -> Run:
    try:
        if _train_loop(trainer, callback, progress):
            report = trainer.finish()
            if progress and report is not None:
                r = json.loads(report)
                print(
                    "evaluation: "
                    + "  ".join(f"{k} {r[k]:.3f}" for k in _EVAL_KEYS)
                    + f"  ({r['episodes']} episodes)",
                    file=sys.stderr,
                )
    finally:
        trainer.close()
    return Run(trainer.path)


def train_config(
    scenario: Optional[str] = None,
    method: Optional[str] = None,
    rewards: Optional[str] = None,
    steps: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    config: Union[None, Mapping[str, Any], PathLike] = None,
    *,
    scene: Optional[PathLike] = None,
    recipe: Optional[str] = None,
    eval_seed: Optional[int] = None,
    eval_episodes: Optional[int] = None,
    worlds: Optional[PathLike] = None,
    precision: Optional[str] = None,
    init_from: Optional[PathLike] = None,
) -> tuple[str, str]:
    """The training config :func:`train` would run with these arguments, as the TOML
    that ``reppo train --print-config`` prints for the same flags (byte for byte), and
    the run's default folder name. Nothing is written. Errors are those of
    :func:`train`."""
    cfg, label, config_dir = _config_arg(config)
    return _reppo.resolve_train_config(
        cfg,
        scenario=scenario,
        scene=os.fspath(scene) if scene is not None else None,
        config_dir=config_dir,
        recipe=os.fspath(recipe) if recipe is not None else None,
        method=method,
        rewards=rewards,
        steps=steps,
        seed=seed,
        eval_seed=eval_seed,
        threads=threads,
        eval_episodes=eval_episodes,
        config_label=label,
        worlds=os.fspath(worlds) if worlds is not None else None,
        precision=precision,
        init_from=os.fspath(init_from) if init_from is not None else None,
    )


def train(
    scenario: Optional[str] = None,
    method: Optional[str] = None,
    rewards: Optional[str] = None,
    steps: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    config: Union[None, Mapping[str, Any], PathLike] = None,
    *,
    scene: Optional[PathLike] = None,
    recipe: Optional[str] = None,
    eval_seed: Optional[int] = None,
    eval_episodes: Optional[int] = None,
    worlds: Optional[PathLike] = None,
    precision: Optional[str] = None,
    init_from: Optional[PathLike] = None,
    callback: Optional[Callback] = None,
    progress: bool = True,
) -> Run:
    """Trains a policy, like ``reppo train``, and returns its :class:`Run`.

    ``config`` is a dict of the TOML config's sections (``{"ppo": {"learning_rate":
    3e-4}, "sim": {"sensor": {"rays": 9}}}``) or a TOML file's path; the other
    arguments are ``reppo train``'s flags and override it (``scenario`` without a
    config also sets the paper's budget; ``scene`` is a scene file, ``--scene``;
    ``recipe`` is ``--recipe``: ``"paper"``, ``"sb3"`` or a recipe ``.toml``, whose
    learner settings are laid over ``config`` or the scenario's defaults;
    ``worlds`` is ``--worlds``: a mixture file, docs/WORLDS.md; ``precision`` is
    ``--precision``: ``"f32"`` or ``"bf16"``; ``init_from`` is ``--init-from``: a run
    folder or checkpoint whose network the run starts from, e.g. to fine-tune). An
    unknown key or a value out of range raises
    naming it. The run folder is ``out`` (default ``runs/<method>-<scenario>-<rewards>-
    s<seed>``, refused if it holds anything).

    Each update runs in Rust with the GIL released. ``callback(metrics)`` is called
    after each update with the ``metrics.csv`` columns plus ``recent_success`` and
    ``recent_return``; returning ``False`` stops with a checkpoint (continue with
    :meth:`Run.resume`). Ctrl-C stops after the current update with a checkpoint and
    re-raises KeyboardInterrupt. ``progress`` shows a bar (tqdm where installed).
    """
    toml_text, name = train_config(
        scenario, method, rewards, steps, seed, threads, config, scene=scene, recipe=recipe,
        eval_seed=eval_seed, eval_episodes=eval_episodes, worlds=worlds, precision=precision,
        init_from=init_from,
    )
    folder = Path(out) if out is not None else Path("runs") / name
    trainer = _reppo.Trainer.create(toml_text, os.fspath(folder))
    if progress:
        print(
            f"training {name} for {trainer.planned_steps} steps on {trainer.threads} "
            f"threads -> {folder}",
            file=sys.stderr,
        )
    t0 = time.perf_counter()
    run = _drive(trainer, callback, progress)
    if progress:
        print(f"run folder: {folder} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    return run
