"""The statistics of the project's reports, computed by the same Rust code the reports of
``reppo reproduce`` and ``reppo study`` use (``reppo_lab::rliable``, ``reppo_lab::stats``),
so that a report written from Python (the bench scripts) agrees with them number for
number.

* :func:`iqm`, :func:`probability_of_improvement`, :func:`performance_profile`,
  :func:`percentile_interval`: rliable's point statistics (tests/test_rliable.py checks
  them against rliable itself).
* :func:`iqm_interval`, :func:`poi_interval`: the IQM and ``P(X > Y)`` with their 95%
  stratified-bootstrap intervals, as the study's report gives them.
* :func:`bootstrap`: the reproduction report's two-level bootstrap (seeds, then episodes
  within each drawn seed).

Intervals are ``(point, lo, hi)`` tuples; ``seed`` picks the resamples (a report gives
each of its figures its own seed, so that two figures never share their draws).
"""

from __future__ import annotations

from typing import Sequence

from . import _reppo

__all__ = [
    "bootstrap",
    "iqm",
    "iqm_interval",
    "percentile_interval",
    "performance_profile",
    "poi_interval",
    "probability_of_improvement",
]

Runs = Sequence[Sequence[float]]


def _runs(x: Runs) -> list[list[float]]:
    return [[float(v) for v in task] for task in x]


def iqm(scores: Sequence[float]) -> float:
    """The interquartile mean (``scipy.stats.trim_mean(scores, 0.25)``)."""
    return _reppo.stats_iqm([float(v) for v in scores])


def probability_of_improvement(x: Runs, y: Runs) -> float:
    """``P(X > Y)`` averaged over tasks: ``x[t]`` and ``y[t]`` are the runs' scores of
    task ``t`` (ties count one half)."""
    return _reppo.stats_poi(_runs(x), _runs(y))


def performance_profile(scores: Sequence[float], tau: float) -> float:
    """The fraction of ``scores`` strictly above ``tau``."""
    return _reppo.stats_profile([float(v) for v in scores], float(tau))


def percentile_interval(stats: Sequence[float], size: float = 0.95) -> tuple[float, float]:
    """The central percentile interval of ``size`` of bootstrap statistics ``stats``."""
    return _reppo.stats_percentile_interval([float(v) for v in stats], float(size))


def iqm_interval(runs: Runs, seed: int) -> tuple[float, float, float]:
    """The IQM of the runs of each task (``runs[t]``), with its 95% stratified-bootstrap
    interval: ``(point, lo, hi)``."""
    return _reppo.stats_iqm_interval(_runs(runs), int(seed))


def poi_interval(x: Runs, y: Runs, seed: int) -> tuple[float, float, float]:
    """``P(X > Y)`` (:func:`probability_of_improvement`) with its 95%
    stratified-bootstrap interval: ``(point, lo, hi)``."""
    return _reppo.stats_poi_interval(_runs(x), _runs(y), int(seed))


def bootstrap(per_seed: Runs, seed: int) -> tuple[float, float, float]:
    """The mean over seeds of each seed's mean of ``per_seed[s]`` (e.g. 1.0 per success
    and 0.0 per other episode), with its 95% two-level bootstrap interval (seeds, then
    episodes within each drawn seed; 4000 resamples): ``(mean, lo, hi)``, NaN when no
    seed has a value. Seeds without values are left out."""
    return _reppo.stats_bootstrap(_runs(per_seed), int(seed))
