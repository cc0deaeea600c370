"""The guided generalist (issue 42): a learned pilot over the classical explorer's plan.

Version 3 showed that a memoryless learned pilot on the nine-world mixture still fails the
example maze and forest (0.42 and 0.21) where the frontier explorer flies 1.00, and that a
map window in the observation did not help (round three). What the field found works in
unseen spaces is modular: a map, a planner over it, a learned policy that follows the
plan (Gervet et al. 2023; Active Neural SLAM, Chaplot et al. 2020). The guide observation
(`[guide]`, reppo_sim::explore) puts the frontier explorer's next waypoint (from the
UAV's own map: bearing, distance, and whether it is the target) into every observation;
this experiment trains the memoryless recipe with it on the same mixture and flies it on
the same held-out places as version 3. The design and its rules are committed before any
of its runs.

    python -m bench.generalist.guided design
    python -m bench.generalist.guided run --bin BINARY --work DIR --stage main|b [--arm guided|follow|residual|bounded] [--jobs 2] [--commit SHA]
    python -m bench.generalist.guided report

Stage main trains seeds 1-3 on the full mixture; stage b (the left-out families, seed 1)
refuses to start before stage main's seed 1 is evaluated. Every run is resumable, every
evaluation one JSON file under docs/results/generalist-guided/runs/<run>/, so stopping
and rerunning continues. ``report`` writes GUIDED.md from these files and version 3's.
"""

from __future__ import annotations

import argparse
import json
import os
import time

from bench.common import add_commit, load_json, repo_path, run_parallel, train_run, write_json, write_text
from bench.generalist import generalist as v1
from bench.generalist import v3

OUT = repo_path("docs", "results", "generalist-guided")
FAMILIES = v3.FAMILIES

DESIGN = {
    "name": "the guided generalist",
    # DRPAR-PPO under strong-novelty-ppo (version 3's memory `none`, its method and
    # recipe), with the guide observation at its defaults (the frontier pilot's 0.5 m
    # cells and 0.35 m margin), fixed weights (version 3's stage a).
    "method": "drpar-ppo",
    "recipe": "strong-novelty-ppo",
    "guide": {"cell": 0.5, "margin": 0.35},
    "mixture": v1.MIXTURE,
    # A third of version 3's 13.5M: the guide re-plans every env step (a Dijkstra to the
    # nearest frontier), which took training from about 46k to about 5k env steps/s at one
    # thread on the development machine (measured before this design, 300k-step runs), so
    # 13.5M steps would take about 45 minutes a run. Fewer steps handicap the guided arm:
    # a win at a third of the budget is conservative. Wall-clock is reported beside it.
    "budget": 4_500_000,
    "stages": {
        "main": "seeds 1, 2 and 3, the full mixture",
        "b": "seed 1, the mixture without one family (each of maze, forest, clutter, blocks), the same budget over its eight worlds",
    },
    "eval": v3.DESIGN["eval"],
    # Compared on the same episodes (seed 1000 + the training seed, the same places):
    # version 3's per-run files (fixed weights, seeds 1-3; the shipped models/generalist is
    # its seed 2) and its baselines' files (frontier version 2, reactive, astar-oracle;
    # the frontier pilot flies the same episodes bit for bit at this design's commit).
    "compared_with": ["docs/results/generalist-v3/runs", "docs/results/generalist-v3/baselines"],
    "rules": [
        "Shipping: the seed whose mean success over the four example scenes (mean action) is the median of the three ships as models/guided (a new model: models/generalist stays the end-to-end pilot), only if that mean exceeds version 3's (IQM over its three seeds, per scene, averaged) by more than 0.05 and no scene is more than 0.05 below version 3's.",
        "The Procgen-style gap and the goal table as version 3 computes them.",
    ],
    # Added after stage main's seeds 1 and 2 of the arm above were flown on the held-out
    # places (so the example scenes are no longer untouched for it; the left-out families
    # of stage b are): that pilot times out in the example maze and forest (0.55 and 0.26,
    # 0.13 and 0.07), parking in front of trees and circling, while the guide's follower
    # alone (turn to the bearing and fly) finds the target in 30 of 30 episodes there. It
    # learned to use the plan as a hint, not to follow it. The second arm makes the plan
    # the default: with `guide.follow` the env adds the follower's action to the policy's
    # (residual policy learning, Silver et al. 2018; Johannink et al. 2019), so the
    # untrained pilot flies the follower and training learns the corrections. The same
    # recipe, mixture, budget, seeds, places and rules; its runs are `guided-follow-*`.
    "arms": {
        "guided": "the guide in the observation (the design as first committed)",
        "follow": "the guide in the observation and guide.follow = true (the residual arm, added as above)",
        "residual": "`follow` started near the follower: ppo.init_log_std and ppo.min_log_std = -2.0 (added as below)",
        "bounded": "`residual` with the residual bounded: guide.residual_scale = 0.5 (added as below)",
    },
    # Added after the `follow` arm's three seeds were flown and reported (GUIDED.md) and
    # after the floor exploration (FLOOR.md), before any run of this arm. The `follow` arm
    # did not start from the follower: with `init_log_std = 0` each action carries a spread
    # of 1.0 in [-1, 1] (entropy 2.84 at its first update), so its first updates succeeded
    # in 13-16% of training episodes where the follower alone succeeds in 94-100% of the
    # example scenes' episodes; it then lost its spread (entropy -3.05 at the end) and its
    # mean action flew the example maze at 0.04. Residual policy learning starts at the
    # base controller and explores little around it (Silver et al. 2018 initialise the
    # residual at zero; the actor's last layer here has gain 0.01, so the mean residual
    # starts near zero): this arm starts the spread at exp(-2.0) = 0.14 and holds it there as
    # a floor (`ppo.min_log_std`, FLOOR.md's value, which kept the trust region in the
    # nine-world runs). Everything else is `follow`'s: recipe, method, mixture, budget,
    # seeds, places, rules (shipping as models/guided, against version 3), goals; runs
    # `guided-residual-*`, stage b (left-out families, seed 1) too. The example scenes are
    # not untouched for this arm (the `follow` arm's results on them motivated it); the
    # left-out families of stage b are, and the rungs and the mixture are not held out.
    "residual": {"ppo.init_log_std": -2.0, "ppo.min_log_std": -2.0},
    # Added after the `residual` arm's three seeds and stage b were flown and reported
    # (GUIDED.md), before any run of this arm. The follower alone flies the same episodes
    # better than the residual pilot everywhere at the mean action (the example forest 0.94
    # against 0.33), and the flown failure shows the residual parking after 24 m: learned
    # corrections that cancel the follower's motion. This arm bounds them
    # (`guide.residual_scale`): each number of the policy's action is clipped to [-1, 1]
    # and halved before the follower's action is added, so a residual cannot cancel the
    # follower's turn on the spot (+-1) nor its forward speed at a distant waypoint. One
    # value, fixed before its runs (half the action's range), not tuned. So that the bound
    # is the one change, the policy's spread is doubled to keep the flown spread at the
    # residual arm's 0.135: ppo.init_log_std = ppo.min_log_std = -2.0 + ln 2. Everything
    # else is `residual`'s (recipe, mixture, budget, seeds, places, stage b, rules, goals);
    # runs `guided-bounded-*`. As for `residual`, the example scenes are not untouched for
    # it; stage b's left-out families are.
    "bounded": {"ppo.init_log_std": -1.3069, "ppo.min_log_std": -1.3069, "guide.residual_scale": 0.5},
    "arm_rule": "Each arm is reported on its own; the shipping rule is applied to each, and when both would ship, the one with the higher scene mean of its median seed ships as models/guided.",
    "goals": {
        "scenes_and_left_out_families": ">= 0.90 success, mean action, on every example scene and each left-out family",
        "beats_frontier": "at least frontier's success and SPL on each example scene (IQM over seeds against frontier's mean over the same seeds' episodes)",
        "rungs": "no trained rung more than 0.05 below its best specialist of the study under strong-novelty",
    },
}


def with_guide(text, arm="guided"):
    """A mixture file's text with the design's guide (and the arm's follow) as a shared
    section."""
    g = DESIGN["guide"]
    if text.count("[state]\n") != 1:
        raise SystemExit("a mixture without one [state] section")
    follow = "follow = true\n" if arm in ("follow", "residual", "bounded") else ""
    if arm == "bounded":
        follow += f"residual_scale = {DESIGN['bounded']['guide.residual_scale']}\n"
    return text.replace("[state]\n", f"[guide]\ncell = {g['cell']}\nmargin = {g['margin']}\n{follow}\n[state]\n", 1)


def mixture_text(left_out=None, arm="guided"):
    text = with_guide(v1.mixture_text(None), arm)
    if left_out:
        blocks = text.split("[[worlds]]")
        keep = [b for b in blocks[1:] if f'scenario = "{left_out}"' not in b]
        if len(keep) != len(blocks) - 2:
            raise SystemExit(f"the mixture has no single world of family {left_out}")
        text = blocks[0] + "".join("[[worlds]]" + b for b in keep)
    return text


def run_name(seed, left_out=None, arm="guided"):
    head = "guided" if arm == "guided" else f"guided-{arm}"
    return f"{head}{'-no-' + left_out if left_out else ''}-s{seed}"


def places(work, left_out=None, arm="guided"):
    """(name, eval args) as version 3's places, the arm's guide carried into every file."""
    ev = [(f"scene-{s}", ["--scene", repo_path(p)]) for s, p in v1.DESIGN["held_out_scenes"].items()]
    ev += [(f"family-{f}", ["--scenario", f]) for f in FAMILIES]
    for rung, (scenario, sections) in v1.DESIGN["rungs"].items():
        path = os.path.join(work, f"eval-{arm}-rung-{rung}.toml")
        write_text(path, with_guide(v1.one_world_mixture(rung, scenario, sections), arm))
        ev.append((f"rung-{rung}", ["--worlds", path]))
    path = os.path.join(work, f"eval-{arm}-mixture{'-no-' + left_out if left_out else ''}.toml")
    write_text(path, mixture_text(left_out, arm))
    ev.append(("mixture-fresh", ["--worlds", path]))
    return ev


def recipe_text(arm):
    """The arm's recipe: `strong-novelty-ppo`'s file, with the residual arm's spread."""
    text = open(repo_path("recipes", "aids", "strong-ppo-novelty.toml")).read()
    if arm not in ("residual", "bounded"):
        return text
    r = DESIGN[arm]
    marker = "\ninit_log_std = 0.0\n"
    assert marker in text and "min_log_std" not in text
    return text.replace(marker, f"\ninit_log_std = {r['ppo.init_log_std']}\nmin_log_std = {r['ppo.min_log_std']}\n")


def recipe_for(work, arm):
    """The `--recipe` argument: the built-in name, or the residual arm's file in `work`."""
    if arm not in ("residual", "bounded"):
        return DESIGN["recipe"]
    path = os.path.join(work, f"recipe-{arm}.toml")
    write_text(path, recipe_text(arm))
    return path


def train_and_evaluate(binary, work, seed, left_out, commit, arm="guided"):
    name = run_name(seed, left_out, arm)
    folder = os.path.join(work, name)

    def config():
        mix = os.path.join(work, f"mix-{arm}{'-no-' + left_out if left_out else ''}.toml")
        write_text(mix, mixture_text(left_out, arm))
        return ["--recipe", recipe_for(work, arm), "--worlds", mix, "--method", DESIGN["method"], "--seed", str(seed),
                "--eval-seed", str(1000 + seed), "--eval-episodes", str(DESIGN["eval"]["episodes"]),
                "--steps", str(DESIGN["budget"]), "--threads", "1"]

    # Wall-clock of training (two runs share the machine's two cores), summed over resumes.
    timing = os.path.join(OUT, "runs", name, "timing.json")
    fresh = not os.path.exists(os.path.join(folder, "eval.json"))
    start = time.monotonic()
    train_run(binary, folder, config)
    if fresh:
        before = load_json(timing)["train_seconds"] if os.path.exists(timing) else 0.0
        write_json(timing, {"train_seconds": round(before + time.monotonic() - start, 1),
                            "note": "wall-clock of `reppo train --threads 1`, two runs at a time on 2 vCPUs"})
    if arm in ("residual", "bounded"):
        from bench.generalist import stability

        write_json(os.path.join(OUT, "runs", name, "losses.json"), stability.loss_summary(folder))
        write_json(os.path.join(OUT, "runs", name, "start.json"), stability.start_summary(folder))
    v3.fly_places(binary, folder, seed, places(work, left_out, arm), DESIGN["eval"]["actions"],
                  os.path.join(OUT, "runs", name),
                  {"run": name, "arm": arm, "seed": seed, "left_out": left_out, "commit": commit})
    return f"{name}: done"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.generalist.guided", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    sub.add_parser("design", help="print the design")
    r = sub.add_parser("run", help="train and evaluate a stage's runs not yet done")
    r.add_argument("--bin", required=True, help="a copy of the reppo binary")
    r.add_argument("--work", required=True, help="folder for run folders (outside the repository)")
    r.add_argument("--stage", required=True, choices=sorted(DESIGN["stages"]))
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--commit", help="the commit the binary was built from")
    r.add_argument("--arm", choices=sorted(DESIGN["arms"]), default="guided", help="the design's arm (default guided)")
    r.add_argument("--only", help="the comma-separated families (stage b) or seeds (stage main) to train (to split a stage between processes)")
    sub.add_parser("report", help="write GUIDED.md from the per-run files")
    a = p.parse_args(argv)
    if a.cmd == "design":
        print(json.dumps(DESIGN, indent=2))
        return 0
    if a.cmd == "report":
        from bench.generalist import guided_report

        guided_report.report()
        return 0
    os.makedirs(a.work, exist_ok=True)
    a.work = os.path.abspath(a.work)
    if a.commit:
        add_commit(OUT, a.commit)
    if a.stage == "main":
        todo = [(s, None) for s in (1, 2, 3)]
    else:
        if not os.path.exists(os.path.join(OUT, "runs", run_name(1, arm=a.arm), "scene-maze-mean.json")):
            raise SystemExit("stage b starts after stage main's seed 1 is evaluated")
        todo = [(1, f) for f in FAMILIES if not a.only or f in a.only.split(",")]
    if a.only and a.stage == "main":
        todo = [t for t in todo if str(t[0]) in a.only.split(",")]
    print(f"arm {a.arm}, stage {a.stage}: {len(todo)} runs, {a.jobs} at a time", flush=True)
    run_parallel([lambda t=t: train_and_evaluate(a.bin, a.work, *t, a.commit, a.arm) for t in todo], a.jobs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
