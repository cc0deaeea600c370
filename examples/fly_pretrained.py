"""Fly a pretrained pilot in a Gymnasium env, no training: the generalist (models/generalist)
in the committed maze scene, its mean action, GRU-free (hidden_size 0) or not.

    python examples/fly_pretrained.py [--model generalist] [--scene examples/scenes/maze.toml] [--episodes 10]
"""

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import reppo

p = argparse.ArgumentParser()
p.add_argument("--model", default="generalist")
p.add_argument("--scene", default=str(Path(__file__).parent / "scenes" / "maze.toml"))
p.add_argument("--episodes", type=int, default=10)
a = p.parse_args()

policy = reppo.Policy.pretrained(a.model)
print(policy.card["summary"])
# The env the model was trained with (its sensor, UAV, rewards, state scale), in the scene.
kwargs = {k: v for k, v in policy.env_kwargs().items() if k != "scenario"}
env = gym.make("reppo/UAV-Scene-v0", scene=a.scene, **kwargs)
wins = 0
for episode in range(a.episodes):
    obs, _ = env.reset(seed=episode)
    hidden = None
    while True:
        action, _, hidden = policy.act(obs, hidden)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            wins += info["outcome"] == "success"
            print(f"episode {episode}: {info['outcome']} after {info['steps']} steps")
            break
print(f"{wins}/{a.episodes} reached the target")
