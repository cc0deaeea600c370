"""The Rust policy from Python (no torch needed)."""

import numpy as np
import pytest

import reppo


@pytest.mark.parametrize("method, hidden", [("re-ppo", 128), ("ppo", 0)])
def test_policy_acts_on_env_observations(tmp_path, method, hidden):
    path = tmp_path / "init.safetensors"
    reppo.write_init_checkpoint(path, method=method, seed=3)
    pol = reppo.Policy(path)
    assert pol.method == method and pol.hidden_size == hidden
    assert pol.obs_dim == 64 and pol.action_dim == 2
    env = reppo.UavVectorEnv(4, **pol.env_kwargs())
    obs, _ = env.reset(seed=0)
    mean, value, h = pol.act(obs)
    assert mean.shape == (4, 2) and value.shape == (4,) and h.shape == (4, hidden)
    m1, v1, h1 = pol.act(obs, h)
    m2, v2, h2 = pol.act(obs, h)
    np.testing.assert_array_equal(m1, m2)
    if hidden:
        assert not np.array_equal(h, h1), "the GRU state moves"
    m, v, hh = pol.act(obs[0])
    assert m.shape == (2,) and np.isscalar(v.item())
    with pytest.raises(ValueError):
        pol.act(np.zeros((2, 10), np.float32))


def test_missing_checkpoint_is_an_os_error(tmp_path):
    with pytest.raises(OSError, match="nope"):
        reppo.Policy(tmp_path / "nope.safetensors")
