"""Issue 9 from Python: hostile files and keyword arguments are clean exceptions (the
interpreter survives), and single envs can be copied and pickled."""

import copy
import json
import pickle
import struct

import gymnasium as gym
import numpy as np
import pytest

import reppo


def _edit_metadata(src, dst, key, fn):
    data = open(src, "rb").read()
    n = struct.unpack("<Q", data[:8])[0]
    header = json.loads(data[8 : 8 + n])
    header["__metadata__"][key] = fn(header["__metadata__"][key])
    text = json.dumps(header)
    text += " " * (-len(text) % 8)
    open(dst, "wb").write(struct.pack("<Q", len(text)) + text.encode() + data[8 + n :])


def test_regression_a_checkpoint_asking_for_a_huge_gru_is_an_error(tmp_path):
    ok = tmp_path / "ok.safetensors"
    reppo.write_init_checkpoint(ok, method="re-ppo", seed=1)
    for gru in ("100000", str(2**62)):
        bad = tmp_path / f"gru{gru}.safetensors"
        _edit_metadata(ok, bad, "net_config", lambda s: s.replace('"gru":128', f'"gru":{gru}'))
        with pytest.raises(OSError, match="net_config"):
            reppo.Policy(bad)
    bad = tmp_path / "dt.safetensors"
    _edit_metadata(ok, bad, "train_config", lambda s: s.replace("dt = 1.0", "dt = nan"))
    with pytest.raises(OSError, match="sim.uav.dt"):
        reppo.Policy(bad)
    assert reppo.Policy(ok).hidden_size == 128  # still alive


@pytest.mark.parametrize("n", [10**9, 2**63])
def test_regression_absurd_num_envs_is_an_error(n):
    with pytest.raises((ValueError, OverflowError)):
        gym.make_vec("reppo/UAV-B-v0", num_envs=n)


def test_regression_a_field_given_twice_is_an_error():
    with pytest.raises(TypeError, match="given twice"):
        reppo.UavEnv("b", sensor={"rays": 9}, sensor_rays=11)
    with pytest.raises(ValueError, match="reward.lambda1"):
        reppo.UavEnv("b", reward_lambda1=3e38)


def _future(env, steps=60):
    out = []
    for t in range(steps):
        obs, r, term, trunc, info = env.step(np.array([0.6, 0.3 * np.sin(t)], np.float32))
        out.append((obs.copy(), r, term, trunc, info["episode_seed"]))
        if term or trunc:
            env.reset()
    return out


def test_regression_single_envs_deepcopy_and_pickle_to_the_same_future():
    env = reppo.UavEnv("b")
    env.reset(seed=5)
    _future(env, 7)
    clones = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    want = _future(env)
    for c in clones:
        got = _future(c)
        for (o1, r1, *f1), (o2, r2, *f2) in zip(want, got):
            np.testing.assert_array_equal(o1, o2)
            assert r1 == r2 and f1 == f2


def test_vector_envs_refuse_to_be_copied_with_a_clear_message():
    env = reppo.UavVectorEnv(2)
    with pytest.raises(TypeError, match="cannot be deep-copied"):
        copy.deepcopy(env)
    with pytest.raises(TypeError, match="cannot be pickled"):
        pickle.dumps(env)
