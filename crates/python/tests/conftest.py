import numpy as np
import pytest

import reppo  # noqa: F401  (registers the env ids)

SCENARIOS = ["a", "b", "city"]
IDS = ["reppo/UAV-A-v0", "reppo/UAV-B-v0", "reppo/UAV-City-v0"]


@pytest.fixture
def rng():
    return np.random.default_rng(0)


@pytest.fixture
def map_body_run(tmp_path):
    """A short RE-PPO run whose OMI reads a 5 x 5 map window through its own MLP (the
    `map` option): its run folder."""
    run = tmp_path / "map-body"
    reppo.train(
        config={"sim": {"map": {"window": 5, "cell": 2.0}},
                "net": {"obs_mode": "relative", "body": {"kind": "omi", "map": [16, 8]}},
                "ppo": {"num_envs": 4, "num_steps": 32, "seqs_per_minibatch": 4, "update_epochs": 1}},
        scenario="b", method="re-ppo", steps=256, out=str(run), eval_episodes=1,
    )
    return run
