"""The hand-written pilots from Python."""

import gymnasium as gym
import numpy as np
import pytest

import reppo


def _fly(env, pilot, seed):
    obs, info = env.reset(seed=seed)
    path = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(pilot(obs))
        if terminated or truncated:
            return info


@pytest.mark.parametrize("scenario", ["a", "b", "city"])
def test_the_oracle_reaches_every_target(scenario):
    env = gym.make(f"reppo/UAV-{ {'a': 'A', 'b': 'B', 'city': 'City'}[scenario] }-v0")
    pilot = reppo.policies.AStarOracle(env)
    for seed in range(10):
        assert _fly(env, pilot, seed)["outcome"] == "success"


def test_the_reactive_rule_flies_and_never_needs_the_map():
    env = reppo.UavEnv("a")
    pilot = reppo.policies.Reactive(env)
    outcomes = [_fly(env, pilot, s)["outcome"] for s in range(20)]
    assert outcomes.count("success") >= 5
    a = pilot(np.zeros(64, np.float32))
    assert a.shape == (2,) and np.all(np.abs(a) <= 1)


def test_the_frontier_explorer_finds_targets_in_a_maze_it_maps_itself():
    env = reppo.UavEnv("maze")
    pilot = reppo.policies.Frontier(env)
    outcomes = [_fly(env, pilot, s)["outcome"] for s in range(10)]
    assert outcomes.count("success") >= 9, outcomes
    floor = reppo.policies.Reactive(env)
    assert [_fly(env, floor, s)["outcome"] for s in range(10)].count("success") < 9


def test_the_frontier_explorer_flies_free_altitude():
    env = gym.make("reppo/UAV-B3D-v0")
    pilot = reppo.policies.Frontier(env)
    outcomes = [_fly(env, pilot, s)["outcome"] for s in range(10)]
    assert outcomes.count("success") >= 8, outcomes
    assert "collision" not in outcomes


def test_regression_pilots_give_the_climb_at_free_altitude():
    # The pilots' Python binding returned (a0, a1) only, so at free altitude the env
    # refused every action of the oracle.
    env = gym.make("reppo/UAV-B3D-v0")
    pilot = reppo.policies.AStarOracle(env)
    env.reset(seed=0)
    assert pilot().shape == (3,)
    assert _fly(env, pilot, 1)["outcome"] == "success"


def test_pilots_refuse_other_envs():
    with pytest.raises(TypeError):
        reppo.policies.AStarOracle(gym.make("CartPole-v1"))
    with pytest.raises(ValueError):
        reppo._reppo.Pilot("wizard")
