"""docs/results/STRONG.md and STRONG.json: what the strong-recipe work found (issue 21),
assembled from the committed results of each part, so that it is regenerated, never
edited:

    python -m bench.strong.strong --md docs/results/STRONG.md --json docs/results/STRONG.json

Inputs (defaults are the committed folders): the parity runs (``docs/results/parity``),
the recipe search (``docs/results/SEARCH.json``), the study under the recipe
(``docs/results/strong-study``, written by ``reppo study --recipe strong`` and collected
by ``python -m bench.strong.collect``), the learning aids' ablation arms (``--aid NAME=DIR``,
each a ``reppo study --recipe ... --control`` folder; by default the committed ones,
``DEFAULT_AIDS``) and a hand-written reading
(``docs/results/strong_notes.md``). Statistics come from the study reports (Rust's
``reppo_lab::rliable``); the comparisons made here (ours against SB3 at equal budget) use
the same code through ``reppo.stats``. A part whose results are not there yet is said to
be missing, not left out silently.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys

from reppo import stats

from bench.common import commit_note, load_json, read_text, repo_path, write_json, write_text

# The goals (moonshots): per rung, the least IQM of the best learned method.
GOAL_IQM = {
    "b": 0.90,
    "b-sensor-8": 0.90,
    "b-far": 0.90,
    "b-dense": 0.90,
    "b-sensor-5": 0.80,
    "b-arena-80": 0.80,
    "city": 0.80,
}
GOAL_SPL_B = 0.75
METHODS = ["RE-PPO", "OMI-PPO", "DRPAR-PPO", "PPO"]
LABELS = {"re-ppo": "RE-PPO", "omi-ppo": "OMI-PPO", "drpar-ppo": "DRPAR-PPO", "ppo": "PPO"}
SALT = 900_000


def iv(t) -> str:
    if t is None:
        return "n/a"
    if isinstance(t, dict):
        t = (t["point"], t["lo"], t["hi"])
    return f"{t[0]:.2f} [{t[1]:.2f}, {t[2]:.2f}]"


load = load_json


def sb3_far(parity_dir: str):
    """SB3's PPO with its common settings in b-far: per-seed held-out success (mean action)."""
    out = {}
    for p in sorted(glob.glob(os.path.join(parity_dir, "sb3-b-far-s*.json"))):
        r = load(p)
        ev = r["eval"] if isinstance(r["eval"], dict) else json.loads(r["eval"])
        out[int(r["seed"])] = ev["mean"]["success_rate"]
    return out


def study_scores(study: dict, cell: str, method: str, key: str = "success_rate", mode: str = "mean_action"):
    runs = [r for r in study["runs"] if r["cell"] == cell and r["method"] == method and r["rewards"] == "ASN"]
    runs.sort(key=lambda r: r["seed"])
    return [r[mode].get(key) for r in runs]


def section_goals(study, md, out):
    md += [
        "## Goals",
        "",
        "The issue's goals against what was measured under the searched recipe `strong` (mean action, IQM over runs with 95% intervals); "
        "under the kept aid, `strong-novelty`, they are in the section \"The paper's question under the kept aid\" below.",
        "",
    ]
    md += ["| goal | measured | met |", "|---|---|---|"]
    goals = []
    if study is None:
        md += ["| the study under the recipe | not run yet | - |", ""]
        return
    rungs = study["rungs"]
    succ = study["success"]
    names = [m for m in METHODS if m in succ]
    for k, rung in enumerate(rungs):
        best = max(names, key=lambda m: succ[m]["mean_action"][k]["point"])
        got = succ[best]["mean_action"][k]
        want = GOAL_IQM.get(rung)
        met = want is not None and got["point"] >= want
        md.append(f"| `{rung}`: best learned IQM >= {want} | {best} {iv(got)} | {'yes' if met else 'no'} |")
        goals.append({"goal": f"{rung} IQM >= {want}", "method": best, "measured": got, "met": met})
    beats = study.get("p_beats_reactive", {})
    for rung in rungs:
        b = beats.get(rung, {}).get("best")
        if b:
            p = beats[rung][b["method"]]
            label = LABELS.get(b["method"], b["method"])
            md.append(f"| `{rung}`: the best learned method beats `reactive` (P above 0.5) | P({label} > reactive) {iv(p)} | {'yes' if b['beats_rule'] else 'no'} |")
            goals.append({"goal": f"{rung} beats reactive", "measured": p, "met": b["beats_rule"]})
    spl_b = study.get("spl", {}).get("b")
    if spl_b:
        best = max((m for m in spl_b if m in LABELS), key=lambda m: spl_b[m]["point"])
        met = spl_b[best]["point"] >= GOAL_SPL_B
        md.append(f"| SPL >= {GOAL_SPL_B} in `b` | {LABELS[best]} {iv(spl_b[best])} | {'yes' if met else 'no'} |")
        goals.append({"goal": "SPL >= 0.75 in b", "method": best, "measured": spl_b[best], "met": met})
    md.append("")
    out["goals"] = goals


def section_sb3(study, parity_dir, md, out):
    md += ["## Against SB3 at equal budget (`b-far`, 1.5M steps)", ""]
    sb3 = sb3_far(parity_dir)
    if not sb3:
        md += ["The parity runs are missing.", ""]
        return
    sb = [sb3[s] for s in sorted(sb3)]
    md.append(
        f"SB3's PPO with its common settings (docs/results/PARITY.md, {len(sb)} seeds, the same held-out episodes per seed): success IQM {iv(stats.iqm_interval([sb], SALT))}."
    )
    res = {"sb3": {"seeds": sorted(sb3), "success": sb}}
    if study is not None and any(r["cell"] == "b-far" for r in study["runs"]):
        md += ["", "| method (recipe) | success IQM | P(ours > SB3) |", "|---|---|---|"]
        for k, m in enumerate(METHODS):
            x = study_scores(study, "b-far", m)
            if not x:
                continue
            a = stats.iqm_interval([x], SALT + 10 + k)
            p = stats.poi_interval([x], [sb], SALT + 20 + k)
            md.append(f"| {m} | {iv(a)} | {iv(p)} |")
            res[m] = {"success": x, "iqm": a, "p_better_than_sb3": p}
    else:
        md += ["", "The study's `b-far` cells are not run yet."]
    md.append("")
    out["against_sb3"] = res


def section_search(search, md, out):
    md += ["## The recipe search", "", "docs/results/SEARCH.md has the design, every trial and the reading. Its selections, retrained on the test seeds:", ""]
    md += ["| method | trial | validation success | test success (mean / sampled) per seed |", "|---|---|---|---|"]
    res = {}
    for m, v in sorted(search["methods"].items()):
        sel = v["selected"]
        tests = v.get("test", [])
        per = ", ".join(
            f"s{t['seed']} {t['mean']['success_rate']:.2f} / {t['sampled']['success_rate']:.2f}" for t in tests
        )
        md.append(f"| {m} | `{sel['trial_id']}` | {sel['validation_success']:.2f} | {per} |")
        res[m] = {"selected": sel["trial_id"], "validation_success": sel["validation_success"]}
    md.append("")
    out["search"] = res


def section_study(study, md, out):
    md += ["## The paper's question under the recipe", ""]
    if study is None:
        md += ["Not run yet (`reppo study --recipe strong`, docs/LEARNER.md).", ""]
        return
    rungs = study["rungs"]
    succ = study["success"]
    cols = [c for c in METHODS + ["`astar-oracle`", "`reactive`"] if c in succ]
    md += [
        f"`reppo study --recipe strong` on {len(rungs)} rungs (the full report, its figures and statistics: [strong-study/STUDY.md](strong-study/STUDY.md)). Success, IQM over runs with 95% intervals, mean action:",
        "",
        f"| rung | {' | '.join(cols)} |",
        "|---|" + "---|" * len(cols),
    ]
    for k, r in enumerate(rungs):
        md.append(f"| `{r}` | " + " | ".join(iv(succ[c]["mean_action"][k]) for c in cols) + " |")
    md += ["", "The paper's claims under the recipe:", "", "| claim | holds on | reversed on | undecided on |", "|---|---|---|---|"]
    for claim, v in study["verdict"].items():
        md.append(f"| {claim} | {v['holds']} | {v['reversed']} | {v['undecided']} |")
    md += ["", "![success along the ladder](strong-study/study_success.png)", ""]
    out["study"] = {"rungs": rungs, "runs": study["runs"], "verdict": study["verdict"], "compute_seconds": study.get("compute_seconds")}


def section_aids(aids, md, out):
    md += ["## Learning aids", ""]
    if not aids:
        md += ["The ablation (design in docs/LEARNER.md, \"Learning aids\") is not run yet.", ""]
        return
    res = {}
    for name, study in aids.items():
        cells = study.get("control", {}).get("cells", {})
        methods = sorted({m for r in cells.values() for m in r}, key=lambda m: list(LABELS).index(m) if m in LABELS else 99)
        # The rule, per method: above 0.5 on at least one rung, below on none.
        kept_by = {}
        for m in methods:
            verdicts = [r[m]["verdict"] for r in cells.values() if m in r]
            kept_by[m] = "holds" in verdicts and "reversed" not in verdicts
        keep = bool(kept_by) and all(kept_by.values())
        md += [f"### {name}", "", "| rung | method | with the aid | without | P(with > without) |", "|---|---|---|---|---|"]
        for rung, per in cells.items():
            for m, c in per.items():
                md.append(f"| `{rung}` | {LABELS.get(m, m)} | {iv(c['this'])} | {iv(c['control'])} | {iv(c['p_better'])} ({c['verdict']}) |")
        if len(methods) == 1:
            md += ["", f"By the rule fixed before the runs, the aid is **{'kept' if keep else 'not kept'}** in the recipe.", ""]
        else:
            said = "; ".join(f"{LABELS.get(m, m)}: **{'kept' if k else 'not kept'}**" for m, k in kept_by.items())
            md += ["", f"By the rule fixed before the runs, applied per method: {said}.", ""]
        res[name] = {"cells": cells, "kept": keep, "kept_by_method": kept_by, "runs": study["runs"]}
    out["aids"] = res


def aid_runs(d):
    """Per (rung, method): the mean-action held-out success of each run of an aid's arm
    (its ``runs/<rung>/<run>/eval.json``), by seed."""
    return {k: {seed: ev["mean"]["success_rate"] for seed, ev in v.items()} for k, v in run_scores(d).items()}


def section_under_aid(dirs, md, out):
    """The methods against each other with the bonus, from the aids' arms: exploratory,
    not the committed study (3 rungs, the methods the arms ran)."""
    runs = {}
    for d in dirs:
        runs.update(aid_runs(d))
    rungs = sorted({r for r, _ in runs}, key=lambda r: list(GOAL_IQM).index(r) if r in GOAL_IQM else 99)
    methods = [m for m in LABELS if any((r, m) in runs for r in rungs)]
    if "re-ppo" not in methods or len(methods) < 2:
        return
    md += [
        "### The methods with the bonus (exploratory)",
        "",
        "Not the committed study: the aids' arms compared across methods (the same seeds, budgets and held-out episodes; "
        "OMI-PPO was not run with the bonus), success IQM with 95% intervals and `P(RE-PPO > X)`, mean action.",
        "",
        "| rung | " + " | ".join(LABELS[m] for m in methods) + " | " + " | ".join(f"P(RE-PPO > {LABELS[m]})" for m in methods if m != "re-ppo") + " |",
        "|---|" + "---|" * (2 * len(methods) - 1),
    ]
    res = {}
    for k, rung in enumerate(rungs):
        cells, cols, ps = {}, [], []
        for j, m in enumerate(methods):
            x = [v for _, v in sorted(runs.get((rung, m), {}).items())]
            cells[m] = {"success": x, "iqm": stats.iqm_interval([x], SALT + 500 + 10 * k + j) if x else None}
            cols.append(iv(cells[m]["iqm"]))
        re = cells["re-ppo"]["success"]
        for j, m in enumerate(methods):
            if m == "re-ppo":
                continue
            y = cells[m]["success"]
            p = stats.poi_interval([re], [y], SALT + 700 + 10 * k + j) if re and y else None
            cells[m]["p_re_ppo_better"] = p
            verdict = "" if p is None else " (holds)" if p[1] > 0.5 else " (reversed)" if p[2] < 0.5 else ""
            ps.append(iv(p) + verdict)
        md.append(f"| `{rung}` | " + " | ".join(cols) + " | " + " | ".join(ps) + " |")
        res[rung] = cells
    md.append("")
    out["methods_under_the_bonus"] = res


def run_scores(d, kind="runs"):
    """Per (rung, method): ``{seed: eval}`` of the finished runs under ``d/runs`` (their
    mean-action ``eval.json`` and ``eval_sampled.json``), or of the baselines under
    ``d/baselines`` (``kind="baselines"``)."""
    out = {}
    if kind == "runs":
        paths = glob.glob(os.path.join(d, "runs", "*", "*", "eval.json"))
    else:
        paths = glob.glob(os.path.join(d, "baselines", "*", "*.json"))
    for path in sorted(paths):
        rung = os.path.basename(os.path.dirname(os.path.dirname(path))) if kind == "runs" else os.path.basename(os.path.dirname(path))
        name = os.path.basename(os.path.dirname(path)) if kind == "runs" else os.path.basename(path)[: -len(".json")]
        method = next((m for m in sorted(list(LABELS) + ["reactive", "astar-oracle"], key=len, reverse=True) if name.startswith(m + "-")), None)
        if method is None:
            continue
        seed = int(name.rsplit("-s", 1)[1])
        ev = {"mean": load(path)}
        sampled = os.path.join(os.path.dirname(path), "eval_sampled.json")
        if kind == "runs" and os.path.exists(sampled):
            ev["sampled"] = load(sampled)
        out.setdefault((rung, method), {})[seed] = ev
    return out


def section_novelty_study(d, parity_dir, md, out):
    """The study under `strong-novelty` (design in docs/LEARNER.md), from its per-run files,
    as far as its chunks have run: success IQM per cell, the paper's claims where RE-PPO and
    the other method both have every seed, the goals, SB3 in `b-far`."""
    md += ["## The paper's question under the kept aid (`strong-novelty`)", ""]
    runs = run_scores(d) if os.path.isdir(d) else {}
    if not runs:
        md += ["Not run yet (`reppo study --recipe strong-novelty`, design in docs/LEARNER.md).", ""]
        return
    base = run_scores(d, "baselines")
    rungs = [r for r in GOAL_IQM if any(k[0] == r for k in runs)]
    methods = [m for m in LABELS if any(k[1] == m for k in runs)]
    missing = [f"{LABELS[m]} on `{r}`" for r in GOAL_IQM for m in LABELS if len(runs.get((r, m), {})) < 3]
    md += [
        "`reppo study --recipe strong-novelty`: RE-PPO and OMI-PPO under `strong-novelty`, DRPAR-PPO and PPO under "
        "`strong-novelty-ppo`; seeds 1-3, 1.5M steps, 100 held-out episodes per seed (the per-run files: "
        "[novelty-study/](novelty-study/)). Success IQM over seeds with 95% intervals, mean action; "
        "`reactive` and the oracle on the same episodes."
        + (" The study's own report (`reppo study` over every run; SPL, profiles, sample efficiency, curves): "
           "[novelty-study/STUDY.md](novelty-study/STUDY.md)." if os.path.exists(os.path.join(d, "STUDY.md")) and not missing else ""),
        "",
    ]
    if missing:
        md += [f"Not run yet ({len(missing)} of {len(GOAL_IQM) * len(LABELS)} cells): " + ", ".join(missing) + ".", ""]
    cols = methods + ["reactive", "astar-oracle"]
    md += ["| rung | " + " | ".join(LABELS.get(c, f"`{c}`") for c in cols) + " |", "|---|" + "---|" * len(cols)]
    res = {}
    for k, rung in enumerate(rungs):
        cells = {}
        row = []
        for j, c in enumerate(cols):
            per = runs.get((rung, c)) or base.get((rung, c)) or {}
            x = [per[s]["mean"]["success_rate"] for s in sorted(per)]
            xs = [per[s]["sampled"]["success_rate"] for s in sorted(per) if "sampled" in per[s]]
            spl = [per[s]["mean"].get("spl") for s in sorted(per)]
            cell = {"seeds": sorted(per), "success": x, "success_sampled": xs, "spl": spl}
            cell["iqm"] = stats.iqm_interval([x], SALT + 1000 + 10 * k + j) if x else None
            cell["iqm_sampled"] = stats.iqm_interval([xs], SALT + 1500 + 10 * k + j) if xs else None
            cells[c] = cell
            seeds = "" if len(x) >= 3 else f" ({len(x)} seed{'s' if len(x) > 1 else ''})"
            row.append(iv(cell["iqm"]) + seeds if x else "-")
        md.append(f"| `{rung}` | " + " | ".join(row) + " |")
        res[rung] = cells
    # The same runs with sampled actions (the learned methods; the baselines are deterministic).
    md += ["", "The same runs with sampled actions (`eval_sampled.json`, the same held-out episodes), success IQM:", ""]
    md += ["| rung | " + " | ".join(LABELS[m] for m in methods) + " |", "|---|" + "---|" * len(methods)]
    for rung in rungs:
        row = []
        for m in methods:
            c = res[rung].get(m, {})
            n = len(c.get("success_sampled", []))
            row.append(iv(c["iqm_sampled"]) + ("" if n >= 3 else f" ({n} seed{'s' if n > 1 else ''})") if n else "-")
        md.append(f"| `{rung}` | " + " | ".join(row) + " |")
    # The paper's claim, RE-PPO against each other method, where both have every seed.
    md += ["", "`P(RE-PPO > X)`, mean action, where both have all three seeds (the interval above 0.5: holds; below: reversed):", ""]
    others = [m for m in methods if m != "re-ppo"]
    md += ["| rung | " + " | ".join(f"P(RE-PPO > {LABELS[m]})" for m in others) + " |", "|---|" + "---|" * len(others)]
    verdict = {m: {"holds": [], "reversed": [], "undecided": []} for m in others}
    for k, rung in enumerate(rungs):
        re = res[rung].get("re-ppo", {}).get("success", [])
        row = []
        for j, m in enumerate(others):
            y = res[rung].get(m, {}).get("success", [])
            if len(re) < 3 or len(y) < 3:
                row.append("-")
                continue
            p = stats.poi_interval([re], [y], SALT + 2000 + 10 * k + j)
            v = "holds" if p[1] > 0.5 else "reversed" if p[2] < 0.5 else "undecided"
            verdict[m][v].append(rung)
            res[rung][m]["p_re_ppo_better"] = p
            row.append(f"{iv(p)} ({v})")
        md.append(f"| `{rung}` | " + " | ".join(row) + " |")
    md += ["", "| claim | holds on | reversed on | undecided on |", "|---|---|---|---|"]
    fmt = lambda rs: ", ".join(f"`{r}`" for r in rs) or "-"
    for m in others:
        v = verdict[m]
        md.append(f"| RE-PPO > {LABELS[m]} | {fmt(v['holds'])} | {fmt(v['reversed'])} | {fmt(v['undecided'])} |")
    # The goals under this study.
    md += ["", "The issue's goals under `strong-novelty` (best learned method per rung with all three seeds):", "", "| goal | measured | met |", "|---|---|---|"]
    goals = []
    for k, rung in enumerate(rungs):
        full = [m for m in methods if len(res[rung].get(m, {}).get("success", [])) >= 3]
        if not full:
            continue
        best = max(full, key=lambda m: res[rung][m]["iqm"][0])
        got = res[rung][best]["iqm"]
        want = GOAL_IQM[rung]
        met = got[0] >= want
        md.append(f"| `{rung}`: best learned IQM >= {want} | {LABELS[best]} {iv(got)} | {'yes' if met else 'no'} |")
        goals.append({"goal": f"{rung} IQM >= {want}", "method": best, "measured": got, "met": met})
        rx = res[rung].get("reactive", {}).get("success", [])
        if rx:
            p = stats.poi_interval([res[rung][best]["success"]], [rx], SALT + 3000 + k)
            met = p[1] > 0.5
            md.append(f"| `{rung}`: the best learned method beats `reactive` (P above 0.5) | P({LABELS[best]} > reactive) {iv(p)} | {'yes' if met else 'no'} |")
            goals.append({"goal": f"{rung} beats reactive", "method": best, "measured": p, "met": met})
    if "b" in res:
        full = [m for m in methods if len(res["b"].get(m, {}).get("spl", [])) >= 3]
        if full:
            spl = {m: stats.iqm_interval([res["b"][m]["spl"]], SALT + 3500 + j) for j, m in enumerate(full)}
            best = max(full, key=lambda m: spl[m][0])
            met = spl[best][0] >= GOAL_SPL_B
            md.append(f"| SPL >= {GOAL_SPL_B} in `b` | {LABELS[best]} {iv(spl[best])} | {'yes' if met else 'no'} |")
            goals.append({"goal": "SPL >= 0.75 in b", "method": best, "measured": spl[best], "met": met})
    sb3 = sb3_far(parity_dir)
    if sb3 and "b-far" in res:
        sb = [sb3[s] for s in sorted(sb3)]
        md += ["", f"Against SB3's PPO in `b-far` at equal budget (1.5M steps; {len(sb)} seeds, success IQM {iv(stats.iqm_interval([sb], SALT))}):", ""]
        md += ["| method | success IQM | P(ours > SB3) |", "|---|---|---|"]
        for j, m in enumerate(methods):
            x = res["b-far"].get(m, {}).get("success", [])
            if len(x) < 3:
                continue
            p = stats.poi_interval([x], [sb], SALT + 4000 + j)
            md.append(f"| {LABELS[m]} | {iv(res['b-far'][m]['iqm'])} | {iv(p)} |")
            res["b-far"][m]["p_better_than_sb3"] = p
    figs = sorted(glob.glob(os.path.join(d, "study_fly_*.png")))
    if figs:
        md += ["", "Flown by the study's pilots (two held-out episodes each, drawn by `reppo study`'s report):", ""]
        for f in figs:
            what = os.path.basename(f)[len("study_fly_"):-len(".png")]
            md.append(f"![{what}](novelty-study/{os.path.basename(f)})")
    md.append("")
    out["novelty_study"] = {"cells": res, "verdict": verdict, "goals": goals, "missing": missing}


ANNEAL_RUNGS = ["b", "b-dense", "b-far"]
ANNEAL_METHODS = ["re-ppo", "ppo"]


def section_anneal(d, novelty_dir, md, out):
    """The novelty bonus annealed (design in docs/LEARNER.md, "The novelty bonus annealed"):
    each method's annealed arm against the study under the kept aid, the same seeds, by the
    rule fixed before the runs."""
    md += ["## The novelty bonus annealed", ""]
    runs = run_scores(d) if os.path.isdir(d) else {}
    if not runs:
        md += ["Not run yet (`reppo study --recipe recipes/aids/strong-novelty-anneal.toml --methods re-ppo --rungs "
               "b,b-dense,b-far`, and the PPO file with `--methods ppo`; design in docs/LEARNER.md).", ""]
        return
    const = run_scores(novelty_dir)
    md += [
        "RE-PPO under `recipes/aids/strong-novelty-anneal.toml`, PPO under `recipes/aids/strong-ppo-novelty-anneal.toml` "
        "(the kept aid with the bonus's coefficient going from 0.01 to 0 over training), against the study under the kept "
        "aid's runs of the same seeds; success IQM (mean action) and `P(anneal > constant)` with 95% intervals.",
        "",
        "| rung | method | annealed | constant | P(annealed > constant) |",
        "|---|---|---|---|---|",
    ]
    verdict = lambda p: "holds" if p[1] > 0.5 else "reversed" if p[2] < 0.5 else "undecided"
    res, kept = {}, {}
    for j, m in enumerate(ANNEAL_METHODS):
        complete = True
        worse = False
        for k, rung in enumerate(ANNEAL_RUNGS):
            a = runs.get((rung, m), {})
            c = const.get((rung, m), {})
            seeds = sorted(set(a) & set(c))
            x = [a[s]["mean"]["success_rate"] for s in seeds]
            y = [c[s]["mean"]["success_rate"] for s in seeds]
            if len(seeds) < 3:
                complete = False
                md.append(f"| `{rung}` | {LABELS[m]} | {len(a)} of 3 seeds run | | |")
                continue
            p = stats.poi_interval([x], [y], SALT + 6000 + 10 * k + j)
            v = verdict(p)
            worse |= v == "reversed"
            cell = {"seeds": seeds, "annealed": x, "constant": y, "p_better": p, "verdict": v,
                    "iqm_annealed": stats.iqm_interval([x], SALT + 6100 + 10 * k + j),
                    "iqm_constant": stats.iqm_interval([y], SALT + 6200 + 10 * k + j)}
            res.setdefault(rung, {})[m] = cell
            md.append(f"| `{rung}` | {LABELS[m]} | {iv(cell['iqm_annealed'])} | {iv(cell['iqm_constant'])} | {iv(p)} ({v}) |")
        spl = None
        a, c = runs.get(("b", m), {}), const.get(("b", m), {})
        seeds = sorted(set(a) & set(c))
        if len(seeds) >= 3:
            x = [a[s]["mean"].get("spl", 0.0) for s in seeds]
            y = [c[s]["mean"].get("spl", 0.0) for s in seeds]
            p = stats.poi_interval([x], [y], SALT + 6300 + j)
            spl = {"annealed": x, "constant": y, "p_better": p, "verdict": verdict(p),
                   "iqm_annealed": stats.iqm_interval([x], SALT + 6400 + j),
                   "iqm_constant": stats.iqm_interval([y], SALT + 6500 + j)}
            res.setdefault("b", {}).setdefault(m, {})["spl"] = spl
            md.append(f"| `b`, SPL | {LABELS[m]} | {iv(spl['iqm_annealed'])} | {iv(spl['iqm_constant'])} | {iv(p)} ({spl['verdict']}) |")
        if complete and spl is not None:
            kept[m] = spl["verdict"] == "holds" and not worse
    if kept:
        said = "; ".join(f"{LABELS[m]}: **{'kept' if k else 'not kept'}**" for m, k in kept.items())
        md += ["", f"By the rule fixed before the runs (SPL in `b` better, success worse on none of the three rungs), per method: {said}.", ""]
    else:
        md += ["", "Not every cell has its three seeds yet: no decision.", ""]
    out["novelty_anneal"] = {"cells": res, "kept": kept}


GOAL_SPACE = {"b3d": 0.70, "city3d": 0.50}
# The committed aids' arms (name, folder): what a bare `python -m bench.strong.strong` reads.
DEFAULT_AIDS = [("novelty", "docs/results/aids-novelty"), ("novelty-memoryless", "docs/results/aids-novelty-ppo")]


def _space_runs_missing(recs):
    """The runs of bench/strong/space.py's design without a result file."""
    from . import space  # the design lives there

    done = {(r["arm"], r["world"], r["seed"]) for r in recs}
    return [f"{a}-{w}-s{x}" for a, w, x in space.runs() if (a, w, x) not in done]


def section_space(space_dir, md, out):
    md += ["## Free altitude", ""]
    recs = [load(p) for p in sorted(glob.glob(os.path.join(space_dir, "*.json")))]
    if not recs:
        md += ["Not run yet (`python -m bench.strong.space run`, its design in that file).", ""]
        return
    md += [
        "`bench/strong/space.py` (design fixed in that file before its runs): success IQM over seeds with 95% intervals on 100 held-out episodes per seed.",
        "",
        "| arm | world | seeds | mean action | sampled |",
        "|---|---|---|---|---|",
    ]
    cells = {}
    for r in recs:
        cells.setdefault((r["arm"], r["world"]), []).append(r)
    res = {}
    for k, ((arm, world), rs) in enumerate(sorted(cells.items())):
        rs.sort(key=lambda r: r["seed"])
        m = stats.iqm_interval([[r["mean"]["success_rate"] for r in rs]], SALT + 100 + 2 * k)
        sa = stats.iqm_interval([[r["sampled"]["success_rate"] for r in rs]], SALT + 101 + 2 * k)
        md.append(f"| {arm} | `{world}` | {len(rs)} | {iv(m)} | {iv(sa)} |")
        res.setdefault(world, {})[arm] = {"mean_action": m, "sampled": sa, "runs": rs}
    missing = _space_runs_missing(recs)
    if missing:
        md += ["", f"Not run yet ({len(missing)} of the design's runs): " + ", ".join(f"`{m}`" for m in missing) + "; the best arm below is the best of what ran."]
    md += ["", "| goal | best arm | met |", "|---|---|---|"]
    for world, want in GOAL_SPACE.items():
        if world not in res:
            md.append(f"| `{world}` >= {want} | not run | - |")
            continue
        arm, v = max(res[world].items(), key=lambda kv: kv[1]["mean_action"][0])
        md.append(f"| `{world}` >= {want} | {arm} {iv(v['mean_action'])} | {'yes' if v['mean_action'][0] >= want else 'no'} |")
    md.append("")
    out["free_altitude"] = res


def section_compute(search, study, aids, space_dir, md, out, novelty_dir=None, anneal_dir=None):
    """The compute each part cost, summed over runs (one core per run)."""
    hours = lambda sec: f"{sec / 3600:.1f} h"
    rows = []
    tests = [float(t["train_seconds"]) for m in search["methods"].values() for t in m.get("test", [])]
    rows.append(("the search's test runs (the trials: docs/results/SEARCH.md)", sum(tests), len(tests)))
    if study is not None:
        rows.append(("the study under the recipe", study.get("compute_seconds") or 0.0, len(study["runs"])))
    for name, a in aids.items():
        rows.append((f"the aid `{name}`", a.get("compute_seconds") or 0.0, len(a["runs"])))
    nov = [load(p)["seconds"] for p in sorted(glob.glob(os.path.join(novelty_dir or "", "runs", "*", "*", "timing.json")) if novelty_dir else [])]
    if nov:
        whole = len(nov) >= 84
        rows.append((f"the study under `strong-novelty`{'' if whole else ' so far'} (27 of its runs are the aids' above)", sum(nov), len(nov)))
    ann = [load(p)["seconds"] for p in sorted(glob.glob(os.path.join(anneal_dir or "", "runs", "*", "*", "timing.json")) if anneal_dir else [])]
    if ann:
        # Two methods x three rungs x three seeds.
        rows.append((f"the annealed novelty bonus's ablation{'' if len(ann) >= 18 else ' so far'}", sum(ann), len(ann)))
    sp = [load(p) for p in sorted(glob.glob(os.path.join(space_dir, "*.json")))]
    if sp:
        rows.append(("free altitude (each run's last invocation only: resumed runs are undercounted)", sum(r.get("seconds_this_invocation", 0.0) for r in sp), len(sp)))
    md += ["## Compute", "", "Summed over runs, each on one core of the 2-core machine (two at a time):", "", "| part | runs | core-hours |", "|---|---|---|"]
    for what, sec, n in rows:
        md.append(f"| {what} | {n} | {hours(sec)} |")
    md.append("")
    out["compute_seconds"] = {w: sec for w, sec, _ in rows}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--parity", default=repo_path("docs/results/parity"))
    p.add_argument("--search", default=repo_path("docs/results/SEARCH.json"))
    p.add_argument("--study", default=repo_path("docs/results/strong-study"))
    p.add_argument("--aid", action="append", default=[], help="NAME=DIR of an aid's ablation arm (default: the committed arms, DEFAULT_AIDS)")
    p.add_argument("--space", default=repo_path("docs/results/strong-space"))
    p.add_argument("--novelty-study", default=repo_path("docs/results/novelty-study"), help="the per-run files of the study under `strong-novelty`")
    p.add_argument("--anneal", default=repo_path("docs/results/novelty-anneal"), help="the per-run files of the annealed bonus's ablation")
    p.add_argument("--notes", default=repo_path("docs/results/strong_notes.md"))
    p.add_argument("--md", default=repo_path("docs/results/STRONG.md"))
    p.add_argument("--json", default=repo_path("docs/results/STRONG.json"))
    a = p.parse_args(argv)
    if not a.aid:
        a.aid = [f"{n}={repo_path(d)}" for n, d in DEFAULT_AIDS if os.path.exists(repo_path(d, "study.json"))]
    sj = os.path.join(a.study, "study.json")
    study = load(sj) if os.path.exists(sj) else None
    aids = {}
    for spec in a.aid:
        name, _, d = spec.partition("=")
        aids[name] = load(os.path.join(d, "study.json"))
    commit = commit_note(a.study)
    md = [
        "# Pilots that search: the strong recipe",
        "",
        "Generated by `python -m bench.strong.strong` from the committed results of each part; do not edit by hand.",
        f"The study's binary was built from commit `{commit}`." if commit is not None else "",
        "",
    ]
    out: dict = {}
    section_goals(study, md, out)
    section_sb3(study, a.parity, md, out)
    section_search(load(a.search), md, out)
    section_study(study, md, out)
    section_aids(aids, md, out)
    section_under_aid([spec.partition("=")[2] for spec in a.aid], md, out)
    section_novelty_study(a.novelty_study, a.parity, md, out)
    section_anneal(a.anneal, a.novelty_study, md, out)
    section_space(a.space, md, out)
    section_compute(load(a.search), study, aids, a.space, md, out, a.novelty_study, a.anneal)
    if os.path.exists(a.notes):
        md += ["## Reading", "", read_text(a.notes).rstrip(), ""]
    write_text(a.md, "\n".join(md) + "\n")
    write_json(a.json, out, indent=2, newline=True)
    print(f"wrote {a.md} and {a.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
