"""The generalist, version 3 (issue 42, item 3): one pilot with the memory that round three
of the memory ablation names, trained on the procedural families, the B rungs and the City,
with fixed weights or a curriculum by success, and flown where it never trained: the
committed example scenes, each generator family left out of training in turn, and the rungs'
held-out episodes. The design below, with its rules, is committed before any of its runs.

    python -m bench.generalist.v3 design
    python -m bench.generalist.v3 run --bin BINARY --work DIR --stage a|b|c [--jobs 2] [--commit SHA]
    python -m bench.generalist.v3 pictures --bin BINARY --work DIR
    python -m bench.generalist.v3 report

Stage a trains the two weightings on seed 1; stage b (the left-out families) and stage c
(seeds 2 and 3) train the weighting stage a's rule picks, and refuse to start before stage
a's evaluations exist. Every run is resumable (``reppo train --resume``), every evaluation
one JSON file under docs/results/generalist-v3/runs/<run>/ (written atomically, each
episode's outcome kept), so stopping and rerunning continues. ``report`` writes
GENERALIST-3.md (the stages' tables, the gap, the goal table) from these files alone.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys

from bench.common import (add_commit, commit_note, load_json, read_text, repo_path, reppo, run_parallel, train_run,
                          write_json, write_text)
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
    # The shipped generalist (models/generalist as of the design: version 2), flown on the
    # same episodes as every seed's runs: what the shipping rule compares with.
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
    fly_places(binary, folder, seed, places(work, arm, left_out), DESIGN["eval"]["actions"],
               os.path.join(OUT, "runs", name),
               {"run": name, "arm": arm, "weighting": weighting, "seed": seed, "left_out": left_out, "commit": commit})
    return f"{name}: done"


def fly_places(binary, folder, seed, places, actions, dst, record):
    """Flies the run folder `folder` at each of `places` ((name, `reppo eval` args)) with
    each of `actions` (mean, sampled) on the design's episodes of eval seed 1000 + `seed`.
    Each result is `dst`/<place>-<actions>.json: `record`, the place, the actions and the
    scores kept (v1.eval_record); a place already flown is left as it is. Returns the
    results written, in order."""
    written = []
    for place, args in places:
        for kind in actions_list(actions):
            path = os.path.join(dst, f"{place}-{kind}.json")
            if os.path.exists(path):
                continue
            tmp = os.path.join(folder, "eval", f"{place}-{kind}.json")
            os.makedirs(os.path.dirname(tmp), exist_ok=True)
            extra = ["--stochastic"] if kind == "sampled" else []
            reppo(binary, "eval", "--run", folder, "--seed", str(1000 + seed), "--episodes",
                  str(DESIGN["eval"]["episodes"]), *args, *extra, "--out", tmp)
            write_json(path, {**record, "place": place, "actions": kind, **v1.eval_record(load_json(tmp))})
            written.append(path)
    return written


def actions_list(actions):
    return [actions] if isinstance(actions, str) else list(actions)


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
    sub.add_parser("report", help="write GENERALIST-3.md from the per-run files")
    pic = sub.add_parser("pictures", help="fly the shipped seed's first failure of each kind")
    pic.add_argument("--bin", required=True)
    pic.add_argument("--work", required=True, help="the run folders (run's --work)")
    a = p.parse_args(argv)
    if a.cmd == "design":
        print(json.dumps(DESIGN, indent=2))
        return 0
    if a.cmd == "report":
        report()
        return 0
    if a.cmd == "pictures":
        print("\n".join(pictures(a.bin, os.path.abspath(a.work))))
        return 0
    arm = winner()
    if arm is None:
        raise SystemExit("round three of the memory ablation has not named a winner yet (MEMORY-3.md)")
    os.makedirs(a.work, exist_ok=True)
    a.work = os.path.abspath(a.work)
    if a.commit:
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



# ---------------------------------------------------------------------------------------
# The report: GENERALIST-3.md and generalist-3.json from the per-run files alone.

def _rec(path):
    return load_json(path) if os.path.exists(path) else None


def _run_rec(name, place, actions="mean"):
    return _rec(os.path.join(OUT, "runs", name, f"{place}-{actions}.json"))


def _cell(recs):
    """Success (one run: its rate and bootstrap interval over episodes; several: the IQM
    over seeds with its interval) and SPL, or a dash."""
    from reppo.stats import bootstrap, iqm_interval

    recs = [r for r in recs if r]
    if not recs:
        return "-", None
    rates = [r["success_rate"] for r in recs]
    if len(recs) == 1:
        wins = [1.0 if o == "success" else 0.0 for o, *_ in recs[0]["results"]]
        p, lo, hi = bootstrap([wins], 42)
    else:
        p, lo, hi = iqm_interval([rates], 42)
    spl = sum(r["spl"] for r in recs) / len(recs)
    return f"{p:.2f} [{lo:.2f}, {hi:.2f}] SPL {spl:.2f}", p


#: The specialists the rung goal compares with: the design's words say the strong study's
#: (docs/results/strong-study); the issue means the study under the kept aid
#: (`strong-novelty`, docs/results/novelty-study), the stricter. Both are reported (the
#: second added after stage a's results were seen). 1.5M steps per run, seeds 1-3,
#: held-out episodes of seed 1000 + seed.
SPECIALISTS = {"strong study (the design's words)": repo_path("docs", "results", "strong-study", "runs"),
               "study under strong-novelty (the issue's)": repo_path("docs", "results", "novelty-study", "runs")}


def specialists(rung, study):
    """Per method, the mean held-out success over `study`'s seeds on `rung`."""
    import glob

    by = {}
    for path in sorted(glob.glob(os.path.join(SPECIALISTS[study], rung, "*", "eval.json"))):
        method = os.path.basename(os.path.dirname(path)).split(f"-{rung}-")[0]
        by.setdefault(method, []).append(load_json(path)["success_rate"])
    return {m: sum(v) / len(v) for m, v in by.items()}


def report(out=OUT):

    arm = winner() or "(round three incomplete)"
    scenes = [f"scene-{s}" for s in v1.DESIGN["held_out_scenes"]]
    families = [f"family-{f}" for f in FAMILIES]
    rungs = [f"rung-{r}" for r in v1.DESIGN["rungs"]]
    all_places = scenes + families + rungs + ["mixture-fresh"]
    base = lambda pilot, place, s=1: _rec(os.path.join(OUT, "baselines", f"{pilot}-s{s}", f"{place}.json"))  # noqa: E731
    lines = [
        "# The generalist, version 3",
        "",
        "Made by `python -m bench.generalist.v3 report` from the per-run files in this folder; the",
        "design and its rules, committed before any run: `python -m bench.generalist.v3 design`.",
        f"Memory (round three's winner): `{arm}`. 100 held-out episodes per place (seed 1000 + the",
        "training seed); one run: success with a 95% bootstrap interval over episodes; three seeds:",
        "the IQM over seeds with its stratified-bootstrap interval; SPL against the exact planner.",
        "",
        "## Stage a: fixed weights against the curriculum (seed 1)",
        "",
        "| place | fixed, mean | fixed, sampled | curriculum, mean | curriculum, sampled | frontier | reactive | astar-oracle | generalist shipped before (v2) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for place in all_places:
        cells = [_cell([_run_rec(run_name(arm, w, 1), place, a)])[0]
                 for w in DESIGN["weightings"] for a in DESIGN["eval"]["actions"]]
        cells += [_cell([base(p, place)])[0] for p in DESIGN["baselines"]]
        cells.append(_cell([_rec(os.path.join(OUT, "baselines", f"model-{DESIGN['shipped']}-s1", f"{place}.json"))])[0]
                     if place.startswith("scene-") else "")
        lines.append(f"| {place} | " + " | ".join(cells) + " |")
    try:
        picked = picked_weighting(arm)
    except SystemExit as e:
        picked = None
        lines += ["", f"Stage a's rule: not yet ({e})."]
    if picked:
        lines += ["", f"By stage a's rule the picked weighting is **{picked}**."]
        lines += ["", "## The picked weighting over seeds 1-3 (mean and sampled actions)", "",
                  "| place | success, mean | success, sampled | frontier (seed 1) |", "|---|---|---|---|"]
        finals = {}
        for place in all_places:
            mean_recs = [_run_rec(run_name(arm, picked, s), place) for s in (1, 2, 3)]
            cell, p = _cell(mean_recs)
            finals[place] = (p, [r for r in mean_recs if r])
            sampled = _cell([_run_rec(run_name(arm, picked, s), place, "sampled") for s in (1, 2, 3)])[0]
            lines.append(f"| {place} | {cell} | {sampled} | {_cell([base('frontier', place)])[0]} |")
        lines += ["", "## Each family left out (stage b, seed 1, mean action)", "",
                  "| family | left out of training | in the full mixture (seed 1) | gap |", "|---|---|---|---|"]
        left = {}
        for f in FAMILIES:
            out_rec = _run_rec(run_name(arm, picked, 1, f), f"family-{f}")
            in_rec = _run_rec(run_name(arm, picked, 1), f"family-{f}")
            left[f] = out_rec["success_rate"] if out_rec else None
            gap = f"{in_rec['success_rate'] - out_rec['success_rate']:+.2f}" if out_rec and in_rec else "-"
            lines.append(f"| {f} | {_cell([out_rec])[0]} | {_cell([in_rec])[0]} | {gap} |")
        mix = finals["mixture-fresh"][0]
        sc = [finals[s][0] for s in scenes if finals[s][0] is not None]
        if mix is not None and len(sc) == len(scenes):
            lines += ["", f"Procgen-style gap: the training mixture's fresh episodes {mix:.2f} against the example scenes' mean "
                      f"{sum(sc) / len(sc):.2f}: {mix - sum(sc) / len(sc):+.2f}."]
        # The goals, as the design states them.
        lines += ["", "## Goals (from the design)", "", "| goal | where it stands | met? |", "|---|---|---|"]
        held = {s: finals[s][0] for s in scenes}
        held.update({f"family-{f} (left out)": left[f] for f in FAMILIES})
        known = {k: v for k, v in held.items() if v is not None}
        lines.append("| >= 0.90 on every example scene and left-out family | " + ", ".join(f"{k} {v:.2f}" for k, v in known.items())
                     + f" | {'yes' if len(known) == len(held) and all(v >= 0.90 for v in known.values()) else 'no'} |")
        beats = []
        for s in scenes:
            f_rec, runs = base("frontier", s), finals[s][1]
            if f_rec and runs:
                spl = sum(r["spl"] for r in runs) / len(runs)
                beats.append(finals[s][0] >= f_rec["success_rate"] and spl >= f_rec["spl"])
        lines.append(f"| at least frontier's success and SPL on each example scene | {sum(beats)} of {len(beats)} | "
                     f"{'yes' if beats and all(beats) else 'no'} |")
        for study in SPECIALISTS:
            short = []
            for r in ["b", "b-far", "b-arena-80", "b-dense", "city"]:
                best = max(specialists(r, study).values(), default=None)
                mine = finals[f"rung-{r}"][0]
                if best is not None and mine is not None:
                    short.append((r, mine, best))
            lines.append(f"| no trained rung more than 0.05 below its best specialist, {study}, mean of 3 seeds | "
                         + ", ".join(f"{r} {m:.2f} vs {b:.2f}" for r, m, b in short)
                         + f" | {'yes' if short and all(m >= b - 0.05 for _, m, b in short) else 'no'} |")
    decision = ship_decision(arm) if picked else None
    if decision:
        verdict = "ships as models/generalist" if decision[0] else "does not ship"
        lines += ["", "## Shipping (the design's rule)", "", f"The final arm {verdict}: {decision[1]}."]
    shots = os.path.join(OUT, "pictures.txt")
    if os.path.exists(shots):
        lines += ["", "## Failures, flown (the shipped seed, the first of each kind in the example scenes)", ""]
        for ln in read_text(shots).splitlines():
            kind = ln.split(":")[0]
            lines += [f"- {ln}", "", f"![{kind}](fly_{kind}.png)", ""]
    note = commit_note(OUT)
    if note:
        lines += ["", "Trained and flown by the binaries of: " + "; ".join(note.splitlines()) + "."]
    write_text(os.path.join(out, "GENERALIST-3.md"), "\n".join(lines) + "\n")
    print("\n".join(lines))


def ship_decision(arm=None):
    """The design's shipping rule on the per-run files: ``(seed, reason)`` of the run to
    ship as models/generalist, ``(None, reason)`` when it does not ship, or None while a
    file it reads is missing."""
    arm = arm or winner()
    try:
        picked = picked_weighting(arm)
    except SystemExit:
        return None
    scenes = [f"scene-{s}" for s in v1.DESIGN["held_out_scenes"]]
    means = {}
    for seed in (1, 2, 3):
        recs = [_run_rec(run_name(arm, picked, seed), sc) for sc in scenes]
        if not all(recs):
            return None
        means[seed] = sum(r["success_rate"] for r in recs) / len(recs)
    order = sorted(means, key=lambda s: (means[s], s))
    seed = order[1]
    mine = {sc: _run_rec(run_name(arm, picked, seed), sc)["success_rate"] for sc in scenes}
    old = {}
    for sc in scenes:
        r = _rec(os.path.join(OUT, "baselines", f"model-{DESIGN['shipped']}-s{seed}", f"{sc}.json"))
        if r is None:
            return None
        old[sc] = r["success_rate"]
    new_mean, old_mean = sum(mine.values()) / len(mine), sum(old.values()) / len(old)
    worst = min(mine[sc] - old[sc] for sc in scenes)
    reason = (f"seed {seed} (the median of the three seeds' scene means: "
              + ", ".join(f"seed {s} {means[s]:.3f}" for s in (1, 2, 3))
              + f"): scene mean {new_mean:.3f} against {old_mean:.3f} for the generalist shipped before it (version 2) on the same "
              f"episodes, its worst scene {worst:+.2f} against that one")
    ships = new_mean > old_mean + 0.05 and worst >= -0.05
    return (seed if ships else None), reason


def pictures(binary, work):
    """The design's pictures: for the shipped seed, the first failing episode of each kind
    in the example scenes (scene order), flown with `reppo render`; PNGs into OUT."""
    decision = ship_decision()
    if decision is None or decision[0] is None:
        raise SystemExit("no shipped seed: " + ("files missing" if decision is None else decision[1]))
    seed, arm = decision[0], winner()
    run = os.path.join(work, run_name(arm, picked_weighting(arm), seed))
    kinds = {"parking": None, "circling": None, "collision": None}
    for scene, path in v1.DESIGN["held_out_scenes"].items():
        rec = _run_rec(os.path.basename(run), f"scene-{scene}")
        for k, (outcome, _w, flown, _sh) in enumerate(rec["results"]):
            kind = ("collision" if outcome == "collision" else
                    "parking" if outcome == "timeout" and flown < 30.0 else
                    "circling" if outcome == "timeout" else None)
            if kind and kinds[kind] is None:
                kinds[kind] = (scene, path, k)
    made = []
    for kind, found in kinds.items():
        if found is None:
            continue
        scene, path, k = found
        tmp = os.path.join(work, f"render-{kind}")
        reppo(binary, "render", "--run", run, "--scene", repo_path(path), "--seed", str(1000 + seed),
              "--episodes", str(k + 1), "--out", tmp)
        shutil.copyfile(os.path.join(tmp, f"episode_{k}.png"), os.path.join(OUT, f"fly_{kind}.png"))
        made.append(f"{kind}: scene {scene}, episode {k}")
    write_text(os.path.join(OUT, "pictures.txt"), "\n".join(made) + "\n")
    return made


if __name__ == "__main__":
    sys.exit(main())
