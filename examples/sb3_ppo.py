"""Stable-Baselines3 PPO on the RE-PPO UAV env, then its success rate on fresh episodes.

    pip install maturin gymnasium numpy stable-baselines3 && (cd crates/python && maturin develop --release)
    python examples/sb3_ppo.py [--env reppo/UAV-A-v0] [--steps 50000] [--eval-episodes 100]

SB3's PPO has no recurrent policy (this is the paper's "PPO"/"DRPAR-PPO" baseline with an
MLP, not RE-PPO's GRU); the default small budget only shows the plumbing. It trains on
``reppo.sb3.UavVecEnv``, SB3's ``VecEnv`` over the native vector env (every env stepped
in Rust, the same data as ``make_vec_env`` over single envs). Success comes from
``info["is_success"]``, which SB3 also logs as ``rollout/success_rate``.
"""

import argparse

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecMonitor

import reppo  # noqa: F401  (registers the env ids)
from reppo.sb3 import UavVecEnv


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--env", default="reppo/UAV-A-v0")
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--envs", type=int, default=8)
    ap.add_argument("--eval-episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--obs-mode", default="relative", choices=["relative", "absolute"])
    args = ap.parse_args()

    # The env id's world (its scenario, or the mixture of worlds it makes).
    world = gym.spec(args.env).kwargs
    venv = VecMonitor(UavVecEnv(args.envs, seed=args.seed, obs_mode=args.obs_mode, **world))
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=256, learning_rate=3e-4,
                gamma=0.99, seed=args.seed, verbose=0, device="cpu")
    model.learn(total_timesteps=args.steps)

    env = gym.make(args.env, obs_mode=args.obs_mode)
    wins = 0
    obs, _ = env.reset(seed=10_000 + args.seed)  # a stream of episodes unseen in training
    for _ in range(args.eval_episodes):
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        wins += bool(info["is_success"])
        obs, _ = env.reset()
    print(f"{args.env}: SB3 PPO after {args.steps} steps: success rate "
          f"{wins / args.eval_episodes:.1%} over {args.eval_episodes} episodes")


if __name__ == "__main__":
    main()
