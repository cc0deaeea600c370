import numpy as np
import pytest

import reppo  # noqa: F401  (registers the env ids)

SCENARIOS = ["a", "b", "city"]
IDS = ["reppo/UAV-A-v0", "reppo/UAV-B-v0", "reppo/UAV-City-v0"]


@pytest.fixture
def rng():
    return np.random.default_rng(0)
