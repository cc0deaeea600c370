"""Free altitude under the recipe (issue 21, step 5): RE-PPO and PPO with the searched
recipes in ``b3d`` and ``city3d``, and in ``b3d`` the two changes the diagnosis
(docs/results/diagnosis/b3d.md) calls for that this learner has: a denser early signal
(the potential-based progressive term, ASNP, with its discount equal to the learner's)
and more exploration (the episodic novelty bonus). The design below is fixed before any
of its runs.

    python bench/strong/space.py run --bin BINARY --work DIR --out docs/results/strong-space [--jobs 2] [--commit SHA]
    python bench/strong/space.py design

``run`` trains every run not yet finished (resuming interrupted ones with ``reppo train
--resume``), flies each final model on its held-out episodes with the mean and with
sampled actions, and writes one JSON per run into ``--out`` (its scores, budget, compute
time, config and commit). Run folders live under ``--work`` (outside the repository);
the JSON files are what is committed. Stop it at any time; rerunning continues.
Not tried, and why: a curriculum from the plane and the planar policy as initialisation
need a climb-frozen mode and a transfer of weights between observation widths that the
learner does not have.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import os
import subprocess
import sys
import time

DESIGN = {
    "version": 1,
    "seeds": [1, 2, 3],
    "budget": "the recipe's (1.5M env steps)",
    "eval": {"episodes": 100, "seed": "1000 + the training seed", "actions": ["mean", "sampled"]},
    # arm -> (recipe, reward set, worlds)
    "arms": {
        "re-ppo": {"recipe": "strong", "rewards": "ASN", "worlds": ["b3d", "city3d"]},
        "ppo": {"recipe": "strong-ppo", "rewards": "ASN", "worlds": ["b3d", "city3d"]},
        "re-ppo-asnp": {"recipe": "strong", "rewards": "ASNP", "worlds": ["b3d"]},
        "re-ppo-novelty": {"recipe": "recipes/aids/strong-novelty.toml", "rewards": "ASN", "worlds": ["b3d"]},
    },
}
REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def runs():
    """Every run of the design, recurrent ones first (they take the longest)."""
    out = []
    for arm, a in DESIGN["arms"].items():
        for world in a["worlds"]:
            for seed in DESIGN["seeds"]:
                out.append((arm, world, seed))
    out.sort(key=lambda r: (not r[0].startswith("re-ppo"), r))
    return out


def _reppo(binary, *args, capture=True):
    r = subprocess.run([binary, *args], capture_output=capture, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"reppo {' '.join(args)} failed:\n{r.stderr}")
    return r.stdout


def config_text(binary: str, arm: str, world: str, seed: int, steps: int | None = None, episodes: int = 100) -> str:
    """The run's whole config: the recipe over the world, the seed, the held-out
    evaluation seed; for ASNP the shaping's discount set to the learner's."""
    a = DESIGN["arms"][arm]
    recipe = a["recipe"]
    if recipe.endswith(".toml"):
        recipe = os.path.join(REPO, recipe)
    # The config is printed with ASN (it validates; ASNP needs the discount fixed first),
    # then the reward set and the shaping's discount are set.
    text = _reppo(
        binary, "train", "--recipe", recipe, "--scenario", world, "--rewards", "ASN",
        "--seed", str(seed), "--eval-seed", str(1000 + seed), "--eval-episodes", str(episodes),
        "--print-config", *(["--steps", str(steps)] if steps else []),
    )
    if a["rewards"] != "ASN":
        import tomllib

        gamma = tomllib.loads(text)["ppo"]["gamma"]
        out = []
        for ln in text.splitlines():
            if ln.startswith("progress_gamma = "):
                ln = f"progress_gamma = {gamma}"
            elif ln == 'set = "ASN"':
                ln = f'set = "{a["rewards"]}"'
            out.append(ln)
        text = "\n".join(out) + "\n"
    return text


def rates(e: dict) -> dict:
    return {k: e[k] for k in ("episodes", "success_rate", "collision_rate", "timeout_rate", "mean_length")}


def one(binary: str, work: str, out: str, arm: str, world: str, seed: int, commit: str | None, steps=None, episodes=100) -> str:
    name = f"{arm}-{world}-s{seed}"
    result = os.path.join(out, f"{name}.json")
    if os.path.exists(result):
        return f"{name}: done before"
    d = os.path.join(work, name)
    t0 = time.time()
    if not os.path.exists(os.path.join(d, "eval.json")):
        if os.path.exists(os.path.join(d, "config.toml")):
            _reppo(binary, "train", "--resume", d, "--quiet")
        else:
            os.makedirs(work, exist_ok=True)
            cfg = os.path.join(work, f"{name}.toml")
            with open(cfg, "w") as f:
                f.write(config_text(binary, arm, world, seed, steps, episodes))
            _reppo(binary, "train", "--config", cfg, "--out", d, "--quiet")
    sampled = os.path.join(d, "eval_sampled.json")
    if not os.path.exists(sampled):
        _reppo(binary, "eval", "--run", d, "--episodes", str(episodes), "--seed", str(1000 + seed), "--stochastic", "--out", sampled)
    mean = json.load(open(os.path.join(d, "eval.json")))
    samp = json.load(open(sampled))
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
        "config": open(os.path.join(d, "config.toml")).read(),
    }
    os.makedirs(out, exist_ok=True)
    tmp = result + ".tmp"
    with open(tmp, "w") as f:
        json.dump(rec, f, indent=1, sort_keys=True)
    os.replace(tmp, result)
    return f"{name}: success {mean['success_rate']:.2f} (mean) / {samp['success_rate']:.2f} (sampled)"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="bench/strong/space.py", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="train and evaluate every run not yet done")
    r.add_argument("--bin", required=True, help="a copy of the reppo binary")
    r.add_argument("--work", required=True, help="folder for the run folders (outside the repository)")
    r.add_argument("--out", default=os.path.join(REPO, "docs", "results", "strong-space"))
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
    todo = runs()
    if a.only:
        want = set(a.only.split(","))
        todo = [t for t in todo if f"{t[0]}-{t[1]}-s{t[2]}" in want]
    print(f"{len(todo)} runs, {a.jobs} at a time", flush=True)
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        futs = [ex.submit(one, a.bin, a.work, a.out, *t, a.commit, a.steps, a.episodes) for t in todo]
        for f in cf.as_completed(futs):
            print(f.result(), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
