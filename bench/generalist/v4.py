"""The generalist, version 4: version 3's final pilot with an entropy bonus (issue 42).

The stability diagnosis (bench/generalist/stability.py, STABILITY.md; one seed on the dense
twelve-world mixture) found every long memoryless run's policy collapsing without an
entropy bonus (entropy to -6.4, 48-56% of each epoch's samples clipped, gradient norm 30-50
against a threshold of 1) and training success decaying with it; `ent_coef = 0.003` kept
the entropy near 0 to -1.3 and the clip fraction at 0.09-0.22, training success held, and
the left-out families, b-far and the City were flown better (one seed), while
`ent_coef = 0.01` let the entropy grow to 9.7 and flew worse everywhere. Version 4 is
version 3's final arm (DRPAR-PPO, `strong-novelty-ppo`, memoryless, fixed weights, the nine
worlds, 13.5M steps) with `ent_coef = 0.003` and nothing else changed: its seeds, places,
episodes, actions and its shipping rule are version 3's, against version 3's runs. The
value 0.003 was chosen after looking at the diagnosis's held-out places (so this is the
second look at them, said here); the nine-world mixture and the seeds 2-3 are new to it.
Committed before its runs.

    python -m bench.generalist.v4 design
    python -m bench.generalist.v4 run --bin BINARY --work DIR --stage main|b [--jobs 2] [--commit SHA]
    python -m bench.generalist.v4 report
"""

from __future__ import annotations

import argparse
import json
import os

from bench.common import add_commit, commit_note, load_json, repo_path, run_parallel, train_run, write_json, write_text
from bench.generalist import generalist as v1
from bench.generalist import stability, v3

OUT = repo_path("docs", "results", "generalist-v4")
V3 = repo_path("docs", "results", "generalist-v3")
FAMILIES = v3.FAMILIES
SEEDS = (1, 2, 3)

DESIGN = {
    "version": 4,
    "base": "version 3's final arm: memory `none` (DRPAR-PPO, strong-novelty-ppo), fixed weights, the nine worlds",
    "change": {"ppo.ent_coef": 0.003},
    "method": "drpar-ppo",
    "budget": v3.DESIGN["budget"],
    "stages": {
        "main": "seeds 1, 2 and 3, the full mixture",
        "b": "seed 1, the mixture without one family (each of maze, forest, clutter, blocks), the same budget",
    },
    "eval": v3.DESIGN["eval"],
    "compared_with": "version 3's per-run files (docs/results/generalist-v3/runs, v3-none-fixed-*), the same "
    "places and episodes",
    "rules": [
        "Shipping: the seed whose mean success over the four example scenes (mean action) is the median of the "
        "three replaces models/generalist (version 3's seed 2) only if that mean exceeds version 3's (IQM over its "
        "three seeds, per scene, averaged) by more than 0.05 and no scene is more than 0.05 below version 3's.",
        "Reported beside it whatever the rule says: each place's IQM against version 3's, each left-out family "
        "against version 3's stage b, and the losses over training (entropy, clip fraction).",
    ],
    "goals": v3.DESIGN["goals"],
}


def run_name(seed, left_out=None):
    return f"v4{'-no-' + left_out if left_out else ''}-s{seed}"


def _train_and_evaluate(binary, work, seed, left_out, commit, name=None, recipe_text=None, out=OUT):
    """Trains one run of version 3's mixture under `recipe_text` (version 4's by default)
    and flies version 3's places; per-run files under `out`/runs/`name`."""
    name = name or run_name(seed, left_out)
    folder = os.path.join(work, name)
    mix = os.path.join(work, f"mix{'-no-' + left_out if left_out else ''}.toml")
    write_text(mix, v3.mixture_text("none", "fixed", left_out))
    recipe = os.path.join(work, f"{name}.recipe.toml")
    write_text(recipe, recipe_text or stability.recipe_text(DESIGN["change"]["ppo.ent_coef"]))
    train_run(binary, folder, ["--recipe", recipe, "--worlds", mix, "--method", DESIGN["method"], "--seed", str(seed),
                               "--eval-seed", str(1000 + seed), "--eval-episodes", str(DESIGN["eval"]["episodes"]),
                               "--steps", str(DESIGN["budget"]), "--threads", "1"])
    write_json(os.path.join(out, "runs", name, "losses.json"), stability.loss_summary(folder))
    v3.fly_places(binary, folder, seed, v3.places(work, "none", left_out), DESIGN["eval"]["actions"],
                  os.path.join(out, "runs", name), {"run": name, "seed": seed, "left_out": left_out, "commit": commit})
    return f"{name}: done"


def run(a):
    work = os.path.abspath(a.work)
    os.makedirs(work, exist_ok=True)
    if a.commit:
        add_commit(OUT, a.commit)
    todo = [(s, None) for s in SEEDS] if a.stage == "main" else [(1, f) for f in FAMILIES]
    run_parallel([lambda s=s, f=f: _train_and_evaluate(a.bin, work, s, f, a.commit) for s, f in todo], a.jobs)


def _rec(path):
    return load_json(path) if os.path.exists(path) else None


def v4_rec(seed, place, actions="mean", left_out=None):
    return _rec(os.path.join(OUT, "runs", run_name(seed, left_out), f"{place}-{actions}.json"))


def v3_rec(seed, place, actions="mean", left_out=None):
    return _rec(os.path.join(V3, "runs", v3.run_name("none", "fixed", seed, left_out), f"{place}-{actions}.json"))


def report(out=OUT):
    scenes = [f"scene-{s}" for s in v1.DESIGN["held_out_scenes"]]
    places = scenes + [f"family-{f}" for f in FAMILIES] + [f"rung-{r}" for r in v1.DESIGN["rungs"]] + ["mixture-fresh"]
    lines = ["# The generalist, version 4: version 3 with an entropy bonus", "",
             "Made by `python -m bench.generalist.v4 report` from the per-run files in this folder and version 3's;",
             "the design (`python -m bench.generalist.v4 design`, bench/generalist/v4.py) was committed before its",
             "runs. Version 3's final pilot (DRPAR-PPO, `strong-novelty-ppo`, memoryless, fixed weights, nine worlds,",
             "13.5M steps) with `ent_coef = 0.003`, everything else equal. 100 held-out episodes per place (seed",
             "1000 + the training seed, version 3's episodes); three seeds: IQM with its stratified-bootstrap",
             "interval.", "", "## Seeds 1-3 on the full mixture", "",
             "| place | version 4, mean | version 4, sampled | version 3, mean | version 3, sampled |", "|---|---|---|---|---|"]
    v3_finals, v4_means = {}, {}
    for place in places:
        c4, _ = v3._cell([v4_rec(s, place) for s in SEEDS])
        c4s, _ = v3._cell([v4_rec(s, place, "sampled") for s in SEEDS])
        c3, p3 = v3._cell([v3_rec(s, place) for s in SEEDS])
        c3s, _ = v3._cell([v3_rec(s, place, "sampled") for s in SEEDS])
        v3_finals[place] = p3
        lines.append(f"| {place} | {c4} | {c4s} | {c3} | {c3s} |")
    lines += ["", "## Each family left out (seed 1, mean action)", "",
              "| family | version 4 | version 3 |", "|---|---|---|"]
    for f in FAMILIES:
        r4, r3 = v4_rec(1, f"family-{f}", left_out=f), v3_rec(1, f"family-{f}", left_out=f)
        g = lambda r: "-" if r is None else f"{r['success_rate']:.2f}"  # noqa: E731
        lines.append(f"| {f} | {g(r4)} | {g(r3)} |")
    lines += ["", "## Losses over training (version 4; mean of the last eighth of the updates)", "",
              "| run | entropy | clip fraction | approx KL | grad norm | training success |", "|---|---:|---:|---:|---:|---:|"]
    for s in SEEDS:
        p = os.path.join(out, "runs", run_name(s), "losses.json")
        if os.path.exists(p):
            m = sorted(load_json(p).items(), key=lambda kv: int(kv[0]))[-1][1]
            lines.append(f"| seed {s} | {m['losses/entropy']:.2f} | {m['losses/clipfrac']:.3f} | "
                         f"{m['losses/approx_kl']:.4f} | {m['losses/grad_norm']:.1f} | {m['charts/success_rate']:.2f} |")
    for s in SEEDS:
        recs = [v4_rec(s, p) for p in scenes]
        if all(recs):
            v4_means[s] = sum(r["success_rate"] for r in recs) / len(recs)
    lines += ["", "## Shipping (the design's rule)", ""]
    if len(v4_means) == len(SEEDS) and all(v3_finals[p] is not None for p in scenes):
        median = sorted(v4_means, key=lambda s: (v4_means[s], s))[1]
        v3_mean = sum(v3_finals[p] for p in scenes) / len(scenes)
        worst = min(v4_rec(median, p)["success_rate"] - v3_finals[p] for p in scenes)
        ship = v4_means[median] > v3_mean + 0.05 and worst >= -0.05
        lines.append(f"The median seed by its scene mean is seed {median} ({v4_means[median]:.2f}; seeds "
                     + ", ".join(f"{s}: {m:.2f}" for s, m in v4_means.items())
                     + f"); version 3's scene mean is {v3_mean:.2f}; its worst scene against version 3's is "
                     f"{worst:+.2f}. " + ("**By the rule it ships.**" if ship else "**It does not ship.**"))
        write_json(os.path.join(out, "decision.json"), {"seed": median, "mean": v4_means[median], "v3_mean": v3_mean,
                                                        "worst": worst, "ship": ship}, newline=True)
    else:
        lines.append("Not decided yet (seeds missing).")
    note = commit_note(out)
    if note:
        lines += ["", f"Trained and flown by the binary of commit {note.replace(chr(10), ', ')}."]
    write_text(os.path.join(out, "GENERALIST-4.md"), "\n".join(lines) + "\n")
    print(os.path.join(out, "GENERALIST-4.md"))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.generalist.v4", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    sub.add_parser("design")
    r = sub.add_parser("run")
    r.add_argument("--bin", required=True)
    r.add_argument("--work", required=True)
    r.add_argument("--stage", choices=sorted(DESIGN["stages"]), required=True)
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--commit")
    sub.add_parser("report")
    a = p.parse_args(argv)
    if a.cmd == "design":
        print(json.dumps(DESIGN, indent=1))
    elif a.cmd == "run":
        run(a)
    else:
        report()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
