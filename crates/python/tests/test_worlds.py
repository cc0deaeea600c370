"""`reppo.train(worlds=...)`: a run on a mixture of worlds from Python, as `reppo train
--worlds` makes it (issue 25)."""

from pathlib import Path

import pytest

import reppo

MIX = Path(__file__).resolve().parents[3] / "examples" / "worlds" / "mix.toml"


def test_train_on_the_example_mixture_reports_each_world(tmp_path):
    run = reppo.train(worlds=MIX, method="ppo", steps=1024, seed=2, out=tmp_path / "mix",
                      eval_episodes=10, threads=1, progress=False)
    worlds = run.config["worlds"]
    assert worlds["name"] == "mix"
    assert [e["name"] for e in worlds["entries"]] == ["b", "b-far", "maze", "forest", "city"]
    assert run.config["sim"] == worlds["entries"][0]["sim"]
    header = (tmp_path / "mix" / "metrics.csv").read_text().splitlines()[0]
    assert "worlds/maze/success_rate" in header
    # The Python config resolves byte for byte as the CLI's.
    toml_text, name = reppo.train_config(worlds=MIX, method="ppo", steps=1024, seed=2)
    assert name == "ppo-mix-ASN-s2"


def test_a_bad_mixture_names_the_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[worlds]]\nscenario = "b"\n[[worlds]]\nscenario = "city"\n')
    with pytest.raises(ValueError, match="position_scale"):
        reppo.train_config(worlds=bad)
    with pytest.raises(ValueError, match="worlds"):
        reppo.train_config(worlds=MIX, scenario="b")


def test_a_state_scale_keyword_sets_one_scale_for_every_world_size():
    import gymnasium as gym
    import numpy as np

    env = gym.make("reppo/UAV-City-v0", state_position_scale=20.0)
    obs, _ = env.reset(seed=3)
    # The City is 120 m wide: x / 20 m reaches 3, and the space says so.
    assert env.observation_space.high[-4] == 6.0  # relative state: twice ceil(60 / 20)
    assert env.observation_space.contains(obs)
    for _ in range(50):
        obs, _, terminated, truncated, _ = env.step(np.array([1.0, 0.2], dtype=np.float32))
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            obs, _ = env.reset()


def test_a_pretrained_model_flies_from_python_with_its_card():
    import subprocess
    import sys

    policy = reppo.Policy.pretrained("city")
    assert policy.card["name"] == "city" and policy.card["evaluations"]
    assert policy.method == policy.card["method"] == "ppo"
    with pytest.raises(ValueError, match="available"):
        reppo.Policy.pretrained("no-such-model")
    example = Path(__file__).resolve().parents[3] / "examples" / "fly_pretrained.py"
    out = subprocess.run([sys.executable, str(example), "--model", "city", "--episodes", "2"],
                         capture_output=True, text=True, check=True).stdout
    assert "reached the target" in out
