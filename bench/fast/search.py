"""Recipes that are fast by design (issue 43, item 3): a search whose objective is the
success a recurrent recipe reaches within a fixed *compute budget* on the first search's
tuning world and seed (docs/results/SEARCH.md: `b-far`, seed 101), over the axes that
decide throughput and learning together. The design below is committed before any of its
trials run; the calibration (the cost model's coefficients) is measured once, on a quiet
machine, and committed before the trials too.

The budget's unit. Wall-clock on a host whose speed swings by 30% is not reproducible, so
a trial's budget is counted in *compute-seconds* (cs): the seconds a quiet development
machine (2 vCPUs, 2 threads) is predicted to take for the run, from counts that are a pure
function of its config (``reppo train --print-compute``: env steps, the products' FLOPs
of inference and learning, optimiser steps, parameters) and the sequential structure of
the work (inference calls, the GRU's steps per minibatch), with coefficients fitted once
by non-negative least squares to ``reppo bench train`` timings of the incumbent and the
first draws of the space. A trial trains the largest whole number of updates whose
predicted cost fits the budget; its measured wall-clock is recorded beside it (trials run
two at a time at one thread each, so those seconds are context, not the budget).

    python -m bench.fast.search design
    python -m bench.fast.search calibrate --bin BINARY [--out docs/results/fast]   # once, quiet
    python -m bench.fast.search run --bin BINARY --work DIR [--jobs 2] [--stage search|confirm|test|all]
    python -m bench.fast.search report [--out docs/results/fast]

Every stage is resumable (a finished run's result file is kept; a started run resumes).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import tempfile
import tomllib

from bench.common import add_commit, load_json, repo_path, reppo, run_parallel, train_run, write_json, write_text

DESIGN = {
    "version": 1,
    "method": "re-ppo",
    # What the search starts from and must beat: the kept recurrent recipe.
    "incumbent": {"recipe": "strong-novelty", "file": "recipes/aids/strong-novelty.toml"},
    # The first search's tuning world and seed (SEARCH.md).
    "world": {"name": "b-far", "scenario": "b", "sim": {"spawn": {"min_distance": 25.0}}},
    "tuning_seed": 101,
    "validation": {"eval_seed": "7000 + the training seed", "episodes": 100, "action": "mean"},
    # A trial's budget in compute-seconds: about 100k env steps of the incumbent, where it
    # is between 0.8 and 0.9 in docs/results/time/TIME.md (so faster learning shows).
    "budget_cs": 15.0,
    "cost_model": {
        "features": [
            "env_steps",
            "inference_flops",
            "learn_flops",
            "optimizer_steps * params (the gradient sum, clipping norm, Adam)",
            "optimizer_steps * seq_len (a minibatch's sequential GRU steps)",
            "updates * num_steps (the rollout's sequential inference calls)",
            "optimizer_steps (a minibatch's fixed cost: gathering, the pool's hand-offs)",
            "updates (an update's fixed cost)",
        ],
        "fit": "non-negative least squares of the relative error (each timing's row divided by its "
        "seconds, so cheap configs, which the budget favours, are fitted as well as dear ones), no intercept",
        "calibration": "the incumbent and the first 23 trials' draws, each `reppo bench train --recipe FILE "
        "--scenario b --method re-ppo --threads 2 --json` over 10 updates, the fastest of 3 repeats, "
        "on a quiet machine, once (calibration.json)",
        # Amended before any trial ran: the first calibration (15 draws, 3 updates, the first
        # six features, absolute least squares) fitted its own timings with leave-one-out
        # errors up to 106% (runs of 0.05-1 s, cheap configs overpriced and some with
        # four sequences per minibatch underpriced by 35%), too loose to be a budget.
        "amended": "protocol of the calibration changed before any trial ran (see the comment)",
        "calibration_draws": 23,
        "calibration_updates": 10,
        "calibration_repeats": 3,
        "threads": 2,
    },
    # The axes that decide throughput and learning together; everything else stays the
    # incumbent's (gamma, GAE, clipping, the novelty bonus, widths of the MLPs, ...).
    "space": {
        "rollout": [[16, 64], [32, 32], [32, 64], [64, 32], [64, 64]],
        "seqs_per_minibatch": [4, 8, 16, 32],
        "update_epochs": [2, 4, 6, 10],
        "seq_len": [8, 16, 32],
        "gru": [32, 64, 128],
        "learning_rate": [2.7561439957458184e-4, 5.5e-4, 1.1e-3],
    },
    "trials": 40,
    "search_seed": 43,
    "trial_threads": 1,
    # Stage 2 (confirm): the best trials, and the incumbent, on two more tuning seeds.
    "confirm": {"top": 5, "seeds": [102, 103]},
    "selection": "stage 1 ranks the trials by validation success (ties: lower predicted cost per "
    "env step, then lower trial index); the top 5 and the incumbent (trial 0) are trained again on "
    "seeds 102 and 103 at the same budget; the selection is the highest mean validation success "
    "over seeds 101-103 (ties: the incumbent, then lower cost per env step, then lower index)",
    # Held out: seeds the search never saw, the held-out episodes of PARITY.md and TIME.md.
    "test": {
        "rungs": {
            "b-far": {"spawn": {"min_distance": 25.0}},
            "b-sensor-5": {"sensor": {"length": 5.0}},
            "b-dense": {"pillars": {"min_count": 16, "max_count": 24}},
        },
        "seeds": [1, 2, 3],
        "eval_seed": "1000 + the training seed",
        "episodes": 100,
        # equal compute: both recipes at these budgets (cs)
        "budgets_cs": [15.0, 60.0],
        # equal steps: the selection at the incumbent's full budget; the incumbent's own
        # runs are docs/results/novelty-study's (strong-novelty RE-PPO, 1.5M steps, the
        # same rungs, seeds and episodes; training is bit-identical across binaries)
        "equal_steps": 1_500_000,
        "incumbent_runs": "docs/results/novelty-study/runs/<rung>/re-ppo-b-ASN-s<seed>",
    },
    "keep_rule": "the selection is kept as a recipe only if (a) at equal steps its mean success over the "
    "three seeds is at least the incumbent's minus 0.03 on every test rung, and (b) at the 15 cs budget "
    "its mean over the nine test runs is at least the incumbent's",
}

OUT = repo_path("docs", "results", "fast")


# --- the space ------------------------------------------------------------------------


def incumbent_sample() -> dict:
    """The incumbent's values on the searched axes (trial 0)."""
    r = tomllib.loads(open(repo_path(DESIGN["incumbent"]["file"])).read())
    p = r["ppo"]
    return {"rollout": [p["num_envs"], p["num_steps"]], "seqs_per_minibatch": p["seqs_per_minibatch"],
            "update_epochs": p["update_epochs"], "seq_len": p["seq_len"], "gru": r["net"]["body"]["gru"],
            "learning_rate": p["learning_rate"]}


def draws() -> list[dict]:
    """Trial 0 is the incumbent; trials 1..N are seeded draws from the space (each axis
    drawn uniformly, in the space's key order; a draw equal to an earlier one is kept:
    the order of draws is the design's, not a function of what was seen)."""
    rng = random.Random(DESIGN["search_seed"])
    out = [incumbent_sample()]
    for _ in range(DESIGN["trials"]):
        out.append({k: rng.choice(v) for k, v in DESIGN["space"].items()})
    return out


def recipe_toml(sample: dict) -> str:
    """The incumbent's recipe file with `sample`'s values on the searched axes."""
    text = open(repo_path(DESIGN["incumbent"]["file"])).read()
    r = tomllib.loads(text)
    p = r["ppo"]
    p["num_envs"], p["num_steps"] = (int(x) for x in sample["rollout"])
    p["seqs_per_minibatch"] = int(sample["seqs_per_minibatch"])
    p["update_epochs"] = int(sample["update_epochs"])
    p["seq_len"] = int(sample["seq_len"])
    p["learning_rate"] = float(sample["learning_rate"])
    p["grad_shards"] = min(p.get("grad_shards", 1), p["seqs_per_minibatch"])
    r["net"]["body"]["gru"] = int(sample["gru"])
    return _toml(r)


def _toml(d: dict, prefix: str = "") -> str:
    """A small TOML writer for the recipe's shapes (scalars, lists, nested tables)."""
    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return repr(v)

    lines = [f"{k} = {val(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            name = f"{prefix}{k}"
            lines.append(f"\n[{name}]")
            lines.append(_toml(v, name + ".").rstrip("\n"))
    return "\n".join(x for x in lines if x != "") + "\n"


def world_toml(sim: dict) -> str:
    """A config file holding only the world's sections over Scenario B."""
    return _toml({"sim": sim})


# --- the cost model -------------------------------------------------------------------


def count(binary: str, recipe: str, steps: int) -> dict:
    """`reppo train --print-compute` of the recipe file over `steps` steps in Scenario B."""
    out = reppo(binary, "train", "--recipe", recipe, "--scenario", "b", "--steps", str(steps), "--print-compute")
    return json.loads(out)


def features(c: dict, sample: dict) -> list[float]:
    """The cost model's features (DESIGN["cost_model"]["features"]) of a count."""
    return [float(c["env_steps"]), float(c["inference_flops"]), float(c["learn_flops"]),
            float(c["optimizer_steps"] * c["params"]), float(c["optimizer_steps"] * sample["seq_len"]),
            float(c["updates"] * sample["rollout"][1]), float(c["optimizer_steps"]), float(c["updates"])]


def predict(coef: list[float], feats: list[float]) -> float:
    return sum(a * x for a, x in zip(coef, feats))


def steps_per_update(sample: dict) -> int:
    return int(sample["rollout"][0]) * int(sample["rollout"][1])


def budget_steps(binary: str, recipe: str, sample: dict, coef: list[float], budget: float) -> tuple[int, float]:
    """The largest whole number of updates whose predicted cost fits `budget` (at least
    one), as env steps, and their predicted cost."""
    spu = steps_per_update(sample)
    per = predict(coef, features(count(binary, recipe, spu), sample))
    updates = max(1, int(budget // per))
    return updates * spu, updates * per


def calibrate(args) -> None:
    import numpy as np
    from scipy.optimize import nnls

    path = os.path.join(args.out, "calibration.json")
    if os.path.exists(path) and not args.force:
        raise SystemExit(f"{path} exists: the calibration is measured once (--force to measure again)")
    cm = DESIGN["cost_model"]
    work = tempfile.mkdtemp(prefix="reppo-fast-cal-")
    rows = []
    for i, sample in enumerate(draws()[: cm["calibration_draws"] + 1]):
        recipe = os.path.join(work, f"t{i:02d}.toml")
        write_text(recipe, recipe_toml(sample))
        steps = cm["calibration_updates"] * steps_per_update(sample)
        c = count(args.bin, recipe, steps)
        secs = []
        for _ in range(cm["calibration_repeats"]):
            out = reppo(args.bin, "bench", "train", "--recipe", recipe, "--scenario", "b", "--method", "re-ppo",
                        "--steps", str(steps), "--threads", str(cm["threads"]), "--json")
            secs.append(json.loads(out.strip().splitlines()[-1])["seconds"])
        rows.append({"trial": i, "sample": sample, "count": c, "seconds": min(secs), "repeats": secs})
        print(f"calibration {i}: {min(secs):.2f} s ({c['env_steps']} steps)", flush=True)
    X = np.array([features(r["count"], r["sample"]) for r in rows])
    y = np.array([r["seconds"] for r in rows])
    scale = X.max(axis=0)
    scale[scale == 0] = 1.0

    def fit(keep):
        # relative error: each row over its own seconds (target 1)
        A = (X[keep] / scale) / y[keep, None]
        w, _ = nnls(A, np.ones(len(keep)))
        return w / scale

    coef = fit(list(range(len(rows)))).tolist()
    loo = []
    for k in range(len(rows)):
        wk = fit([j for j in range(len(rows)) if j != k])
        loo.append(float(X[k] @ wk / y[k] - 1.0))
    for r, x in zip(rows, X):
        r["predicted"] = predict(coef, x.tolist())
    write_json(path, {"design_version": DESIGN["version"], "coefficients": coef, "features": cm["features"],
                      "rows": rows, "leave_one_out_relative_error": loo, "machine": args.machine,
                      "commit": args.commit or "unknown"}, newline=True)
    worst = max(abs(e) for e in loo)
    print(f"fitted {len(rows)} timings; leave-one-out relative error at most {worst:.1%}; {path}")


def coefficients(out: str) -> list[float]:
    path = os.path.join(out, "calibration.json")
    if not os.path.exists(path):
        raise SystemExit(f"no {path}: run `python -m bench.fast.search calibrate` first (once, on a quiet machine)")
    return load_json(path)["coefficients"]


# --- runs -------------------------------------------------------------------------------


def _run(binary: str, work: str, name: str, sample: dict, sim: dict, seed: int, eval_seed: int,
         steps: int, threads: int) -> dict:
    """Trains one run folder and returns its final evaluation and timing."""
    folder = os.path.join(work, name)
    recipe = os.path.join(work, f"{name}.recipe.toml")
    world = os.path.join(work, f"{name}.world.toml")

    def args():
        write_text(recipe, recipe_toml(sample))
        write_text(world, world_toml(sim))
        return ["--config", world, "--recipe", recipe, "--method", DESIGN["method"], "--scenario", "b",
                "--seed", str(seed), "--steps", str(steps), "--threads", str(threads),
                "--eval-seed", str(eval_seed), "--eval-episodes", "100"]

    train_run(binary, folder, args)
    ev = load_json(os.path.join(folder, "eval.json"))
    return {"success": ev["success_rate"], "spl": ev["spl"], "collision": ev["collision_rate"],
            "timeout": ev["timeout_rate"], "steps": steps, "seconds": learner_seconds(folder),
            "threads": threads}


def learner_seconds(folder: str) -> float:
    """The learner's own wall-clock (evaluation excluded): each update's steps over its
    `charts/SPS` in metrics.csv, summed."""
    import csv

    t, prev = 0.0, 0
    with open(os.path.join(folder, "metrics.csv")) as f:
        for row in csv.DictReader(f):
            step, sps = int(row["global_step"]), float(row["charts/SPS"])
            t += (step - prev) / max(sps, 1e-9)
            prev = step
    return t


def _job(args, coef, key: str, sample: dict, sim: dict, seed: int, eval_seed: int, budget=None, steps=None):
    dst = os.path.join(args.out, "runs", f"{key}.json")
    if os.path.exists(dst):
        return f"{key}: done"
    recipe = os.path.join(args.work, f"{key}.count.toml")
    write_text(recipe, recipe_toml(sample))
    if budget is not None:
        steps, cost = budget_steps(args.bin, recipe, sample, coef, budget)
    else:
        cost = predict(coef, features(count(args.bin, recipe, steps), sample))
    r = _run(args.bin, args.work, key, sample, sim, seed, eval_seed, steps, DESIGN["trial_threads"])
    r.update({"key": key, "sample": sample, "seed": seed, "eval_seed": eval_seed, "predicted_cs": cost,
              "budget_cs": budget, "commit": args.commit or "unknown"})
    write_json(dst, r, newline=True)
    return f"{key}: success {r['success']:.2f} in {steps} steps ({cost:.1f} cs predicted, {r['seconds']:.1f} s)"


def cost_per_step(args, coef, sample) -> float:
    spu = steps_per_update(sample)
    recipe = os.path.join(args.work, "cost-per-step.toml")
    write_text(recipe, recipe_toml(sample))
    return predict(coef, features(count(args.bin, recipe, spu), sample)) / spu


def stage1_ranking(out: str, per_step: dict) -> list[int]:
    rows = [(load_json(os.path.join(out, "runs", f"t{i:02d}-s{DESIGN['tuning_seed']}.json")), i)
            for i in range(len(draws()))]
    return [i for r, i in sorted(rows, key=lambda ri: (-ri[0]["success"], per_step[ri[1]], ri[1]))]


def confirmed(out: str) -> list[int]:
    """Stage 2's trials: the incumbent and the top of stage 1."""
    ranked = load_json(os.path.join(out, "ranking.json"))["stage1"]
    top = [i for i in ranked if i != 0][: DESIGN["confirm"]["top"]]
    return [0] + top


def selection(out: str, per_step: dict) -> int:
    seeds = [DESIGN["tuning_seed"], *DESIGN["confirm"]["seeds"]]
    best = None
    for i in confirmed(out):
        m = sum(load_json(os.path.join(out, "runs", f"t{i:02d}-s{s}.json"))["success"] for s in seeds) / len(seeds)
        key = (-m, i != 0, per_step[i], i)
        if best is None or key < best[0]:
            best = (key, i)
    return best[1]


def write_selection(out: str) -> str:
    """The selection as a recipe file (`selection.toml`), with a header naming the search."""
    sel = load_json(os.path.join(out, "ranking.json"))["selection"]
    head = (f"# The fast-recipe search's selection (bench/fast/search.py, design version {DESIGN['version']}): "
            f"trial {sel} of {len(draws())}, chosen by\n# validation success at {DESIGN['budget_cs']:g} "
            "compute-seconds in b-far (seeds 101-103); FAST.md has the search and its test.\n")
    path = os.path.join(out, "selection.toml")
    write_text(path, head + recipe_toml(draws()[sel]))
    return path


def run(args) -> None:
    coef = coefficients(args.out)
    os.makedirs(args.work, exist_ok=True)
    if args.commit:
        add_commit(args.out, args.commit)
    ds = draws()
    budget = DESIGN["budget_cs"]
    world = DESIGN["world"]["sim"]
    per_step = {i: cost_per_step(args, coef, s) for i, s in enumerate(ds)}
    if args.stage in ("search", "all"):
        seed = DESIGN["tuning_seed"]
        run_parallel([lambda i=i, s=s: _job(args, coef, f"t{i:02d}-s{seed}", s, world, seed, 7000 + seed, budget=budget)
                      for i, s in enumerate(ds)], args.jobs)
        write_json(os.path.join(args.out, "ranking.json"), {"stage1": stage1_ranking(args.out, per_step)}, newline=True)
    if args.stage in ("confirm", "all"):
        calls = [lambda i=i, s=s: _job(args, coef, f"t{i:02d}-s{s}", ds[i], world, s, 7000 + s, budget=budget)
                 for i in confirmed(args.out) for s in DESIGN["confirm"]["seeds"]]
        run_parallel(calls, args.jobs)
        rank = load_json(os.path.join(args.out, "ranking.json"))
        rank["selection"] = selection(args.out, per_step)
        write_json(os.path.join(args.out, "ranking.json"), rank, newline=True)
        write_selection(args.out)
    if args.stage in ("test", "all"):
        sel = load_json(os.path.join(args.out, "ranking.json"))["selection"]
        t = DESIGN["test"]
        calls = []
        for rung, sim in t["rungs"].items():
            for seed in t["seeds"]:
                for b in t["budgets_cs"]:
                    for who, i in (("incumbent", 0), ("selection", sel)):
                        if who == "selection" and sel == 0:
                            continue
                        calls.append(lambda who=who, i=i, rung=rung, sim=sim, seed=seed, b=b: _job(
                            args, coef, f"test-{who}-{rung}-b{int(b)}-s{seed}", ds[i], sim, seed, 1000 + seed, budget=b))
                if sel != 0:
                    calls.append(lambda rung=rung, sim=sim, seed=seed: _job(
                        args, coef, f"test-selection-{rung}-steps-s{seed}", ds[sel], sim, seed, 1000 + seed,
                        steps=t["equal_steps"]))
        run_parallel(calls, args.jobs)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("design")
    c = sub.add_parser("calibrate")
    c.add_argument("--bin", required=True)
    c.add_argument("--out", default=OUT)
    c.add_argument("--machine", default="development machine: AMD EPYC VM (Zen 3), 2 vCPUs, quiet")
    c.add_argument("--commit")
    c.add_argument("--force", action="store_true")
    r = sub.add_parser("run")
    r.add_argument("--bin", required=True)
    r.add_argument("--work", default=os.path.join(tempfile.gettempdir(), "reppo-fast"))
    r.add_argument("--out", default=OUT)
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--stage", choices=["search", "confirm", "test", "all"], default="all")
    r.add_argument("--commit")
    p = sub.add_parser("report")
    p.add_argument("--out", default=OUT)
    args = ap.parse_args(argv)
    if args.cmd == "design":
        print(json.dumps(DESIGN, indent=1))
    elif args.cmd == "calibrate":
        calibrate(args)
    elif args.cmd == "run":
        run(args)
    else:
        from bench.fast.report import report

        report(args.out)


if __name__ == "__main__":
    main()
