"""The study's statistics against `rliable` itself, on a fixed input: IQM, the
probability of improvement, performance profiles, and their stratified-bootstrap
intervals (computed by us on rliable's own resamples) agree to 1e-6.

rliable draws its resampling indices from NumPy's global generator
(`StratifiedBootstrap.update_indices` calls `np.random.choice`, whatever `random_state`
says), so the tests seed that generator to replay the same resamples."""

import numpy as np
import pytest

rliable = pytest.importorskip("rliable")
from rliable import library as rly  # noqa: E402
from rliable import metrics  # noqa: E402

import reppo  # noqa: E402

_r = reppo._reppo

# 10 runs x 3 tasks of success rates, with ties and extremes.
X = np.array(
    [
        [0.81, 0.40, 0.00],
        [0.93, 0.55, 0.10],
        [0.55, 0.55, 0.05],
        [0.97, 0.30, 0.00],
        [0.88, 0.62, 0.21],
        [0.99, 0.47, 0.00],
        [0.62, 0.51, 0.33],
        [0.90, 0.58, 0.08],
        [0.71, 0.49, 0.00],
        [1.00, 0.44, 0.12],
    ]
)
Y = np.array(
    [
        [0.87, 0.35, 0.02],
        [0.77, 0.41, 0.00],
        [0.92, 0.55, 0.00],
        [0.81, 0.29, 0.07],
        [0.95, 0.33, 0.01],
        [0.88, 0.48, 0.00],
        [0.69, 0.40, 0.11],
    ]
)


def test_iqm_matches():
    for s in (X, Y, X[:, :1], X[:4, 1:]):
        assert abs(metrics.aggregate_iqm(s) - _r.stats_iqm(s.flatten().tolist())) < 1e-6


def test_probability_of_improvement_matches():
    got = _r.stats_poi(X.T.tolist(), Y.T.tolist())
    want = metrics.probability_of_improvement(X, Y)
    assert abs(got - want) < 1e-6
    assert abs(_r.stats_poi(X[:, :1].T.tolist(), X[:, :1].T.tolist()) - 0.5) < 1e-12


def test_performance_profiles_match():
    taus = np.linspace(0.0, 1.0, 11)
    dists, _ = rly.create_performance_profile({"x": X[:, :1]}, taus, reps=10)
    ours = [_r.stats_profile(X[:, 0].tolist(), float(t)) for t in taus]
    np.testing.assert_allclose(ours, dists["x"], atol=1e-6)


def test_iqm_interval_matches_on_rliables_resamples():
    reps = 2000
    np.random.seed(7)
    _, intervals = rly.get_interval_estimates(
        {"x": X}, lambda s: np.array([metrics.aggregate_iqm(s)]), reps=reps
    )
    np.random.seed(7)
    bs = rly.StratifiedBootstrap(X)
    stats = [_r.stats_iqm(d[0][0].flatten().tolist()) for d in bs.bootstrap(reps)]
    lo, hi = _r.stats_percentile_interval(stats, 0.95)
    np.testing.assert_allclose([lo, hi], intervals["x"][:, 0], atol=1e-6)


def test_poi_interval_matches_on_rliables_resamples():
    reps = 1000
    np.random.seed(3)
    _, intervals = rly.get_interval_estimates(
        {"x,y": [X, Y]}, metrics.probability_of_improvement, reps=reps
    )
    np.random.seed(3)
    bs = rly.StratifiedIndependentBootstrap(X, Y)
    stats = [_r.stats_poi(d[0][0].T.tolist(), d[0][1].T.tolist()) for d in bs.bootstrap(reps)]
    lo, hi = _r.stats_percentile_interval(stats, 0.95)
    np.testing.assert_allclose([lo, hi], np.asarray(intervals["x,y"]).reshape(-1), atol=1e-6)
