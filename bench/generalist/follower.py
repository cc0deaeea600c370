"""The guide's follower alone (`Guide::follower_action`, docs/ENVIRONMENT.md section 15) on
the four example scenes: how good the plan the guided pilot reads is, without learning.
Flown from Python through `guide.follow` with a zero action (the env adds the follower's
action to it), the mixture's state scale, 100 episodes per scene (Python reset seeds
100100000 to 100100099: not the episodes of `reppo eval`'s held-out seeds). Writes
docs/results/generalist-guided/follower.json.

    python -m bench.generalist.follower
"""

from __future__ import annotations

import os

import numpy as np

from bench.common import repo_path, write_json
from bench.generalist import generalist as v1
from bench.generalist.guided import OUT

EPISODES = 100
SEED = 1001


def fly(scene_path):
    import reppo

    env = reppo.UavEnv("scene", scene=repo_path(scene_path), guide={"follow": True},
                       state_position_scale=v1.DESIGN["position_scale_m"])
    outcomes = {"success": 0, "collision": 0, "timeout": 0}
    zero = np.zeros(2, np.float32)
    for k in range(EPISODES):
        env.reset(seed=SEED * 100_000 + k)
        while True:
            _, _, term, trunc, info = env.step(zero)
            if term or trunc:
                outcomes[info["outcome"]] += 1
                break
    return outcomes


def main() -> int:
    out = {"episodes": EPISODES, "seed": SEED, "scenes": {}}
    for name, path in v1.DESIGN["held_out_scenes"].items():
        out["scenes"][name] = fly(path)
        print(name, out["scenes"][name], flush=True)
    write_json(os.path.join(OUT, "follower.json"), out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
