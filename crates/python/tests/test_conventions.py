"""Gymnasium conventions (issue 20 item 4): every registered id can be made without
arguments, the call order is enforced on the unwrapped and the vector env, and actions
that are not numbers raise instead of stepping."""

import copy
import pickle
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import reppo
from reppo.env import DEFAULT_SCENE

EXAMPLES = Path(__file__).resolve().parents[3] / "examples" / "scenes"


def _scene_content(config):
    """The scene of a resolved config without its `source` (the path it was read from)."""
    return {k: v for k, v in config["scene"].items() if k != "source"}


def _reppo_ids():
    ids = sorted(i for i in gym.registry if i.startswith("reppo/"))
    # One id per world, and the mixture's (it makes the embedded example mixture).
    assert set(ids) == set(reppo.ENV_IDS) | {reppo.MIX_ID}
    return ids


# --- the default scene ---------------------------------------------------------------


def test_make_scene_without_scene_uses_the_embedded_example():
    env = gym.make("reppo/UAV-Scene-v0")
    assert env.unwrapped.scenario == "scene"
    assert env.unwrapped.config["scene"]["name"] == "maze"
    maze = gym.make("reppo/UAV-Scene-v0", scene=EXAMPLES / "maze.toml")
    assert _scene_content(env.unwrapped.config) == _scene_content(maze.unwrapped.config)
    # Same world: the same episodes for the same seed.
    o1, i1 = env.reset(seed=3)
    o2, i2 = maze.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    assert i1 == i2
    # Also the unwrapped env, scene=None and the vector env.
    for other in (reppo.UavEnv("scene"), reppo.UavEnv("scene", scene=None)):
        assert _scene_content(other.config) == _scene_content(maze.unwrapped.config)
    vec = gym.make_vec("reppo/UAV-Scene-v0", num_envs=2)
    assert isinstance(vec, reppo.UavVectorEnv)
    assert _scene_content(vec.config) == _scene_content(maze.unwrapped.config)
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (2, 64)


def test_make_scene_with_scene_still_chooses_the_world():
    env = gym.make("reppo/UAV-Scene-v0", scene=EXAMPLES / "forest.toml")
    assert env.unwrapped.config["scene"]["name"] == "forest"
    # scene=None elsewhere means "not given": scenario b, no scene.
    assert reppo.UavEnv(scene=None).scenario == "b"
    assert reppo.UavEnv("b", scene=None).config.get("scene") is None


def test_the_embedded_scene_is_the_committed_example_and_ships_in_the_package():
    packaged = Path(DEFAULT_SCENE)
    assert packaged.is_file()
    assert packaged.parent.parent == Path(reppo.__file__).resolve().parent
    assert packaged.read_bytes() == (EXAMPLES / "maze.toml").read_bytes()


def test_every_registered_reppo_id_makes_resets_and_steps_without_arguments():
    # What tools that construct every registered id do (gym.make(id) for each id).
    for env_id in _reppo_ids():
        env = gym.make(env_id)
        obs, info = env.reset(seed=0)
        assert obs in env.observation_space, env_id
        for _ in range(3):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            assert obs in env.observation_space, env_id
            if term or trunc:
                env.reset()
        env.close()
        vec = gym.make_vec(env_id, num_envs=2)
        obs, _ = vec.reset(seed=0)
        assert obs in vec.observation_space, env_id
        obs, *_ = vec.step(vec.action_space.sample())
        assert obs in vec.observation_space, env_id
        vec.close()


# --- order: reset before step / render -----------------------------------------------


def test_step_before_reset_raises_reset_needed():
    env = reppo.UavEnv("b")
    with pytest.raises(ResetNeeded, match=r"before calling env\.reset\(\)"):
        env.step(np.zeros(2, np.float32))
    # Also through gym.make (Gymnasium's OrderEnforcing) and after a failed reset.
    with pytest.raises(ResetNeeded):
        gym.make("reppo/UAV-B-v0").step(np.zeros(2, np.float32))
    with pytest.raises(ValueError):
        env.reset(options={"bad": 1})
    with pytest.raises(ResetNeeded):
        env.step(np.zeros(2, np.float32))
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))


def test_step_before_reset_raises_reset_needed_on_copies_of_an_unreset_env():
    env = reppo.UavEnv("b")
    for other in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        with pytest.raises(ResetNeeded):
            other.step(np.zeros(2, np.float32))
    env.reset(seed=1)
    for other in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        other.step(np.zeros(2, np.float32))


def test_vector_step_before_reset_raises_reset_needed():
    env = reppo.UavVectorEnv(3, "b")
    with pytest.raises(ResetNeeded, match=r"before calling env\.reset\(\)"):
        env.step(np.zeros((3, 2), np.float32))
    with pytest.raises(ResetNeeded):
        gym.make_vec("reppo/UAV-B-v0", num_envs=2).step(np.zeros((2, 2), np.float32))
    env.reset(seed=0)
    env.step(np.zeros((3, 2), np.float32))


def test_render_before_reset_raises_reset_needed():
    env = reppo.UavEnv("b", render_mode="rgb_array", render_width=80, render_height=84)
    with pytest.raises(ResetNeeded, match=r"render\(\) before calling env\.reset\(\)"):
        env.render()
    env.reset(seed=0)
    assert env.render().shape == (84, 80, 3)
    vec = reppo.UavVectorEnv(2, "b", render_mode="rgb_array", render_width=80, render_height=84)
    with pytest.raises(ResetNeeded, match=r"render\(\) before calling env\.reset\(\)"):
        vec.render()
    vec.reset(seed=0)
    assert [f.shape for f in vec.render()] == [(84, 80, 3)] * 2


def test_step_after_the_episode_ended_warns_once_and_keeps_scoring_the_final_pose():
    # Gymnasium's convention (CartPole; OrderEnforcing only checks the first reset):
    # stepping on after terminated/truncated is undefined but allowed, with a warning.
    env = reppo.UavEnv("a", episode_max_steps=3)
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(3):
            *_, term, trunc, info = env.step(np.array([-1.0, 0.0], np.float32))
    assert term or trunc
    pose = env.pose
    with pytest.warns(UserWarning, match="after the episode ended"):
        env.step(np.array([-1.0, 0.0], np.float32))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        *_, info = env.step(np.array([-1.0, 0.0], np.float32))  # warned once per episode
        assert info["outcome"] != "running"
        env.reset()
        env.step(np.array([-1.0, 0.0], np.float32))  # a new episode: no warning
    assert pose != env.pose


# --- actions that are not numbers ----------------------------------------------------


@pytest.mark.parametrize("bad", [None, "ab", [None, 0.5], [0.1, "x"], {"a": 1}, [True, False]])
def test_step_none_raises(bad):
    env = reppo.UavEnv("b")
    env.reset(seed=0)
    before = env.pose
    with pytest.raises(TypeError, match=r"action must be numbers of shape \(2,\)"):
        env.step(bad)
    assert env.pose == before  # not stepped
    env.step(np.zeros(2, np.float32))


def test_step_with_the_wrong_number_of_components_names_the_shape():
    env = reppo.UavEnv("b")
    env.reset(seed=0)
    for bad in ([0.1], [0.1, 0.2, 0.3], np.zeros((2, 2))):
        with pytest.raises(ValueError, match=r"2 components \(shape \(2,\)\)"):
            env.step(bad)
    env.step([0.1, 0.2])  # lists of numbers are fine
    env.step(np.zeros((1, 2), np.float64))


@pytest.mark.parametrize("bad", [None, "ab", [[None, 0.5], [0.0, 0.0]], [["a", "b"], [0, 0]]])
def test_vector_step_none_raises(bad):
    env = reppo.UavVectorEnv(2, "b")
    obs, _ = env.reset(seed=0)
    with pytest.raises(TypeError, match=r"actions must be numbers of shape \(2, 2\)"):
        env.step(bad)
    o2, *_ = env.step(np.zeros((2, 2), np.float32))
    np.testing.assert_array_equal(o2.shape, obs.shape)


def test_vector_step_with_the_wrong_size_names_the_shape():
    env = reppo.UavVectorEnv(3, "a")
    env.reset(seed=0)
    for bad in (np.zeros((4, 2)), np.zeros(5), 0.0):
        with pytest.raises(ValueError, match=r"shape \(3, 2\) \(num_envs, action_dim\)"):
            env.step(bad)
    env.step([[0.0, 0.0]] * 3)
