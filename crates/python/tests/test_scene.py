"""reppo/UAV-Scene-v0: a user's world from a scene file or a dict, in Gymnasium's checker,
the vector env, copies, training and zero-shot evaluation."""

import copy
import os
import pickle
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import reppo

EXAMPLES = Path(__file__).resolve().parents[3] / "examples" / "scenes"
SMALL = {
    "name": "two-rooms",
    "arena": {"size": [30.0, 20.0]},
    "obstacles": [
        {"kind": "box", "center": [0.0, -4.0], "size": [1.0, 12.0]},
        {"kind": "polygon", "points": [[6, 2], [12, 2], [12, 8], [9, 8], [9, 5], [6, 5]]},
        {"kind": "circle", "center": [-8.0, 4.0], "radius": 1.0},
    ],
    "spawn": {"pairs": [{"start": [-10.0, -6.0], "target": [10.0, -6.0], "heading_deg": 90.0}]},
}


@pytest.mark.parametrize("name", ["maze", "forest", "footprints"])
def test_example_scenes_pass_the_env_checker(name):
    env = gym.make("reppo/UAV-Scene-v0", scene=EXAMPLES / f"{name}.toml", render_mode="rgb_array",
                   render_width=160, render_height=170)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not [str(x.message) for x in w]
    assert env.unwrapped.config["scene"]["name"] == name
    env.reset(seed=0)
    assert env.render().shape == (170, 160, 3)


def test_a_scene_given_as_a_dict_uses_its_fixed_pair_and_heading():
    env = reppo.UavEnv(scene=SMALL, obs_mode="absolute")
    assert env.scenario == "scene"
    for seed in range(3):
        env.reset(seed=seed)
        x, y, heading, _ = env.pose
        assert (x, y) == (-10.0, -6.0)
        assert env.target == (10.0, -6.0)
        assert heading == pytest.approx(np.pi / 2)
    # Copies and pickles keep the scene.
    env.step([1.0, 0.0])
    for other in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        assert other.pose == env.pose
        assert other.config["scene"] == env.config["scene"]


def test_bad_scenes_raise_naming_the_item():
    bad = dict(SMALL, obstacles=[{"kind": "polygon", "points": [[0, 0], [4, 4], [4, 0], [0, 4]]}])
    with pytest.raises(ValueError, match=r"scene\.obstacles\[0\]\.points.*self-intersecting"):
        reppo.UavEnv(scene=bad)
    with pytest.raises(ValueError, match="unknown field"):
        reppo.UavEnv(scene=dict(SMALL, walls=3))
    with pytest.raises(ValueError, match="a scene sets the scenario to `scene`"):
        reppo.UavEnv("b", scene=SMALL)
    with pytest.raises(ValueError, match="missing.toml"):
        reppo.UavEnv(scene="missing.toml")


def test_the_vector_env_steps_a_scene():
    env = gym.make_vec("reppo/UAV-Scene-v0", num_envs=4, scene=EXAMPLES / "forest.toml")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (4, 64)
    for _ in range(20):
        obs, r, term, trunc, info = env.step(np.ones((4, 2), dtype=np.float32))
        assert np.isfinite(obs).all() and np.isfinite(r).all()


def test_train_in_a_scene_and_evaluate_a_run_zero_shot(tmp_path):
    run = reppo.train(scene=EXAMPLES / "maze.toml", steps=1024, seed=2, out=tmp_path / "maze",
                      eval_episodes=3, threads=1, progress=False)
    assert run.config["sim"]["scenario"] == "scene"
    assert run.config["sim"]["scene"]["name"] == "maze"
    b = reppo.train(scenario="b", steps=1024, seed=2, out=tmp_path / "b", eval_episodes=3,
                    threads=1, progress=False)
    report = b.evaluate(episodes=3, scene=EXAMPLES / "footprints.toml")
    assert report["episodes"] == 3 and report["scenario"] == "scene"
    with pytest.raises(ValueError, match="scene"):
        b.evaluate(episodes=3, scene=tmp_path / "missing.toml")


def test_fine_tune_a_b_pilot_in_a_scene_from_its_weights(tmp_path):
    b = reppo.train(scenario="b", steps=1024, seed=2, out=tmp_path / "b", eval_episodes=2,
                    threads=1, progress=False)
    tuned = reppo.train(scene=EXAMPLES / "footprints.toml", steps=1024, seed=3,
                        out=tmp_path / "tuned", eval_episodes=2, threads=1, progress=False,
                        init_from=b.path)
    assert tuned.config["init_from"] == os.fspath(b.path)
    with pytest.raises(ValueError, match="init_from"):
        reppo.train(scene=EXAMPLES / "footprints.toml", steps=1024, method="ppo",
                    out=tmp_path / "bad", progress=False, init_from=b.path)
    assert not (tmp_path / "bad").exists()
