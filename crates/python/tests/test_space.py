"""Free altitude from Python: reppo/UAV-B3D-v0 and reppo/UAV-City3D-v0 in Gymnasium's
checker, the vector env, the 3D state, training and a trained policy acting."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import reppo


@pytest.mark.parametrize("env_id", ["reppo/UAV-B3D-v0", "reppo/UAV-City3D-v0"])
def test_space_ids_pass_the_env_checker(env_id):
    env = gym.make(env_id, render_mode="rgb_array", render_width=160, render_height=170)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not [str(x.message) for x in w]
    assert env.observation_space.shape == (186,) and env.action_space.shape == (3,)


def test_the_climb_action_changes_altitude_in_the_state():
    env = reppo.UavEnv("b3d", obs_mode="relative")
    obs, _ = env.reset(seed=3)
    assert obs[182] == 0.0  # z - z0
    obs, _, term, _, info = env.step([-1.0, 0.0, 1.0])  # hover, full climb
    if info["outcome"] == "running":
        assert obs[182] == pytest.approx(1.5 / env.config["space"]["ceiling"], abs=1e-6)
        assert obs[185] == 1.0
    with pytest.raises(ValueError, match="3 components"):
        env.step([0.0, 0.0])


def test_the_vector_env_steps_three_actions():
    env = gym.make_vec("reppo/UAV-City3D-v0", num_envs=3)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (3, 186)
    for _ in range(10):
        obs, r, term, trunc, info = env.step(np.zeros((3, 3), dtype=np.float32))
        assert np.isfinite(obs).all()


def test_train_in_b3d_and_act_with_the_policy(tmp_path):
    run = reppo.train(scenario="b3d", steps=1024, seed=1, out=tmp_path / "b3d",
                      eval_episodes=2, threads=1, progress=False)
    assert run.config["sim"]["scenario"] == "b3d"
    policy = run.policy()
    assert (policy.obs_dim, policy.action_dim) == (186, 3)
    env = reppo.UavEnv(**policy.env_kwargs())
    obs, _ = env.reset(seed=0)
    h = None
    for _ in range(20):
        mean, value, h = policy.act(obs, h)
        assert mean.shape == (3,) and np.isfinite(value)
        obs, _, term, trunc, _ = env.step(np.clip(mean, -1, 1))
        if term or trunc:
            obs, _ = env.reset()
            h = None
