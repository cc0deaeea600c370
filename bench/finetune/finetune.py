"""Fine-tuning a B pilot in a user's scene (``reppo train --init-from``): does a pilot
trained in Scenario B, trained on in a scene it never saw, beat the same learner trained
in that scene from scratch with the same budget, and the pilot flown there zero-shot?

The design below is fixed before any of its runs (2026-12-21). The learner is memoryless
PPO under ``recipes/aids/strong-ppo-novelty.toml`` (the best memoryless method of the
study under the kept aid; cheap enough for 3 seeds x 4 scenes x 2 budgets x 2 arms here).
Nothing is tuned: the recipe is the committed one, the scenes are the committed examples,
and every number is on held-out episodes (evaluation seed 1000 + the training seed).

    python -m bench.finetune.finetune run --bin BINARY --work DIR [--jobs 2] [--commit SHA]
    python -m bench.finetune.finetune report        # docs/results/finetune/FINETUNE.md
    python -m bench.finetune.finetune design

``run`` trains (or resumes) every run not yet finished and writes one JSON per result
into ``--out`` (default docs/results/finetune/): each source pilot (1.5M steps in B), the
source flown zero-shot in each scene, the `reactive` rule in each scene, and each
fine-tuned and scratch run (mean and sampled actions). Run folders live under ``--work``
(outside the repository). Stop it at any time; rerunning continues.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys
import time

from bench.common import load_json, rates, read_text, repo_path, reppo, run_parallel, train_run, write_json, write_text

DESIGN = {
    "version": 1,
    "method": "ppo",
    "recipe": "recipes/aids/strong-ppo-novelty.toml",
    "rewards": "ASN",
    "seeds": [1, 2, 3],
    "source": {"scenario": "b", "steps": 1_500_000},
    "scenes": ["maze", "forest", "footprints", "grove"],
    "budgets": [300_000, 1_500_000],
    # finetune: the network of the source of the same seed (init_from), then `budget`
    # steps in the scene; scratch: the seed's own initialisation, the same steps there.
    "arms": ["finetune", "scratch"],
    "eval": {"episodes": 100, "seed": "1000 + the training seed", "actions": ["mean", "sampled"]},
    # Per scene and budget: fine-tuning "helps" where the interval of
    # P(finetune > scratch) on success (mean action) lies above 0.5, "hurts" where below.
    "rule": "P(finetune > scratch) interval above 0.5",
}


def scene_file(scene: str) -> str:
    return repo_path("examples", "scenes", f"{scene}.toml")


def jobs():
    """Every result of the design, in an order that trains each source before its users."""
    out = [("source", None, None, s) for s in DESIGN["seeds"]]
    for sc in DESIGN["scenes"]:
        for s in DESIGN["seeds"]:
            out.append(("reactive", sc, None, s))
    for b in DESIGN["budgets"]:
        for sc in DESIGN["scenes"]:
            for arm in DESIGN["arms"]:
                for s in DESIGN["seeds"]:
                    out.append((arm, sc, b, s))
    return out


def name(kind, scene, budget, seed) -> str:
    if kind == "source":
        return f"source-b-s{seed}"
    if kind in ("reactive", "zero-shot"):
        return f"{kind}-{scene}-s{seed}"
    return f"{kind}-{scene}-{budget // 1000}k-s{seed}"


def one(binary, work, out, kind, scene, budget, seed, commit, steps=None, episodes=100) -> str:
    n = name(kind, scene, budget, seed)
    result = os.path.join(out, f"{n}.json")
    if os.path.exists(result):
        return f"{n}: done before"
    t0 = time.time()
    ev = ["--episodes", str(episodes), "--seed", str(1000 + seed)]
    rec = {"kind": kind, "scene": scene, "budget": budget, "seed": seed, "design_version": DESIGN["version"],
           "commit": commit, "eval_seed": 1000 + seed}
    common = ["--recipe", repo_path(DESIGN["recipe"]), "--method", DESIGN["method"],
              "--rewards", DESIGN["rewards"], "--seed", str(seed), "--eval-seed", str(1000 + seed),
              "--eval-episodes", str(episodes)]
    src = os.path.join(work, name("source", None, None, seed))
    if kind == "reactive":
        path = os.path.join(work, f"{n}.json")
        reppo(binary, "eval", "--policy", "reactive", "--scene", scene_file(scene), *ev, "--out", path)
        rec["mean"] = rates(load_json(path), "spl")
    else:
        if kind == "source":
            d = src
            s = steps or DESIGN["source"]["steps"]
            train_run(binary, d, [*common, "--scenario", DESIGN["source"]["scenario"], "--steps", str(s)])
        else:
            d = os.path.join(work, n)
            s = str(steps or budget)
            init = ["--init-from", src] if kind == "finetune" else []
            train_run(binary, d, [*common, "--scene", scene_file(scene), "--steps", s, *init])
        sampled = os.path.join(d, "eval_sampled.json")
        if not os.path.exists(sampled):
            reppo(binary, "eval", "--run", d, *ev, "--stochastic", "--out", sampled)
        rec["mean"] = rates(load_json(os.path.join(d, "eval.json")), "spl")
        rec["sampled"] = rates(load_json(sampled), "spl")
        rec["config"] = read_text(os.path.join(d, "config.toml"))
        if kind == "source":
            # The source flown zero-shot in every scene (the same held-out episodes).
            rec["zero_shot"] = {}
            for sc in DESIGN["scenes"]:
                path = os.path.join(work, f"{name('zero-shot', sc, None, seed)}.json")
                if not os.path.exists(path):
                    reppo(binary, "eval", "--run", d, "--scene", scene_file(sc), *ev, "--out", path)
                rec["zero_shot"][sc] = rates(load_json(path), "spl")
    rec["seconds_this_invocation"] = time.time() - t0
    write_json(result, rec)
    return f"{n}: success {rec['mean']['success_rate']:.2f} (mean)"


def run(a) -> int:
    todo = jobs()
    if a.only:
        want = set(a.only.split(","))
        # A fine-tuned run needs its source.
        want |= {name("source", None, None, t[3]) for t in todo if t[0] == "finetune" and name(*t) in want}
        todo = [t for t in todo if name(*t) in want]
    print(f"{len(todo)} results, {a.jobs} at a time", flush=True)
    # Sources first (the fine-tuned runs start from them), then the rest.
    for group in ([t for t in todo if t[0] == "source"], [t for t in todo if t[0] != "source"]):
        run_parallel([lambda t=t: one(a.bin, a.work, a.out, *t, a.commit, a.steps, a.episodes) for t in group], a.jobs)
    return 0


def report(out: str, md_path: str) -> int:
    from reppo import stats

    recs = {os.path.basename(p)[:-5]: load_json(p) for p in sorted(glob.glob(os.path.join(out, "*.json")))}
    # `notes.md` in the folder (hand-written, after the results) is appended as the reading.
    seeds = DESIGN["seeds"]
    iv = lambda t: f"{t[0]:.2f} [{t[1]:.2f}, {t[2]:.2f}]"
    md = [
        "# Fine-tuning a B pilot in a user's scene",
        "",
        "Generated by `python -m bench.finetune.finetune report` from the per-run files in this folder "
        "(design: `DESIGN` in bench/finetune/finetune.py, fixed before the runs). "
        f"{DESIGN['method'].upper()} under `{DESIGN['recipe']}`: the source pilots trained {DESIGN['source']['steps']:,} steps in B "
        "(seeds 1-3); *finetune* starts from the source of its seed (`reppo train --init-from`), *scratch* from its seed's "
        "initialisation, both for the budget's steps in the scene; *zero-shot* is the source flown there. Success on 100 "
        "held-out episodes per seed (evaluation seed 1000 + seed), mean action; IQM over seeds with 95% intervals; "
        "`P(finetune > scratch)` is the probability of improvement with its 95% interval (rliable's, through `reppo.stats`).",
        "",
    ]
    missing = [name(*t) for t in jobs() if name(*t) not in recs]
    if missing:
        md += [f"Not run yet ({len(missing)} of {len(jobs())} results): " + ", ".join(f"`{m}`" for m in missing[:12])
               + (" ..." if len(missing) > 12 else ""), ""]
    src = [recs.get(name("source", None, None, s)) for s in seeds]
    if all(src):
        md += [f"The sources in B: success IQM {iv(stats.iqm_interval([[r['mean']['success_rate'] for r in src]], 5100))}.", ""]
    md += ["| scene | budget | zero-shot | scratch | finetune | P(finetune > scratch) | verdict | reactive |",
           "|---|---|---|---|---|---|---|---|"]
    salt = 5200
    for sc in DESIGN["scenes"]:
        zs = [r["zero_shot"][sc]["success_rate"] for r in src] if all(src) else None
        ra = [recs.get(name("reactive", sc, None, s)) for s in seeds]
        ra = [r["mean"]["success_rate"] for r in ra] if all(ra) else None
        for b in DESIGN["budgets"]:
            cells = {}
            for arm in DESIGN["arms"]:
                rs = [recs.get(name(arm, sc, b, s)) for s in seeds]
                cells[arm] = [r["mean"]["success_rate"] for r in rs] if all(rs) else None
            salt += 10
            f = lambda x, k: iv(stats.iqm_interval([x], salt + k)) if x else "not run"
            verdict, poi = "-", "-"
            if cells["finetune"] and cells["scratch"]:
                p = stats.poi_interval([cells["finetune"]], [cells["scratch"]], salt + 5)
                poi = iv(p)
                verdict = "helps" if p[1] > 0.5 else ("hurts" if p[2] < 0.5 else "undecided")
            md.append(f"| {sc} | {b // 1000}k | {f(zs, 1)} | {f(cells['scratch'], 2)} | {f(cells['finetune'], 3)} | {poi} | {verdict} | {f(ra, 4)} |")
    md.append("")
    notes = os.path.join(out, "notes.md")
    if os.path.exists(notes):
        md += ["## Reading", "", read_text(notes).strip(), ""]
    write_text(md_path, "\n".join(md))
    print(f"wrote {md_path}")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.finetune.finetune", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="train and evaluate every result not yet done")
    r.add_argument("--bin", required=True, help="a copy of the reppo binary")
    r.add_argument("--work", required=True, help="folder for the run folders (outside the repository)")
    r.add_argument("--out", default=repo_path("docs", "results", "finetune"))
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--commit", help="the commit the binary was built from")
    r.add_argument("--only", help="comma-separated result names (e.g. finetune-maze-300k-s1), for a tiny test")
    r.add_argument("--steps", type=int, help=argparse.SUPPRESS)  # tests only: every run this long
    r.add_argument("--episodes", type=int, default=100, help=argparse.SUPPRESS)
    rp = sub.add_parser("report", help="write FINETUNE.md from the per-run files")
    rp.add_argument("--out", default=repo_path("docs", "results", "finetune"))
    rp.add_argument("--md", default=repo_path("docs", "results", "finetune", "FINETUNE.md"))
    sub.add_parser("design", help="print the design")
    a = p.parse_args(argv)
    if a.cmd == "design":
        print(json.dumps(DESIGN, indent=2))
        print(f"{len(jobs())} results")
        return 0
    if a.cmd == "report":
        return report(a.out, a.md)
    return run(a)


if __name__ == "__main__":
    sys.exit(main())
