"""Parity with Stable-Baselines3 (issue 21, step 0): SB3's PPO and this project's learner
trained on the same env with the same settings, network shape and initialisation, and
evaluated on the same held-out episodes.

    # one cell (a learner, a world, a seed) -> <out>/<learner>-<world>-s<seed>.json
    # (learners: sb3, reppo, reppo-<ablation>, re-ppo-sb3, re-ppo-sb3-separate)
    python -m bench.parity.parity run --learner sb3 --world b-far --seed 1 --out docs/results/parity
    # every missing cell of the committed design, in order (resumable: done cells skip)
    python -m bench.parity.parity design --out docs/results/parity [--only sb3] [--max-cells N]
    # docs/results/PARITY.md from the per-run files
    python -m bench.parity.parity report --out docs/results/parity --md docs/results/PARITY.md

Needs a venv with `stable-baselines3` (and torch) and this project's `reppo` package
(`maturin build` of crates/python, installed as a wheel so that a running experiment
uses a fixed copy). A dev/bench tool only: nothing in the project imports it.

Both learners use SB3's common continuous-control settings: gamma 0.99, GAE lambda 0.95,
learning rate 3e-4 (constant), 8 envs x 256 steps, minibatches of 512 shuffled
transitions, 10 epochs, clip 0.2, no entropy bonus, global gradient-norm clip 0.5, Adam
eps 1e-5, and SB3's default `MlpPolicy`: separate actor and critic MLPs of two 64-unit
tanh layers, orthogonal init (gains sqrt 2, 0.01 for the action mean, 1 for the value),
log-std 0. On our side that is `--recipe sb3` (recipes/sb3.toml). Observations carry the
start-relative state (DRPAR), the Gymnasium env's default. Evaluation: the 100 held-out
episodes of eval seed 1000 + seed (`reppo.eval_episode_seeds`), mean and sampled
actions, each learner's own policy flown in the same worlds.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import time
import tomllib
from pathlib import Path

from bench.common import write_json

#: The committed design, fixed before any of its results were seen (2026-12-17).
DESIGN = {
    "learners": ["reppo", "sb3"],
    "worlds": ["b-far", "b"],
    "seeds": [1, 2, 3, 4, 5],
    "steps": 1_500_000,
    "eval_episodes": 100,
    "eval_seed_offset": 1000,
}

#: What each difference between the two learners' usual settings costs (issue 21 step
#: 0): our learner with the parity settings but one thing as it was before, on the hard
#: world, 5 seeds each. Fixed with the design, before any ablation result was seen.
ABLATIONS = {
    # the network of `drpar-ppo`: one ReLU 128-128 trunk shared by actor and critic,
    # under tanh 64-64 heads (the project's default for memoryless methods)
    "shared-trunk": {"drop_net": True},
    # minibatches of 32 sequences of 16 consecutive steps (the default chunking)
    # instead of 512 shuffled transitions
    "seq16": {"ppo": {"seq_len": 16, "seqs_per_minibatch": 32}},
    # the paper's gamma 0.9, GAE lambda 0.97 and learning rate 1e-4
    "paper-settings": {"ppo": {"gamma": 0.9, "gae_lambda": 0.97, "learning_rate": 1e-4}},
    # this learner's defaults for Adam's epsilon (1e-8) and the value-loss scale (CleanRL's
    # 0.5 * 0.5 MSE instead of SB3's 0.5 MSE)
    "eps-vf": {"ppo": {"adam_eps": 1e-8, "vf_coef": 0.5}},
}
ABLATION_WORLDS = ["b-far"]

#: The recurrent question (issue 21: "the recurrent bodies share their GRU the same
#: way"): RE-PPO's OMI body (perception/state embeddings into a GRU 128, DRPAR) with the
#: parity settings, except minibatches of 32 sequences of 16 steps (512 steps, as the
#: parity minibatch; a GRU needs sequences), its critic sharing the actor's body as the
#: paper's network does, or with its own copy (`separate_critic`, sb3-contrib's
#: RecurrentPPO default). World b-far, seeds 1-3 (a RE-PPO run costs about 4x a
#: memoryless one here; 5 seeds did not fit the session beside the SB3 runs). Fixed
#: before any of its results were seen (2026-12-17, with the `separate_critic` option).
_OMI = {"kind": "omi", "perception": [128, 64], "state": [128, 64], "gru": 128}
RECURRENT = {
    "re-ppo-sb3": {"method": "re-ppo", "ppo": {"seq_len": 16, "seqs_per_minibatch": 32},
                   "net": {"obs_mode": "relative", "body": _OMI, "actor": [64, 64],
                           "critic": [64, 64]}},
    "re-ppo-sb3-separate": {"method": "re-ppo", "ppo": {"seq_len": 16, "seqs_per_minibatch": 32},
                            "net": {"obs_mode": "relative", "body": _OMI, "actor": [64, 64],
                                    "critic": [64, 64], "separate_critic": True}},
}
RECURRENT_WORLDS = ["b-far"]
RECURRENT_SEEDS = [1, 2, 3]

#: The worlds: Gymnasium kwargs over `reppo/UAV-B-v0`, and the same as config sections.
WORLDS = {
    "b": {"kwargs": {}, "sim": {}},
    "b-far": {"kwargs": {"spawn_min_distance": 25.0}, "sim": {"spawn": {"min_distance": 25.0}}},
}

SB3_SETTINGS = dict(
    n_steps=256,
    batch_size=512,
    n_epochs=10,
    gamma=0.99,
    gae_lambda=0.95,
    learning_rate=3e-4,
    ent_coef=0.0,
    clip_range=0.2,
    vf_coef=0.5,
    max_grad_norm=0.5,
)
N_ENVS = 8


def _commit() -> str:
    """The commit the experiment runs from: `PARITY_COMMIT` (set when running from a copy
    of the harness outside the repository), else the repository's HEAD."""
    if os.environ.get("PARITY_COMMIT"):
        return os.environ["PARITY_COMMIT"]
    try:
        return subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True,
            cwd=Path(__file__).resolve().parent,
        ).stdout.strip()
    except Exception:  # noqa: BLE001 - a copy outside git records no commit
        return "unknown"


def _write_json(path: Path, value: dict) -> None:
    write_json(os.fspath(path), value, newline=True, allow_nan=False)


def _finite(x):
    """A logged number as a JSON number (numpy scalars included), or None if not finite."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _fly(env, act, seeds) -> dict:
    """Flies the episodes `seeds` in `env` with `act(obs) -> action`; success and the
    other outcomes' rates."""
    outcomes = {"success": 0, "collision": 0, "timeout": 0}
    lengths = []
    for s in seeds:
        obs, _ = env.reset(options={"episode_seed": int(s)})
        done, n = False, 0
        while not done:
            obs, _, term, trunc, info = env.step(act(obs))
            done, n = term or trunc, n + 1
        outcomes[info["outcome"]] += 1
        lengths.append(n)
    k = max(len(seeds), 1)
    return {f"{o}_rate": c / k for o, c in outcomes.items()} | {"mean_length": sum(lengths) / k}


def run_sb3(world: str, seed: int, steps: int, seeds) -> dict:
    import gymnasium as gym
    import numpy as np
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    import reppo  # noqa: F401  (registers the ids)

    torch.set_num_threads(int(os.environ.get("PARITY_THREADS", "2")))
    kwargs = WORLDS[world]["kwargs"]

    class Log(BaseCallback):
        """Per update: training success of the episodes that ended in its rollout, and
        SB3's diagnostics of the update before it."""

        def __init__(self):
            super().__init__()
            self.rows, self.ended, self.wins = [], 0, 0

        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done:
                    self.ended += 1
                    self.wins += bool(info.get("is_success"))
            return True

        def _on_rollout_start(self) -> None:
            if self.num_timesteps > 0:
                self._row()

        def _on_training_end(self) -> None:
            self._row()  # the last update's diagnostics

        def _row(self) -> None:
            v = self.model.logger.name_to_value
            self.rows.append({
                "global_step": int(self.num_timesteps),
                "episodes": self.ended,
                "success_rate": self.wins / self.ended if self.ended else None,
                "approx_kl": _finite(v.get("train/approx_kl")),
                "clipfrac": _finite(v.get("train/clip_fraction")),
                "entropy": _finite(-v["train/entropy_loss"]) if "train/entropy_loss" in v else None,
                "explained_variance": _finite(v.get("train/explained_variance")),
            })
            self.ended = self.wins = 0

    venv = make_vec_env("reppo/UAV-B-v0", n_envs=N_ENVS, seed=seed, env_kwargs=kwargs)
    model = PPO("MlpPolicy", venv, seed=seed, verbose=0, device="cpu", **SB3_SETTINGS)
    log = Log()
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps, callback=log)
    train_s = time.perf_counter() - t0
    env = gym.make("reppo/UAV-B-v0", **kwargs).unwrapped
    evals = {
        mode: _fly(env, lambda o, d=(mode == "mean"): model.predict(o, deterministic=d)[0], seeds)
        for mode in ("mean", "sampled")
    }
    return {"curve": log.rows, "eval": evals, "train_seconds": train_s,
            "steps": int(model.num_timesteps),
            "versions": {"stable_baselines3": __import__("stable_baselines3").__version__,
                         "torch": torch.__version__, "numpy": np.__version__}}


def run_reppo(world: str, seed: int, steps: int, seeds, out: Path, variant: str = "") -> dict:
    import reppo

    toml_text, _ = reppo.train_config(
        scenario="b", recipe="sb3", steps=steps, seed=seed, eval_episodes=0,
        threads=int(os.environ.get("PARITY_THREADS", "2")),
    )
    cfg = tomllib.loads(toml_text)
    for section, values in WORLDS[world]["sim"].items():
        cfg["sim"].setdefault(section, {}).update(values)
    if variant:
        change = ABLATIONS.get(variant) or RECURRENT[variant]
        if change.get("drop_net"):
            del cfg["net"]
        if "method" in change:
            cfg["method"] = change["method"]
        if "net" in change:
            cfg["net"] = json.loads(json.dumps(change["net"]))
        for k, v in change.get("ppo", {}).items():
            cfg["ppo"][k] = v
    # Run folders (checkpoints, logs) are kept beside, not in, the committed results.
    folders = Path(os.environ.get("PARITY_FOLDERS", out / "folders"))
    folder = folders / (f"reppo-{variant}-{world}-s{seed}" if variant else f"reppo-{world}-s{seed}")
    if folder.exists():
        import shutil
        shutil.rmtree(folder)  # an interrupted cell restarts from scratch
    t0 = time.perf_counter()
    run = reppo.train(config=cfg, out=folder, progress=False)
    train_s = time.perf_counter() - t0
    curve = [{
        "global_step": int(m["global_step"]),
        "episodes": int(m["charts/episodes"]),
        "success_rate": _finite(m["charts/success_rate"]),
        "approx_kl": _finite(m["losses/approx_kl"]),
        "clipfrac": _finite(m["losses/clipfrac"]),
        "entropy": _finite(m["losses/entropy"]),
        "explained_variance": _finite(m["losses/explained_variance"]),
    } for m in run.metrics]
    # The same held-out episodes in the Gymnasium env, as SB3 is flown.
    import gymnasium as gym
    env = gym.make("reppo/UAV-B-v0", **WORLDS[world]["kwargs"]).unwrapped
    evals = {mode: _fly_policy(env, run.policy(), mode == "sampled", seed, seeds)
             for mode in ("mean", "sampled")}
    # Cross-check: Rust's own evaluation of the mean action on the same seeds.
    rust = run.evaluate(episodes=len(seeds), seed=DESIGN["eval_seed_offset"] + seed)
    assert [int(r["seed"]) for r in rust["results"]] == [int(s) for s in seeds], "eval seeds differ"
    evals["mean_rust"] = {k: rust[k] for k in ("success_rate", "collision_rate", "timeout_rate", "mean_length")}
    # The config the run trained with (the world's changes included), as its folder has it.
    return {"curve": curve, "eval": evals, "train_seconds": train_s, "steps": run.global_step,
            "config": (folder / "config.toml").read_text()}


def _fly_policy(env, policy, stochastic: bool, seed: int, seeds) -> dict:
    """`reppo.Policy` flown episode by episode: its mean action, or a sample of its
    Gaussian (numpy's generator seeded by `seed`); its GRU state reset at each start."""
    import numpy as np

    rng = np.random.default_rng(seed)
    std = np.exp(np.asarray(policy.log_std, dtype=np.float64))
    state = {"h": None}

    def act(obs):
        mean, _, state["h"] = policy.act(obs, state["h"])
        a = np.asarray(mean, dtype=np.float64).reshape(-1)
        if stochastic:
            a = a + std * rng.standard_normal(a.shape)
        return a.astype(np.float32)

    outcomes = {"success": 0, "collision": 0, "timeout": 0}
    lengths = []
    for s in seeds:
        obs, _ = env.reset(options={"episode_seed": int(s)})
        state["h"] = None
        done, n = False, 0
        while not done:
            obs, _, term, trunc, info = env.step(act(obs))
            done, n = term or trunc, n + 1
        outcomes[info["outcome"]] += 1
        lengths.append(n)
    k = max(len(seeds), 1)
    return {f"{o}_rate": c / k for o, c in outcomes.items()} | {"mean_length": sum(lengths) / k}


def cell(learner: str, world: str, seed: int, steps: int, out: Path) -> Path:
    import reppo

    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{learner}-{world}-s{seed}.json"
    seeds = reppo.eval_episode_seeds(DESIGN["eval_seed_offset"] + seed, DESIGN["eval_episodes"])
    t0 = time.perf_counter()
    if learner == "sb3":
        r = run_sb3(world, seed, steps, seeds)
    elif learner == "reppo":
        r = run_reppo(world, seed, steps, seeds, out)
    elif learner.startswith("reppo-") and learner[6:] in ABLATIONS:
        r = run_reppo(world, seed, steps, seeds, out, variant=learner[6:])
    elif learner in RECURRENT:
        r = run_reppo(world, seed, steps, seeds, out, variant=learner)
    else:
        raise SystemExit(f"unknown --learner {learner!r}: expected sb3, reppo, "
                         + ", ".join([f"reppo-{v}" for v in ABLATIONS] + list(RECURRENT)))
    r.update({"learner": learner, "world": world, "seed": seed, "budget": steps,
              "wall_seconds": time.perf_counter() - t0, "commit": _commit(),
              "eval_episode_seeds": [str(s) for s in seeds],
              "machine": f"{os.cpu_count()} cores", "threads": os.environ.get("PARITY_THREADS", "2")})
    _write_json(path, r)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(prog="python -m bench.parity.parity", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--learner", required=True)
    r.add_argument("--world", required=True, choices=sorted(WORLDS))
    r.add_argument("--seed", type=int, required=True)
    r.add_argument("--steps", type=int, default=DESIGN["steps"])
    r.add_argument("--out", type=Path, required=True)
    d = sub.add_parser("design")
    d.add_argument("--out", type=Path, required=True)
    d.add_argument("--only", choices=DESIGN["learners"])
    d.add_argument("--max-cells", type=int, default=10**9)
    d.add_argument("--ablations", action="store_true",
                   help="the ablation cells (our learner, one difference each) instead")
    d.add_argument("--recurrent", action="store_true",
                   help="the recurrent cells (RE-PPO, shared or separate critic) instead")
    p = sub.add_parser("report")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--md", type=Path, required=True)
    a = ap.parse_args()
    if a.cmd == "run":
        print(cell(a.learner, a.world, a.seed, a.steps, a.out))
    elif a.cmd == "design":
        done = 0
        learners = ([f"reppo-{v}" for v in ABLATIONS] if a.ablations
                    else list(RECURRENT) if a.recurrent else DESIGN["learners"])
        worlds = (ABLATION_WORLDS if a.ablations
                  else RECURRENT_WORLDS if a.recurrent else DESIGN["worlds"])
        seeds = RECURRENT_SEEDS if a.recurrent else DESIGN["seeds"]
        for world in worlds:
            for seed in seeds:
                for learner in learners:
                    if a.only and learner != a.only:
                        continue
                    if (a.out / f"{learner}-{world}-s{seed}.json").exists():
                        continue
                    if done >= a.max_cells:
                        return
                    t0 = time.perf_counter()
                    path = cell(learner, world, seed, DESIGN["steps"], a.out)
                    done += 1
                    print(f"{path} ({time.perf_counter() - t0:.0f} s)", flush=True)
    else:
        from .report import write_report
        write_report(a.out, a.md, DESIGN)


if __name__ == "__main__":
    main()
