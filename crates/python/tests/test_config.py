"""Keyword arguments onto the simulator config: clear Python errors, never a crash."""

import gymnasium as gym
import numpy as np
import pytest

import reppo


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"sensor_rayz": 3}, "sensor_rayz"),
        ({"foo": 1}, "foo"),
        ({"sensor": {"rayz": 3}}, "sensor.rayz"),
        ({"scenario_b": 1}, "scenario_b"),
    ],
)
def test_unknown_keyword_is_a_type_error_naming_it(kwargs, name):
    with pytest.raises(TypeError, match=name.replace(".", r"\.")):
        gym.make("reppo/UAV-B-v0", **kwargs)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"sensor_rays": 0}, "sensor.rays"),
        ({"sensor_length": -1.0}, "sensor.length"),
        ({"arena_size": float("nan")}, "arena_size"),
        ({"episode_max_steps": 0}, "episode.max_steps"),
        ({"pillars_min_count": 9}, "pillars.min_count"),
        ({"sensor_rays": "many"}, "sensor.rays"),
        ({"sensor_rays": 1.5}, "sensor.rays"),
        ({"sensor_rays": -3}, "sensor.rays"),
        ({"reward_set": "XYZ"}, "reward.set"),
        ({"sensor": 5}, "sensor"),
        ({"uav": {"radius": 0.0}}, "uav.radius"),
    ],
)
def test_bad_value_is_a_value_or_type_error_naming_the_field(kwargs, field):
    with pytest.raises((ValueError, TypeError), match=field.replace(".", r"\.")):
        reppo.UavEnv("b", **kwargs)


def test_bad_value_error_names_field_and_keyword():
    with pytest.raises(ValueError) as e:
        reppo.UavEnv("b", sensor_rays=0)
    assert "sensor.rays" in str(e.value) and "sensor_rays" in str(e.value)


def test_bad_scenario_and_obs_mode():
    with pytest.raises(ValueError, match="scenario"):
        reppo.UavEnv("q")
    with pytest.raises(ValueError, match="obs_mode"):
        reppo.UavEnv("b", obs_mode="egocentric")
    with pytest.raises(ValueError, match="obs_mode"):
        reppo.UavVectorEnv(2, "b", obs_mode="egocentric")
    with pytest.raises(TypeError, match="sensor_rayz"):
        reppo.UavVectorEnv(2, "b", sensor_rayz=1)


def test_flat_and_nested_keywords_configure_the_sim():
    a = gym.make("reppo/UAV-B-v0", sensor_rays=7, reward_lambda2=np.float32(0.5))
    b = gym.make("reppo/UAV-B-v0", sensor={"rays": np.int64(7)}, reward={"lambda2": 0.5})
    for env in (a, b):
        assert env.observation_space.shape == (32,)
        assert env.unwrapped.config["sensor"]["rays"] == 7
        assert env.unwrapped.config["reward"]["lambda2"] == 0.5
        obs, _ = env.reset(seed=0)
        assert obs.shape == (32,)
        _, r, *_ = env.step(np.zeros(2, np.float32))
        assert r <= -0.5 + 1e-6


def test_episode_max_steps_truncates_with_timeout():
    env = reppo.UavEnv("a", episode_max_steps=3, layout_seed=5)
    env.reset(seed=0)
    for t in range(3):
        # Full turns in place at the lowest speed (a0 = -1 gives speed 0): no collision.
        _, _, term, trunc, info = env.step(np.array([-1.0, 1.0], np.float32))
    assert trunc and not term and info["outcome"] == "timeout"


def test_layout_seed_fixes_the_layout():
    a = reppo.UavEnv("b", layout_seed=3)
    assert a.config["layout_seed"] == 3
    assert reppo.UavEnv("b", layout_seed=None).config["layout_seed"] is None


def test_a_generators_world_numbers_are_keywords_checked_by_name():
    env = gym.make("reppo/UAV-Maze-v0", world_cell=5.0)
    assert env.unwrapped.scenario == "maze"
    assert env.unwrapped.config["world"] == {"cell": 5.0}
    same = gym.make("reppo/UAV-Maze-v0", world={"cell": 5.0})
    assert same.unwrapped.config == env.unwrapped.config
    # Defaults are not written out, as in a config file.
    assert "world" not in gym.make("reppo/UAV-Forest-v0").unwrapped.config
    with pytest.raises(ValueError, match="world.cell"):
        gym.make("reppo/UAV-Maze-v0", world_cell=1.0)
    with pytest.raises(TypeError, match="world.spokes"):
        gym.make("reppo/UAV-Maze-v0", world={"spokes": 3.0})
    obs, _ = env.reset(seed=3)
    assert obs.shape == (64,)


def test_noise_keywords_reach_the_config_and_the_observation():
    plain = gym.make("reppo/UAV-B-v0")
    assert "noise" not in plain.unwrapped.config
    blind = gym.make("reppo/UAV-B-v0", noise_dropout=1.0)
    assert blind.unwrapped.config["noise"]["dropout"] == 1.0
    obs, _ = blind.reset(seed=2)
    rays = obs[:60].reshape(15, 4)
    assert (rays[:, 0] == 1.0).all(), "every ray reads void"
    with pytest.raises(ValueError, match="noise.dropout"):
        gym.make("reppo/UAV-B-v0", noise={"dropout": 2.0})
