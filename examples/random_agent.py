"""A random agent on the RE-PPO UAV env: success, collision and timeout rates.

    pip install maturin gymnasium numpy && (cd crates/python && maturin develop --release)
    python examples/random_agent.py [--env reppo/UAV-B-v0] [--episodes 200] [--gif-frame out.npy]
"""

import argparse
from collections import Counter

import gymnasium as gym
import numpy as np

import reppo  # noqa: F401  (registers reppo/UAV-A-v0, reppo/UAV-B-v0, reppo/UAV-City-v0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--env", default="reppo/UAV-B-v0")
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--envs", type=int, default=16, help="native vector env size")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    envs = gym.make_vec(args.env, num_envs=args.envs)  # the native Rust vector env
    envs.action_space.seed(args.seed)
    obs, info = envs.reset(seed=args.seed)
    outcomes: Counter = Counter()
    returns, ret = [], np.zeros(args.envs)
    while sum(outcomes.values()) < args.episodes:
        obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
        ret += reward
        for i in np.flatnonzero(terminated | truncated):
            outcomes[info["outcome"][i]] += 1
            returns.append(ret[i])
            ret[i] = 0.0
    n = sum(outcomes.values())
    print(f"{args.env}: {n} episodes of a random agent")
    for k in ("success", "collision", "timeout"):
        print(f"  {k:<9} {outcomes[k] / n:6.1%}")
    print(f"  mean return {np.mean(returns):.3f}")

    # One picture of a single env (render_mode="rgb_array" gives an [H, W, 3] array).
    env = gym.make(args.env, render_mode="rgb_array", render_width=400, render_height=420)
    env.reset(seed=args.seed)
    for _ in range(10):
        env.step(env.action_space.sample())
    frame = env.render()
    print(f"  rendered frame {frame.shape} {frame.dtype}")


if __name__ == "__main__":
    main()
