"""``reppo.sb3.UavVecEnv`` (issue 41, item 2): Stable-Baselines3's ``VecEnv`` over the
native vector env steps exactly as SB3's own ``DummyVecEnv`` over single
:class:`reppo.UavEnv` s, and SB3's PPO trains on it. Skipped, saying so, where
stable-baselines3 is not installed (CI's test venv does not pin it: it pulls PyTorch)."""

import numpy as np
import pytest

pytest.importorskip(
    "stable_baselines3",
    reason="stable-baselines3 is not installed: reppo.sb3.UavVecEnv is not tested here "
    "(pip install stable-baselines3 into the test venv to run these)",
)

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor  # noqa: E402

import reppo  # noqa: E402
from reppo.sb3 import UavVecEnv  # noqa: E402

KW = {"episode_max_steps": 40}  # short episodes: timeouts as well as collisions


def test_the_adapter_steps_as_dummy_vec_env_over_single_envs():
    n = 3
    native = UavVecEnv(n, "b", seed=5, **KW)
    dummy = DummyVecEnv([lambda: reppo.UavEnv("b", **KW) for _ in range(n)])
    dummy.seed(5)
    np.testing.assert_array_equal(native.reset(), dummy.reset())
    rng = np.random.default_rng(3)
    ended = truncated = 0
    for t in range(300):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        on, rn, dn, infn = native.step(a)
        od, rd, dd, infd = dummy.step(a)
        np.testing.assert_array_equal(on, od, err_msg=f"step {t}")
        np.testing.assert_array_equal(rn, rd.astype(np.float32), err_msg=f"step {t}")
        np.testing.assert_array_equal(dn, dd, err_msg=f"step {t}")
        for i in np.flatnonzero(dn):
            ended += 1
            np.testing.assert_array_equal(infn[i]["terminal_observation"], infd[i]["terminal_observation"])
            assert infn[i]["TimeLimit.truncated"] == infd[i].get("TimeLimit.truncated", False), t
            truncated += int(infn[i]["TimeLimit.truncated"])
    assert ended > 5 and truncated > 0, (ended, truncated)
    assert native.get_attr("contract") == [native.vector_env.contract] * n


def test_sb3_ppo_trains_on_the_native_vector_env_and_its_policy_flies():
    venv = VecMonitor(UavVecEnv(4, "a", seed=1))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=1, device="cpu")
    model.learn(512)
    assert model.num_timesteps >= 512
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (4, 2) and np.all(np.abs(action) <= 1.0 + 1e-6)
    with pytest.raises(TypeError, match="autoreset_mode"):
        UavVecEnv(2, "a", autoreset_mode=None)
