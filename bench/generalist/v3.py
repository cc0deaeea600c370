"""The generalist, version 3 (issue 42, item 3): one pilot with the memory that round three
of the memory ablation names, trained on the procedural families, the B rungs and the City,
with fixed weights or a curriculum by success, and flown where it never trained: the
committed example scenes, each generator family left out of training in turn, and the rungs'
held-out episodes. The design below, with its rules, is committed before any of its runs.

    python -m bench.generalist.v3 design
    python -m bench.generalist.v3 run --bin BINARY --work DIR --stage a|b|c [--jobs 2] [--commit SHA]

Stage a trains the two weightings on seed 1; stage b (the left-out families) and stage c
(seeds 2 and 3) train the weighting stage a's rule picks, and refuse to start before stage
a's evaluations exist. Every run is resumable (``reppo train --resume``), every evaluation
one JSON file under docs/results/generalist-v3/runs/<run>/ (written atomically, each
episode's outcome kept), so stopping and rerunning continues. The report
(GENERALIST-3.md, the goal table, the pictures) is written by the session that has the
runs' results, from these files alone.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from bench.common import load_json, read_text, repo_path, reppo, run_parallel, train_run, write_json, write_text
from bench.generalist import generalist as v1
from bench.memory import ablation, round2, round3

OUT = repo_path("docs", "results", "generalist-v3")
FAMILIES = ["maze", "forest", "clutter", "blocks"]

DESIGN = {
    "version": 3,
    # The memory: round three's winner by its committed rule (bench/memory/round3.py,
    # MEMORY-3.md), with that arm's method, recipe, map window and map MLP (rounds one and
    # two's settings). Read from round three's per-run files when a stage starts.
    "memory": "round three's winner (bench/memory/round3.py)",
    # The nine worlds of bench/generalist/generalist.toml (B, b-far, b-arena-80, b-dense,
    # the City, and the maze, forest, clutter and blocks generators, a fresh layout every
    # episode: each family's layouts are as many as its episodes), position scale 20 m.
    "mixture": v1.MIXTURE,
    "budget": 13_500_000,  # 9 worlds x 1.5M, the budget of the generalist's version 2
    "weightings": {
        "fixed": None,
        "curriculum": {"floor": 0.25, "window": 200},  # reppo_sim::Curriculum, docs/WORLDS.md
    },
    "stages": {
        "a": "both weightings, seed 1, the full mixture",
        "b": "the picked weighting, seed 1, the mixture without one family (each of maze, forest, clutter, blocks), the same 13.5M steps over its eight worlds",
        "c": "the picked weighting, seeds 2 and 3, the full mixture",
    },
    "eval": {
        "episodes": 100,
        "seed": "1000 + the training seed",
        "actions": ["mean", "sampled"],
        "places": {
            "scenes": "the four committed example scenes (maze, forest, footprints, grove): never trained on",
            "families": "each generator's fresh layouts (held out in stage b for the family left out)",
            "rungs": "the strong study's seven rungs (the sensor rungs zero-shot: a mixture shares one sensor)",
            "mixture": "the run's own training mixture's fresh episodes (eight worlds in stage b)",
        },
    },
    "baselines": ["frontier", "reactive", "astar-oracle"],
    # The shipped generalist (models/generalist), flown on the same episodes as every seed's
    # runs: what the shipping rule compares with.
    "shipped": "generalist",
    "rules": [
        "Stage a: the curriculum is picked when its mean success (mean action) over the four example scenes and the five trained rungs (b, b-far, b-arena-80, b-dense, city) exceeds the fixed weights' by more than 0.02; else the fixed weights (the simpler).",
        "The model shipped as models/generalist is the final arm's seed whose mean success over the four example scenes is the median of the three seeds (not the best), and only if that mean exceeds the shipped generalist's on the same episodes by more than 0.05 with no scene more than 0.05 below it.",
        "The Procgen-style gap: success on the mixture's fresh episodes minus the mean over the example scenes; per family, its success in the full-mixture run minus the left-out run's on it.",
        "Pictures: for the shipped seed, the first failing episode of each kind (parking: a timeout that flew under 30 m; circling: a timeout that flew more; collision) in the example scenes, in the design's scene order.",
    ],
    # The goals, stated before the runs (moonshot first).
    "goals": {
        "scenes_and_left_out_families": ">= 0.90 success, mean action, on every example scene and each left-out family",
        "beats_frontier": "at least frontier's success and SPL on each of those",
        "rungs": "no trained rung more than 0.05 below its strong-study specialist",
    },
}


def winner():
    """Round three's winner by its rule, from its per-run files (None until complete).
    Regenerates MEMORY-3.md on the way (the same bytes from the same files)."""
    import io
    from contextlib import redirect_stdout

    out = repo_path("docs", "results", "memory")
    with redirect_stdout(io.StringIO()):
        round3.report(out)
    text = read_text(os.path.join(out, "MEMORY-3.md"))
    mark = "- the winner, the generalist's memory: `"
    if mark not in text:
        return None
    return text.split(mark, 1)[1].split("`", 1)[0]


def arm_settings(arm):
    """(method, recipe, map on, map MLP) of a memory arm, as rounds one and two trained it."""
    if arm in round2.DESIGN["arms"]:
        method, recipe, mlp = round2.DESIGN["arms"][arm]
        return method, recipe, True, mlp
    method, recipe, mapped = ablation.DESIGN["arms"][arm]
    return method, recipe, mapped, None


def with_map(text, arm):
    """A mixture file's text with the arm's map observation as a shared section (before
    its `[state]`, after its top-level keys)."""
    if not arm_settings(arm)[2]:
        return text
    m = round2.DESIGN["map"]
    if text.count("[state]\n") != 1:
        raise SystemExit("a mixture without one [state] section")
    return text.replace("[state]\n", f"[map]\nwindow = {m['window']}\ncell = {m['cell']}\n\n[state]\n", 1)


def mixture_text(arm, weighting, left_out=None):
    """The training mixture (the arm's map on), without the family `left_out`, with the
    weighting's curriculum."""
    text = with_map(v1.mixture_text(None), arm)
    if left_out:
        blocks = text.split("[[worlds]]")
        keep = [b for b in blocks[1:] if f'scenario = "{left_out}"' not in b]
        if len(keep) != len(blocks) - 2:
            raise SystemExit(f"the mixture has no single world of family {left_out}")
        text = blocks[0] + "".join("[[worlds]]" + b for b in keep)
    c = DESIGN["weightings"][weighting]
    if c:
        text = text.rstrip("\n") + f"\n\n[curriculum]\nfloor = {c['floor']}\nwindow = {c['window']}\n"
    return text


def run_name(arm, weighting, seed, left_out=None):
    tail = f"-no-{left_out}" if left_out else ""
    return f"v3-{arm.replace('+', '-')}-{weighting}{tail}-s{seed}"


def config_text(binary, work, arm, weighting, seed, left_out):
    method, recipe, _, mlp = arm_settings(arm)
    mix = os.path.join(work, f"mix-{weighting}{'-no-' + left_out if left_out else ''}.toml")
    write_text(mix, mixture_text(arm, weighting, left_out))
    cfg = reppo(binary, "train", "--recipe", recipe, "--worlds", mix, "--method", method, "--seed", str(seed),
                "--eval-seed", str(1000 + seed), "--eval-episodes", str(DESIGN["eval"]["episodes"]),
                "--steps", str(DESIGN["budget"]), "--print-config")
    if mlp:
        head = "[net.body]\nkind = \"omi\"\n"
        if head not in cfg:
            raise SystemExit("the config has no OMI body to give a map MLP")
        cfg = cfg.replace(head, head + f"map = {json.dumps(mlp)}\n", 1)
    return cfg


def places(work, arm, left_out=None):
    """(name, eval args) of a run's evaluations (without --run/--seed/--out); a scene or a
    scenario is flown with the run's own sensor, state scale and map, a mixture file as
    written, so the rungs' and the mixture's files carry the arm's map."""
    ev = [(f"scene-{s}", ["--scene", repo_path(p)]) for s, p in v1.DESIGN["held_out_scenes"].items()]
    ev += [(f"family-{f}", ["--scenario", f]) for f in FAMILIES]
    for rung, (scenario, sections) in v1.DESIGN["rungs"].items():
        path = os.path.join(work, f"eval-{arm.replace('+', '-')}-rung-{rung}.toml")
        write_text(path, with_map(v1.one_world_mixture(rung, scenario, sections), arm))
        ev.append((f"rung-{rung}", ["--worlds", path]))
    path = os.path.join(work, f"eval-{arm.replace('+', '-')}-mixture{'-no-' + left_out if left_out else ''}.toml")
    write_text(path, mixture_text(arm, "fixed", left_out))
    ev.append(("mixture-fresh", ["--worlds", path]))
    return ev


def train_and_evaluate(binary, work, arm, weighting, seed, left_out, commit):
    name = run_name(arm, weighting, seed, left_out)
    folder = os.path.join(work, name)

    def config():
        path = folder + ".toml"
        write_text(path, config_text(binary, work, arm, weighting, seed, left_out))
        return ["--config", path]

    train_run(binary, folder, config)
    for place, args in places(work, arm, left_out):
        for actions in DESIGN["eval"]["actions"]:
            path = os.path.join(OUT, "runs", name, f"{place}-{actions}.json")
            if os.path.exists(path):
                continue
            tmp = os.path.join(folder, "eval", f"{place}-{actions}.json")
            os.makedirs(os.path.dirname(tmp), exist_ok=True)
            extra = ["--stochastic"] if actions == "sampled" else []
            reppo(binary, "eval", "--run", folder, "--seed", str(1000 + seed), "--episodes",
                  str(DESIGN["eval"]["episodes"]), *args, *extra, "--out", tmp)
            write_json(path, {"run": name, "arm": arm, "weighting": weighting, "seed": seed, "left_out": left_out,
                              "place": place, "actions": actions, "commit": commit, **v1.eval_record(load_json(tmp))})
    return f"{name}: done"


def baselines(binary, work, seed, commit):
    """The baselines on the places of a run without a map (a pilot reads no map)."""
    for pilot in DESIGN["baselines"]:
        for place, args in places(work, "none"):
            path = os.path.join(OUT, "baselines", f"{pilot}-s{seed}", f"{place}.json")
            if os.path.exists(path):
                continue
            tmp = os.path.join(work, "baselines", f"{pilot}-s{seed}-{place}.json")
            os.makedirs(os.path.dirname(tmp), exist_ok=True)
            reppo(binary, "eval", "--policy", pilot, "--seed", str(1000 + seed), "--episodes",
                  str(DESIGN["eval"]["episodes"]), *args, "--out", tmp)
            write_json(path, {"pilot": pilot, "seed": seed, "place": place, "commit": commit,
                              **v1.eval_record(load_json(tmp))})
    model = DESIGN["shipped"]
    for place, args in places(work, "none"):
        if not place.startswith("scene-"):
            continue
        path = os.path.join(OUT, "baselines", f"model-{model}-s{seed}", f"{place}.json")
        if os.path.exists(path):
            continue
        tmp = os.path.join(work, "baselines", f"model-{model}-s{seed}-{place}.json")
        reppo(binary, "eval", "--model", model, "--seed", str(1000 + seed), "--episodes",
              str(DESIGN["eval"]["episodes"]), *args, "--out", tmp)
        write_json(path, {"model": model, "seed": seed, "place": place, "commit": commit,
                          **v1.eval_record(load_json(tmp))})
    return f"baselines s{seed}: done"


def picked_weighting(arm):
    """Stage a's rule on its per-run files (SystemExit while they are incomplete)."""
    keys = [f"scene-{s}" for s in v1.DESIGN["held_out_scenes"]] + [
        f"rung-{r}" for r in ["b", "b-far", "b-arena-80", "b-dense", "city"]]
    mean = {}
    for w in DESIGN["weightings"]:
        got = []
        for k in keys:
            p = os.path.join(OUT, "runs", run_name(arm, w, 1), f"{k}-mean.json")
            if not os.path.exists(p):
                raise SystemExit(f"stage a is not finished ({p} missing)")
            got.append(load_json(p)["success_rate"])
        mean[w] = sum(got) / len(got)
    return "curriculum" if mean["curriculum"] > mean["fixed"] + 0.02 else "fixed"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.generalist.v3", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    sub.add_parser("design", help="print the design")
    r = sub.add_parser("run", help="train and evaluate a stage's runs not yet done")
    r.add_argument("--bin", required=True, help="a copy of the reppo binary")
    r.add_argument("--work", required=True, help="folder for run folders (outside the repository)")
    r.add_argument("--stage", required=True, choices=sorted(DESIGN["stages"]))
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--commit", help="the commit the binary was built from")
    a = p.parse_args(argv)
    if a.cmd == "design":
        print(json.dumps(DESIGN, indent=2))
        return 0
    arm = winner()
    if arm is None:
        raise SystemExit("round three of the memory ablation has not named a winner yet (MEMORY-3.md)")
    os.makedirs(a.work, exist_ok=True)
    a.work = os.path.abspath(a.work)
    if a.commit:
        from bench.common import add_commit

        add_commit(OUT, a.commit)
    if a.stage == "a":
        todo = [(arm, w, 1, None) for w in DESIGN["weightings"]]
        extra = [lambda: baselines(a.bin, a.work, 1, a.commit)]
    else:
        w = picked_weighting(arm)
        todo = [(arm, w, 1, f) for f in FAMILIES] if a.stage == "b" else [(arm, w, s, None) for s in (2, 3)]
        extra = [] if a.stage == "b" else [lambda s=s: baselines(a.bin, a.work, s, a.commit) for s in (2, 3)]
    print(f"memory `{arm}`; stage {a.stage}: {len(todo)} runs, {a.jobs} at a time", flush=True)
    run_parallel([lambda t=t: train_and_evaluate(a.bin, a.work, *t, a.commit) for t in todo] + extra, a.jobs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
