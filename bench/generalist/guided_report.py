"""GUIDED.md from the guided generalist's per-run files and version 3's (the design:
``python -m bench.generalist.guided design``)."""

from __future__ import annotations

import os

from bench.common import commit_note, load_json, repo_path, write_json, write_text
from bench.generalist import generalist as v1
from bench.generalist import v3
from bench.generalist.guided import DESIGN, FAMILIES, OUT, run_name

V3 = repo_path("docs", "results", "generalist-v3")
SEEDS = (1, 2, 3)
TRAINED_RUNGS = ["b", "b-far", "b-arena-80", "b-dense", "city"]


def _rec(path):
    return load_json(path) if os.path.exists(path) else None


ARMS = ["guided", "follow", "residual", "bounded"]


def guided_rec(seed, place, actions="mean", left_out=None, arm="guided"):
    return _rec(os.path.join(OUT, "runs", run_name(seed, left_out, arm), f"{place}-{actions}.json"))


def v3_rec(seed, place, actions="mean"):
    return _rec(os.path.join(V3, "runs", v3.run_name("none", "fixed", seed), f"{place}-{actions}.json"))


def base_rec(pilot, seed, place):
    return _rec(os.path.join(V3, "baselines", f"{pilot}-s{seed}", f"{place}.json"))


def _mean(xs):
    xs = [x for x in xs if x is not None]
    return sum(xs) / len(xs) if xs else None


def report(out=OUT):
    scenes = [f"scene-{s}" for s in v1.DESIGN["held_out_scenes"]]
    families = [f"family-{f}" for f in FAMILIES]
    rungs = [f"rung-{r}" for r in v1.DESIGN["rungs"]]
    all_places = scenes + families + rungs + ["mixture-fresh"]
    lines = [
        "# The guided generalist",
        "",
        "Made by `python -m bench.generalist.guided report` from the per-run files in this folder and",
        "version 3's (docs/results/generalist-v3); the design and its rules, committed before any run:",
        "`python -m bench.generalist.guided design`. DRPAR-PPO under `strong-novelty-ppo`, memoryless,",
        f"with the guide observation (`[guide]`: the frontier explorer's next waypoint), {DESIGN['budget'] / 1e6:.1f}M steps",
        "on the nine-world mixture (version 3: 13.5M steps, no guide). 100 held-out episodes per place",
        "(seed 1000 + the training seed, the same episodes for every pilot); three seeds: the IQM over",
        "seeds with its stratified-bootstrap interval; one run: its rate with a bootstrap interval over",
        "episodes; SPL against the exact planner. Baselines: the mean over the same three seeds' episodes.",
        "",
        "## Seeds 1-3 on the full mixture",
        "",
        "Arm `guided`: the guide in the observation (the design as first committed). Arm `follow`: also",
        "`guide.follow`, the env adding the guide's follower action to the policy's (a residual pilot),",
        "added to the design after `guided`'s seeds 1 and 2 were flown on these places (its reason is in",
        "the design): for it the example scenes are not untouched. Arm `residual`: `follow` with the",
        "policy's spread started at and held above exp(-2.0) = 0.14 (`ppo.init_log_std` and",
        "`ppo.min_log_std`), added after `follow`'s three seeds were reported (its reason is in the",
        "design): the example scenes are not untouched for it either; stage b's left-out families are.",
        "Arm `bounded`: `residual` with the correction bounded (`guide.residual_scale = 0.5`, the policy's",
        "spread doubled so the flown spread is unchanged), added after `residual` was reported.",
        "",
        "| place | " + " | ".join(f"{a}, mean | {a}, sampled" for a in ARMS)
        + " | version 3, mean | frontier | reactive | astar-oracle |",
        "|---|" + "---|---|" * len(ARMS) + "---|---|---|---|",
    ]
    finals = {arm: {} for arm in ARMS}
    v3_finals, frontier = {}, {}
    for place in all_places:
        cells = []
        for arm in ARMS:
            recs = [guided_rec(s, place, arm=arm) for s in SEEDS]
            cell, p = v3._cell(recs)
            finals[arm][place] = (p, [r for r in recs if r])
            cells += [cell, v3._cell([guided_rec(s, place, "sampled", arm=arm) for s in SEEDS])[0]]
        v3_cell, v3_p = v3._cell([v3_rec(s, place) for s in SEEDS])
        v3_finals[place] = v3_p
        cells.append(v3_cell)
        for pilot in DESIGN_BASELINES:
            brecs = [r for r in (base_rec(pilot, s, place) for s in SEEDS) if r]
            if brecs:
                succ = _mean([r["success_rate"] for r in brecs])
                spl = _mean([r["spl"] for r in brecs])
                cells.append(f"{succ:.2f} SPL {spl:.2f}")
                if pilot == "frontier":
                    frontier[place] = (succ, spl)
            else:
                cells.append("-")
        lines.append(f"| {place} | " + " | ".join(cells) + " |")
    lines += ["", "## Each family left out (seed 1, mean action)", "",
              "| arm | family | left out of training | in the full mixture (seed 1) | gap |", "|---|---|---|---|---|"]
    left = {arm: {} for arm in ARMS}
    for arm in ARMS:
        for f in FAMILIES:
            out_rec = guided_rec(1, f"family-{f}", left_out=f, arm=arm)
            in_rec = guided_rec(1, f"family-{f}", arm=arm)
            left[arm][f] = out_rec["success_rate"] if out_rec else None
            gap = f"{in_rec['success_rate'] - out_rec['success_rate']:+.2f}" if out_rec and in_rec else "-"
            lines.append(f"| {arm} | {f} | {v3._cell([out_rec])[0]} | {v3._cell([in_rec])[0]} | {gap} |")
    for arm in ARMS:
        mix = finals[arm]["mixture-fresh"][0]
        sc = [finals[arm][s][0] for s in scenes if finals[arm][s][0] is not None]
        if mix is not None and len(sc) == len(scenes):
            lines += ["", f"Procgen-style gap, `{arm}`: the training mixture's fresh episodes {mix:.2f} against the example "
                      f"scenes' mean {sum(sc) / len(sc):.2f}: {mix - sum(sc) / len(sc):+.2f}."]
    # Wall-clock.
    times = []
    for arm in ARMS:
        for s in SEEDS:
            t = _rec(os.path.join(OUT, "runs", run_name(s, arm=arm), "timing.json"))
            if t:
                times.append(f"{arm} seed {s} {t['train_seconds']:.0f} s")
    if times:
        lines += ["", "Training wall-clock (`reppo train --threads 1`, two runs at a time on the machine's 2 vCPUs: "
                  "context, not a benchmark): " + ", ".join(times) + "."]
    # The goals, as the design states them.
    lines += ["", "## Goals (from the design)", "", "| arm | goal | where it stands | met? |", "|---|---|---|---|"]
    for arm in ARMS:
        fin = finals[arm]
        held = {s: fin[s][0] for s in scenes}
        held.update({f"family-{f} (left out)": left[arm][f] for f in FAMILIES})
        known = {k: v for k, v in held.items() if v is not None}
        lines.append(f"| {arm} | >= 0.90 on every example scene and left-out family | "
                     + ", ".join(f"{k} {v:.2f}" for k, v in known.items())
                     + f" | {'yes' if len(known) == len(held) and all(v >= 0.90 for v in known.values()) else 'no'} |")
        beats = []
        for s in scenes:
            p, runs = fin[s]
            if s in frontier and runs:
                beats.append((s, p, _mean([r["spl"] for r in runs]), *frontier[s]))
        won = [b for b in beats if b[1] >= b[3] and b[2] >= b[4]]
        lines.append(f"| {arm} | at least frontier's success and SPL on each example scene | "
                     + ", ".join(f"{s} {p:.2f}/{spl:.2f} vs {fs:.2f}/{fspl:.2f}" for s, p, spl, fs, fspl in beats)
                     + f" ({len(won)} of {len(beats)}) | {'yes' if beats and len(won) == len(beats) else 'no'} |")
        study = "study under strong-novelty (the issue's)"
        short = []
        for r in TRAINED_RUNGS:
            best = max(v3.specialists(r, study).values(), default=None)
            mine = fin[f"rung-{r}"][0]
            if best is not None and mine is not None:
                short.append((r, mine, best))
        lines.append(f"| {arm} | no trained rung more than 0.05 below its best specialist (study under strong-novelty) | "
                     + ", ".join(f"{r} {m:.2f} vs {b:.2f}" for r, m, b in short)
                     + f" | {'yes' if short and all(m >= b - 0.05 for _, m, b in short) else 'no'} |")
    # The shipping rule, per arm, then the arm rule.
    decisions = {arm: ship_decision(scenes, v3_finals, arm) for arm in ARMS}
    decision = None
    if any(decisions.values()):
        lines += ["", "## Shipping (the design's rule)", ""]
        for arm in ARMS:
            if decisions[arm]:
                lines.append(f"- `{arm}`: " + decisions[arm]["text"])
        shipping = [d for d in decisions.values() if d and d["ship"]]
        if shipping:
            decision = max(shipping, key=lambda d: d["mean"])
            lines += ["", f"By the arm rule, arm `{decision['arm']}` (seed {decision['seed']}) ships as `models/guided`."]
        elif all(decisions.values()):
            decision = {"ship": False, "text": "no arm ships"}
    lines += (start_section() + follower_same_section(all_places, finals) + pictures_section() + follower_section()
              + density_section()
              + dense_section(all_places))
    note = commit_note(OUT)
    if note:
        lines += ["", "Run by the binary of commit " + note.replace("\n", "; ") + "."]
    write_text(os.path.join(out, "GUIDED.md"), "\n".join(lines) + "\n")
    write_json(os.path.join(out, "guided.json"), {
        "places": {arm: {k: v[0] for k, v in finals[arm].items()} for arm in ARMS},
        "version_3": v3_finals,
        "left_out": left,
        "ship": decision,
    })
    print(os.path.join(out, "GUIDED.md"))


DESIGN_BASELINES = ["frontier", "reactive", "astar-oracle"]


def ship_decision(scenes, v3_finals, arm):
    """The design's rule for `arm`: the median seed by scene mean, against version 3's
    per-scene IQMs; None until every seed's scenes are flown."""
    means = {}
    for s in SEEDS:
        recs = [guided_rec(s, p, arm=arm) for p in scenes]
        if not all(recs):
            return None
        means[s] = sum(r["success_rate"] for r in recs) / len(recs)
    median = sorted(means, key=lambda s: (means[s], s))[1]
    if any(v3_finals.get(p) is None for p in scenes):
        return None
    v3_mean = sum(v3_finals[p] for p in scenes) / len(scenes)
    per = {p: guided_rec(median, p, arm=arm)["success_rate"] for p in scenes}
    worst = min(per[p] - v3_finals[p] for p in scenes)
    ship = means[median] > v3_mean + 0.05 and worst >= -0.05
    text = (f"The median seed by its scene mean is seed {median} ({means[median]:.2f}; seeds "
            + ", ".join(f"{s}: {m:.2f}" for s, m in means.items())
            + f"); version 3's scene mean is {v3_mean:.2f}; its worst scene against version 3's is {worst:+.2f}. "
            + ("**By the rule it ships.**" if ship else "**It does not ship.**"))
    return {"arm": arm, "seed": median, "mean": means[median], "v3_mean": v3_mean, "worst": worst, "ship": ship, "text": text}


def density_section():
    """The forest-density diagnosis (bench/generalist/density.py), when flown."""
    from bench.generalist import density

    recs = {(who, d): _rec(os.path.join(density.OUT, f"{who}__forest-{d}.json"))
            for who in density.DESIGN["pilots"] for d in density.DESIGN["densities"]}
    if not any(recs.values()):
        return []
    lines = ["", "## Diagnosis: success against the forest's density", "",
             "`python -m bench.generalist.density run` (grid committed before its evaluations): the forest generator's "
             "fresh layouts at four densities (trunks per 100 m^2; the mixture trains at 1.5, the example forest is about "
             "5.6), 100 episodes (seed 1001), mean action; the seed-1 runs. Success with a 95% bootstrap interval over "
             "episodes.", "",
             "| pilot | " + " | ".join(f"density {d}" for d in density.DESIGN["densities"]) + " |",
             "|---|" + "---|" * len(density.DESIGN["densities"])]
    for who in density.DESIGN["pilots"]:
        lines.append(f"| {who} | " + " | ".join(v3._cell([recs[(who, d)]])[0] for d in density.DESIGN["densities"]) + " |")
    return lines


def dense_section(all_places):
    """The exploration with denser training worlds (bench/generalist/dense.py), when run."""
    from bench.generalist import dense

    name = f"dense-s{dense.DESIGN['seed']}"
    recs = {p: _rec(os.path.join(dense.OUT, name, f"{p}-mean.json")) for p in all_places}
    if not any(recs.values()):
        return []
    lines = ["", "## Exploration: denser training worlds (one seed)", "",
             "`python -m bench.generalist.dense run` (committed before its run; designed after the example scenes were "
             "looked at, so its example-forest row is not a held-out result): version 3's pilot and budget on version 3's "
             "nine worlds plus the forest at densities 3.0 and 6.0 and the clutter at 3.0, seed 1, against version 3's "
             "seed 1 on the same episodes.", "",
             "| place | denser worlds, seed 1 | version 3, seed 1 |", "|---|---|---|"]
    for p in all_places:
        lines.append(f"| {p} | {v3._cell([recs[p]])[0]} | {v3._cell([v3_rec(1, p)])[0]} |")
    training = _rec(os.path.join(dense.OUT, name, "training.json"))
    if training:
        steps = sorted(training, key=int)
        worlds = list(training[steps[0]])
        lines += ["", "Its training success per world (mean over the 50 updates before each step; "
                  "`training.json`):", "", "| world | " + " | ".join(f"at {int(s) / 1e6:.1f}M" for s in steps) + " |",
                  "|---|" + "---|" * len(steps)]
        for w in worlds:
            lines.append(f"| {w} | " + " | ".join("-" if training[s][w] is None else f"{training[s][w]:.2f}"
                                                  for s in steps) + " |")
    return lines


def start_section():
    """How each arm's untrained pilot flew (its first ten updates' training episodes) and
    how the residual arm's seed 1 trained, beside the `follow` arm's."""
    from bench.generalist import stability

    starts = {(arm, s): _rec(os.path.join(OUT, "runs", run_name(s, arm=arm), "start.json")) for arm in ARMS for s in SEEDS}
    if not any(starts.values()):
        return []
    lines = ["", "## Training: the start and the spread", "",
             "The first ten updates' training episodes (20,480 env steps; the nine worlds; sampled actions), per seed:", "",
             "| arm | seed | success | collision | entropy |", "|---|---|---|---|---|"]
    for (arm, s), r in starts.items():
        if r:
            lines.append(f"| {arm} | {s} | {r['charts/success_rate']:.2f} | {r['charts/collision_rate']:.2f} | "
                         f"{r['losses/entropy']:.2f} |")
    for arm in ["follow", "residual", "bounded"]:
        losses = _rec(os.path.join(OUT, "runs", run_name(1, arm=arm), "losses.json"))
        if losses:
            lines += ["", f"Arm `{arm}`, seed 1, over training (mean of each eighth of the updates):", ""]
            lines += stability.losses_table(losses)
    return lines


def follower_same_section(all_places, finals):
    """The follower on the arms' own episodes (bench/generalist/follower_same.py) beside
    the residual arm, when flown."""
    recs = {(p, s): _rec(os.path.join(OUT, "runs", f"follower-s{s}", f"{p}-mean.json")) for p in all_places for s in SEEDS}
    if not all(recs.values()):
        return []
    lines = ["", "## The follower on the same episodes (a reference, added after the residual arm's seeds 1-2 were flown)", "",
             "`python -m bench.generalist.follower_same run`: each residual run folder with the actor's last layer set to "
             "zero, so the mean action is zero and the env flies the guide's follower unchanged, on every place and "
             "episode of the arms' seeds 1-3 (no learning). IQM over the three seeds' runs as for the arms.", "",
             "| place | the follower alone | residual, mean | residual, sampled | frontier |", "|---|---|---|---|---|"]
    for p in all_places:
        cell, _ = v3._cell([recs[(p, s)] for s in SEEDS])
        res = finals["residual"].get(p)
        fr = [r for r in (base_rec("frontier", s, p) for s in SEEDS) if r]
        fcell = f"{_mean([r['success_rate'] for r in fr]):.2f} SPL {_mean([r['spl'] for r in fr]):.2f}" if fr else "-"
        lines.append(f"| {p} | {cell} | {v3._cell(res[1])[0] if res else '-'} | "
                     f"{v3._cell([guided_rec(s, p, 'sampled', arm='residual') for s in SEEDS])[0]} | {fcell} |")
    return lines


def pictures_section():
    """The residual arm's failure and the follower on the same episode (follower_same.py
    pictures), when drawn."""
    drawn = _rec(os.path.join(OUT, "pictures.json"))
    if not (drawn and os.path.exists(os.path.join(OUT, "fly_residual_forest.png"))):
        return []
    k = drawn["episode"]
    res = _rec(os.path.join(OUT, "runs", run_name(1, arm="residual"), "scene-forest-mean.json"))["results"][k]
    fol = _rec(os.path.join(OUT, "runs", "follower-s1", "scene-forest-mean.json"))["results"][k]
    return ["", "## A residual failure, flown (`python -m bench.generalist.follower_same pictures`)", "",
            f"The example forest, episode {k} of seed 1 (the first the residual arm fails and the follower flies): "
            f"the residual pilot's mean action ends in a {res[0]} after {res[2]:.0f} m of flight (shortest path "
            f"{res[3]:.0f} m); the follower alone reaches the target after {fol[2]:.0f} m.", "",
            "![residual](fly_residual_forest.png)", "", "![follower](fly_follower_forest.png)"]


def follower_section():
    """The guide's follower alone on the example scenes (bench/generalist/follower.py)."""
    rec = _rec(os.path.join(OUT, "follower.json"))
    if not rec:
        return []
    lines = ["", "## The guide's follower alone (no learning)", "",
             "`python -m bench.generalist.follower`: a zero action in a `guide.follow` world, so the UAV flies the "
             f"guide's follower; {rec['episodes']} episodes per scene (Python reset seeds, not the evaluations' episodes).", "",
             "| scene | success | collision | timeout |", "|---|---|---|---|"]
    for scene, o in rec["scenes"].items():
        n = sum(o.values())
        lines.append(f"| scene-{scene} | {o['success'] / n:.2f} | {o['collision'] / n:.2f} | {o['timeout'] / n:.2f} |")
    return lines
