"""The native vector env: exactly SyncVectorEnv over UavEnv, in both autoreset modes."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import reppo

N = 5
KW = {"episode_max_steps": 50}  # short episodes: timeouts as well as collisions


def _sync(mode, scenario="b", **kw):
    return SyncVectorEnv(
        [lambda: reppo.UavEnv(scenario, **KW, **kw) for _ in range(N)], autoreset_mode=mode
    )


def _same(a, b, what):
    assert data_equivalence(a, b, exact=True), what


def _compare(native, sync, steps=300, seed=42):
    rng = np.random.default_rng(1)
    _same(native.reset(seed=seed), sync.reset(seed=seed), "reset")
    ended = 0
    for t in range(steps):
        if t == 150:
            # Reseed part-way with an explicit list; None keeps a stream.
            seeds = [5, None, 7, None, 9]
            _same(native.reset(seed=seeds), sync.reset(seed=seeds), "reset(list)")
        a = rng.uniform(-1, 1, (N, 2)).astype(np.float32)
        out_n, out_s = native.step(a), sync.step(a)
        for k, (x, y) in enumerate(zip(out_n, out_s)):
            _same(x, y, f"step {t} item {k}: {x!r} vs {y!r}")
        ended += int(np.sum(out_n[2] | out_n[3]))
    assert ended > 10
    return ended


@pytest.mark.parametrize("scenario", ["b", "city"])
def test_matches_sync_vector_env_next_step(scenario):
    native = reppo.UavVectorEnv(N, scenario, threads=2, **KW)
    assert native.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    _compare(native, _sync(AutoresetMode.NEXT_STEP, scenario))


def test_matches_sync_vector_env_same_step():
    native = reppo.UavVectorEnv(N, "b", threads=2, autoreset_mode=AutoresetMode.SAME_STEP, **KW)
    assert native.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    _compare(native, _sync(AutoresetMode.SAME_STEP))


def test_matches_with_absolute_obs_and_other_config():
    kw = {"obs_mode": "absolute", "sensor_rays": 9}
    native = reppo.UavVectorEnv(N, "b", **kw, **KW)
    _compare(native, _sync(AutoresetMode.NEXT_STEP, **kw), steps=200)


def test_results_do_not_depend_on_threads():
    outs = []
    for threads in (1, 2, 3):
        env = reppo.UavVectorEnv(7, "city", threads=threads, **KW)
        assert 1 <= env.threads <= threads  # never more than the cores
        rng = np.random.default_rng(2)
        obs, _ = env.reset(seed=3)
        acc = [obs]
        for _ in range(120):
            o, r, te, tr, _ = env.step(rng.uniform(-1, 1, (7, 2)))
            acc += [o, r, te, tr]
        outs.append(np.concatenate([np.ravel(x).astype(np.float64) for x in acc]))
    np.testing.assert_array_equal(outs[0], outs[1])
    np.testing.assert_array_equal(outs[0], outs[2])


def test_make_vec_uses_the_native_env():
    env = gym.make_vec("reppo/UAV-B-v0", num_envs=4, sensor_rays=15)
    assert isinstance(env, reppo.UavVectorEnv)
    assert env.observation_space.shape == (4, 64)
    assert env.action_space.shape == (4, 2)
    assert env.single_observation_space.shape == (64,)
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space
    obs, *_ = env.step(env.action_space.sample())
    assert obs in env.observation_space
    env = gym.make_vec("reppo/UAV-A-v0", num_envs=2, autoreset_mode="same_step")
    assert env.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    with pytest.raises(ValueError, match="DISABLED"):
        reppo.UavVectorEnv(2, autoreset_mode=AutoresetMode.DISABLED)


def test_copy_false_returns_the_native_buffer():
    env = reppo.UavVectorEnv(3, "a", copy=False)
    o1, _ = env.reset(seed=0)
    o2, *_ = env.step(np.zeros((3, 2), np.float32))
    assert o1 is o2
    env = reppo.UavVectorEnv(3, "a")
    o1, _ = env.reset(seed=0)
    o2, *_ = env.step(np.zeros((3, 2), np.float32))
    assert o1 is not o2 and not np.array_equal(o1, o2)


def test_seeding_reproduces_and_unseeded_differs():
    def run(seed):
        env = reppo.UavVectorEnv(4, "b")
        obs, _ = env.reset(seed=seed)
        return obs
    np.testing.assert_array_equal(run(10), run(10))
    assert not np.array_equal(run(10), run(11))
    assert not np.array_equal(run(None), run(None))


def test_vector_nan_actions():
    env = reppo.UavVectorEnv(3, "b", nan_action="raise")
    env.reset(seed=0)
    a = np.zeros((3, 2), np.float32)
    a[2, 1] = np.nan
    with pytest.raises(ValueError, match="env 2"):
        env.step(a)
    z, y = reppo.UavVectorEnv(3, "b"), reppo.UavVectorEnv(3, "b")
    z.reset(seed=0)
    y.reset(seed=0)
    a = np.array([[np.nan, 0.2], [0.1, np.nan], [np.nan, np.nan]], np.float32)
    np.testing.assert_array_equal(z.step(a)[0], y.step(np.nan_to_num(a, nan=0.0))[0])


def test_bad_shapes_and_seeds():
    env = reppo.UavVectorEnv(3, "a")
    with pytest.raises(ValueError):
        env.reset(seed=[1, 2])
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.zeros((4, 2), np.float32))
    with pytest.raises(ValueError, match="num_envs"):
        reppo.UavVectorEnv(0, "a")


def test_vector_render():
    env = reppo.UavVectorEnv(2, "b", render_mode="rgb_array", render_width=120, render_height=126)
    env.reset(seed=0)
    env.step(np.zeros((2, 2), np.float32))
    frames = env.render()
    assert len(frames) == 2 and frames[0].shape == (126, 120, 3)
