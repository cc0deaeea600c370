"""Free altitude under the recipe (issue 21, step 5): RE-PPO and PPO with the searched
recipes in ``b3d`` and ``city3d``, and in ``b3d`` the two changes the diagnosis
(docs/results/diagnosis/b3d.md) calls for that this learner has: a denser early signal
(the potential-based progressive term, ASNP, with its discount equal to the learner's)
and more exploration (the episodic novelty bonus). The design below is fixed before any
of its runs.

    python -m bench.strong.space run --bin BINARY --work DIR --out docs/results/strong-space [--jobs 2] [--commit SHA]
    python -m bench.strong.space design

``run`` trains every run not yet finished (resuming interrupted ones with ``reppo train
--resume``), flies each final model on its held-out episodes with the mean and with
sampled actions, and writes one JSON per run into ``--out`` (its scores, budget, compute
time, config and commit). Run folders live under ``--work`` (outside the repository);
the JSON files are what is committed. Stop it at any time; rerunning continues.
Version 2 (2026-12-21) adds one arm, ``re-ppo-plane``, after the version-1 arms' results
(its design fixed before its own runs): a curriculum from the plane in three stages of
the same total budget, each a run that starts from the previous stage's network
(``init_from``, ``reppo train --init-from``): first the start and the target at one
altitude (3 m: the plane's task with the free-altitude sensor and actions), then both in
the flying band (1.5-6 m), then `b3d` itself, whose final model is the arm's score on the
held-out episodes; each stage's own evaluation is kept beside it. The planar policy as
initialisation is not tried: a planar network's widths (15 rays, 4 state entries) are
not free altitude's, and no weight transfer between widths exists.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from bench.common import load_json, rates, read_text, repo_path, reppo, run_parallel, selected, train_run, write_json, write_text

DESIGN = {
    "version": 2,
    "seeds": [1, 2, 3],
    "budget": "the recipe's (1.5M env steps)",
    "eval": {"episodes": 100, "seed": "1000 + the training seed", "actions": ["mean", "sampled"]},
    # arm -> (recipe, reward set, worlds)
    "arms": {
        "re-ppo": {"recipe": "strong", "rewards": "ASN", "worlds": ["b3d", "city3d"]},
        "ppo": {"recipe": "strong-ppo", "rewards": "ASN", "worlds": ["b3d", "city3d"]},
        "re-ppo-asnp": {"recipe": "strong", "rewards": "ASNP", "worlds": ["b3d"]},
        "re-ppo-novelty": {"recipe": "recipes/aids/strong-novelty.toml", "rewards": "ASN", "worlds": ["b3d"]},
        # Version 2. Stages run in order, each from the previous one's network; their
        # steps add up to the recipe's budget; `space` overrides the world's [sim.space].
        "re-ppo-plane": {
            "recipe": "strong",
            "rewards": "ASN",
            "worlds": ["b3d"],
            "stages": [
                {"steps": 500_000, "space": {"start_min_altitude": 3.0, "start_max_altitude": 3.0, "target_min_altitude": 3.0, "target_max_altitude": 3.0}},
                {"steps": 500_000, "space": {"start_min_altitude": 1.5, "start_max_altitude": 6.0, "target_min_altitude": 1.5, "target_max_altitude": 6.0}},
                {"steps": 500_000, "space": {}},
            ],
        },
    },
}


def runs():
    """Every run of the design, recurrent ones first (they take the longest)."""
    out = []
    for arm, a in DESIGN["arms"].items():
        for world in a["worlds"]:
            for seed in DESIGN["seeds"]:
                out.append((arm, world, seed))
    out.sort(key=lambda r: (not r[0].startswith("re-ppo"), r))
    return out


def config_text(binary: str, arm: str, world: str, seed: int, steps: int | None = None, episodes: int = 100,
                space: dict | None = None, init_from: str | None = None) -> str:
    """The run's whole config: the recipe over the world, the seed, the held-out
    evaluation seed; for ASNP the shaping's discount set to the learner's; for a stage
    of a curriculum its ``[sim.space]`` values and the network it starts from."""
    a = DESIGN["arms"][arm]
    recipe = a["recipe"]
    if recipe.endswith(".toml"):
        recipe = repo_path(recipe)
    # The config is printed with ASN (it validates; ASNP needs the discount fixed first),
    # then the reward set and the shaping's discount are set.
    text = reppo(
        binary, "train", "--recipe", recipe, "--scenario", world, "--rewards", "ASN",
        "--seed", str(seed), "--eval-seed", str(1000 + seed), "--eval-episodes", str(episodes),
        "--print-config", *(["--steps", str(steps)] if steps else []),
        *(["--init-from", init_from] if init_from else []),
    )
    # The envelope these runs flew (the defaults of their binaries), written out so that a
    # later binary, whose default envelope is issue 44's, makes the same configs.
    from bench.space.envelope import BASE, with_rewards, with_space

    text = with_space(text, BASE)
    if space:
        text = with_space(text, space)
    return with_rewards(text, a["rewards"])


def stage_dirs(work: str, name: str, arm: str) -> list[str]:
    """The run folders of an arm's stages, the last one the run's own folder."""
    n = len(DESIGN["arms"][arm].get("stages", [None]))
    return [os.path.join(work, f"{name}-stage{i + 1}") for i in range(n - 1)] + [os.path.join(work, name)]


def train_one(binary: str, d: str, config) -> None:
    """Trains the run of folder ``d`` (resuming it if it was started) under the config
    ``config()`` returns (printed only for a new run)."""

    def args():
        write_text(d + ".toml", config())
        return ["--config", d + ".toml"]

    train_run(binary, d, args)


def one(binary: str, work: str, out: str, arm: str, world: str, seed: int, commit: str | None, steps=None, episodes=100) -> str:
    name = f"{arm}-{world}-s{seed}"
    result = os.path.join(out, f"{name}.json")
    if os.path.exists(result):
        return f"{name}: done before"
    os.makedirs(work, exist_ok=True)
    dirs = stage_dirs(work, name, arm)
    d = dirs[-1]
    t0 = time.time()
    stages = DESIGN["arms"][arm].get("stages")
    if stages is None:
        train_one(binary, d, lambda: config_text(binary, arm, world, seed, steps, episodes))
    else:
        # `steps` (tests only) scales every stage alike.
        total = sum(st["steps"] for st in stages)
        for i, (st, sd) in enumerate(zip(stages, dirs)):
            n = st["steps"] if steps is None else max(1, steps * st["steps"] // total)
            prev = dirs[i - 1] if i > 0 else None
            train_one(binary, sd, lambda: config_text(binary, arm, world, seed, n, episodes, st["space"], prev))
    sampled = os.path.join(d, "eval_sampled.json")
    if not os.path.exists(sampled):
        reppo(binary, "eval", "--run", d, "--episodes", str(episodes), "--seed", str(1000 + seed), "--stochastic", "--out", sampled)
    mean = load_json(os.path.join(d, "eval.json"))
    samp = load_json(sampled)
    rec = {
        "arm": arm,
        "world": world,
        "seed": seed,
        "design_version": DESIGN["version"],
        "commit": commit,
        "eval_seed": 1000 + seed,
        "mean": rates(mean),
        "sampled": rates(samp),
        "seconds_this_invocation": time.time() - t0,
        "config": read_text(os.path.join(d, "config.toml")),
    }
    if stages is not None:
        rec["stages"] = [
            {"steps": st["steps"], "space": st["space"], "mean": rates(load_json(os.path.join(sd, "eval.json"))),
             "config": read_text(os.path.join(sd, "config.toml"))}
            for st, sd in zip(stages, dirs)
        ]
    write_json(result, rec)
    return f"{name}: success {mean['success_rate']:.2f} (mean) / {samp['success_rate']:.2f} (sampled)"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.strong.space", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="train and evaluate every run not yet done")
    r.add_argument("--bin", required=True, help="a copy of the reppo binary")
    r.add_argument("--work", required=True, help="folder for the run folders (outside the repository)")
    r.add_argument("--out", default=repo_path("docs", "results", "strong-space"))
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--commit", help="the commit the binary was built from")
    r.add_argument("--only", help="comma-separated run names (arm-world-sSEED), e.g. for a tiny test")
    r.add_argument("--steps", type=int, help=argparse.SUPPRESS)
    r.add_argument("--episodes", type=int, default=100, help=argparse.SUPPRESS)
    sub.add_parser("design", help="print the design")
    a = p.parse_args(argv)
    if a.cmd == "design":
        print(json.dumps(DESIGN, indent=2))
        print("\n".join(f"{x}-{w}-s{s}" for x, w, s in runs()))
        return 0
    todo = selected(runs(), a.only, lambda arm, world, seed: f"{arm}-{world}-s{seed}")
    print(f"{len(todo)} runs, {a.jobs} at a time", flush=True)
    run_parallel([lambda t=t: one(a.bin, a.work, a.out, *t, a.commit, a.steps, a.episodes) for t in todo], a.jobs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
