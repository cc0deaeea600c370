"""ASHA over RE-PPO's learning rate and sequence-chunk length in Scenario B, on Ray Tune.

    pip install 'ray[tune]'          # into the venv that has reppo (scripts/test-python.sh)
    python examples/tune_ppo.py                      # 12 trials of up to 300k steps, local Ray
    python examples/tune_ppo.py --address auto       # on a running cluster (docs/CLUSTER.md)
    python examples/tune_ppo.py --samples 2 --steps 16384 --grace 1   # a smoke test

Each trial is one reppo run (``reppo.ray.Trainable``); an iteration is
``--updates-per-iteration`` PPO updates (4 x 2,048 env steps by default) and reports the
success rate over the last 100 training episodes, which ASHA compares across trials at
its rungs. The best trial's config and its held-out evaluation are printed.
"""

import argparse

import ray
from ray import tune
from ray.tune.schedulers import ASHAScheduler

from reppo.ray import Trainable


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=12, help="trials")
    p.add_argument("--steps", type=int, default=300_000, help="env steps of a full trial")
    p.add_argument("--updates-per-iteration", type=int, default=4)
    p.add_argument("--grace", type=int, default=8, help="ASHA's grace period, iterations")
    p.add_argument("--address", help="Ray cluster address (default: a local Ray)")
    p.add_argument("--storage", default=None, help="Tune's storage path (default ~/ray_results)")
    a = p.parse_args()

    ray.init(address=a.address)
    iterations = -(-a.steps // (2048 * a.updates_per_iteration))
    tuner = tune.Tuner(
        tune.with_resources(Trainable, {"cpu": 1}),
        param_space={
            "scenario": "b",
            "method": "re-ppo",
            "steps": a.steps,
            "threads": 1,
            "eval_episodes": 100,
            "seed": tune.randint(1, 10_000),
            "updates_per_step": a.updates_per_iteration,
            "config": {
                "ppo": {
                    "learning_rate": tune.loguniform(3e-5, 1e-3),
                    # Chunks of the rollout's 128 steps that the GRU is unrolled over.
                    "seq_len": tune.choice([4, 8, 16, 32, 64]),
                }
            },
        },
        tune_config=tune.TuneConfig(
            metric="recent_success",
            mode="max",
            num_samples=a.samples,
            scheduler=ASHAScheduler(max_t=max(iterations, 1), grace_period=min(a.grace, max(iterations, 1))),
        ),
        run_config=tune.RunConfig(name="reppo-asha-b", storage_path=a.storage),
    )
    grid = tuner.fit()
    best = grid.get_best_result()
    ppo = best.config["config"]["ppo"]
    print(f"best: learning_rate {ppo['learning_rate']:.2e}, seq_len {ppo['seq_len']}, seed {best.config['seed']}")
    print(f"  recent_success {best.metrics['recent_success']:.2f} at step {best.metrics['global_step']}")
    if "eval/success_rate" in best.metrics:
        print(f"  held-out success {best.metrics['eval/success_rate']:.2f} (100 episodes, mean action)")
    else:
        print("  (stopped before the end of its budget: no held-out evaluation)")


if __name__ == "__main__":
    main()
