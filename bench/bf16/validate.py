"""Is the bf16 path (``ppo.precision = "bf16"``, issue 22) safe to recommend? RE-PPO with
the paper's settings in Scenarios A and B, 10 seeds each, trained once in f32 and once
in bf16 by the same binary, every final model flown on the same 100 held-out episodes
with the mean action. The design below is fixed before any of its runs.

    python -m bench.bf16.validate run --bin BINARY --work DIR [--jobs 2] [--commit SHA]
    python -m bench.bf16.validate report [--md docs/results/BF16.md]
    python -m bench.bf16.validate design

``run`` trains every run not yet finished (resuming interrupted ones), and writes one JSON
per run into ``--out`` (default docs/results/bf16): its evaluation, the arithmetic the
run reports (``report.md``), its wall time, config and commit. Run folders live under
``--work`` (outside the repository). Stop it at any time; rerunning continues.
``report`` writes the comparison (IQM with 95% stratified-bootstrap intervals, the
project's ``reppo_lab::rliable`` through ``reppo.stats``) and applies the rule.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys
import time

from bench.common import load_json, rates, read_text, repo_path, run_parallel, selected, train_run, write_json, write_text

DESIGN = {
    "version": 1,
    "method": "re-ppo",
    "settings": "the paper's (the defaults of `reppo train`), the paper's budgets",
    "worlds": ["a", "b"],
    "seeds": list(range(1, 11)),
    "precisions": ["f32", "bf16"],
    "threads": 1,
    "eval": {"episodes": 100, "seed": "1000 + the training seed", "actions": "mean"},
    "rule": "recommend bf16 when, in both worlds, the success IQM of the bf16 runs is within "
    "0.05 of the f32 runs' (point estimates; the intervals are reported beside them)",
}
OUT = repo_path("docs", "results", "bf16")
SALT = 2212


def runs():
    return [(p, w, s) for w in DESIGN["worlds"] for s in DESIGN["seeds"] for p in DESIGN["precisions"]]


def name(p, w, s):
    return f"{p}-{w}-s{s}"


def one(binary, work, out, p, w, s, commit, steps=None, episodes=100):
    n = name(p, w, s)
    result = os.path.join(out, f"{n}.json")
    if os.path.exists(result):
        return f"{n}: done before"
    d = os.path.join(work, n)
    t0 = time.time()
    threads = ["--threads", str(DESIGN["threads"])]
    train_run(
        binary, d,
        ["--method", DESIGN["method"], "--scenario", w, "--seed", str(s), "--eval-seed", str(1000 + s),
         "--eval-episodes", str(episodes), "--precision", p, *threads, *(["--steps", str(steps)] if steps else [])],
        resume_args=threads,
    )
    e = load_json(os.path.join(d, "eval.json"))
    report = read_text(os.path.join(d, "report.md"))
    arithmetic = "f32"
    for line in report.splitlines():
        if line.startswith("Precision:"):
            arithmetic = line
    rec = {
        "precision": p,
        "world": w,
        "seed": s,
        "design_version": DESIGN["version"],
        "commit": commit,
        "eval_seed": 1000 + s,
        "arithmetic": arithmetic,
        "eval": rates(e),
        "seconds_this_invocation": time.time() - t0,
        "config": read_text(os.path.join(d, "config.toml")),
    }
    write_json(result, rec)
    return f"{n}: success {e['success_rate']:.2f}"


def design_records(out):
    """The result files under ``out`` of this design's version."""
    recs = [load_json(p) for p in sorted(glob.glob(os.path.join(out, "*.json")))]
    return [r for r in recs if r.get("design_version") == DESIGN["version"]]


def summary(recs):
    """Per world: each precision's success per seed, its IQM interval, the difference and
    whether the rule holds; `None` for a world whose runs are not all there."""
    from reppo import stats

    res = {}
    for k, w in enumerate(DESIGN["worlds"]):
        cell = {}
        for j, p in enumerate(DESIGN["precisions"]):
            rs = sorted((r for r in recs if r["world"] == w and r["precision"] == p), key=lambda r: r["seed"])
            scores = [r["eval"]["success_rate"] for r in rs]
            secs = [r["seconds_this_invocation"] for r in rs]
            cell[p] = {
                "seeds": [r["seed"] for r in rs],
                "success": scores,
                "iqm": stats.iqm_interval([scores], SALT + 10 * k + j) if scores else None,
                "mean_seconds": sum(secs) / len(secs) if secs else None,
                "arithmetic": sorted({r["arithmetic"] for r in rs}),
            }
        complete = all(cell[p]["seeds"] == DESIGN["seeds"] for p in DESIGN["precisions"])
        if complete:
            diff = cell["bf16"]["iqm"][0] - cell["f32"]["iqm"][0]
            cell["iqm_difference"] = diff
            cell["p_bf16_better"] = stats.probability_of_improvement([cell["bf16"]["success"]], [cell["f32"]["success"]])
            cell["within_rule"] = abs(diff) <= 0.05
        cell["complete"] = complete
        res[w] = cell
    done = all(res[w]["complete"] for w in DESIGN["worlds"])
    verdict = None if not done else all(res[w]["within_rule"] for w in DESIGN["worlds"])
    return {"design": DESIGN, "worlds": res, "recommended": verdict}


def markdown(s, commits):
    iv = lambda t: "n/a" if t is None else f"{t[0]:.2f} [{t[1]:.2f}, {t[2]:.2f}]"
    lines = [
        "# bf16 against f32: RE-PPO with the paper's settings (issue 22)",
        "",
        "Generated by `python -m bench.bf16.validate report` from the per-run files in "
        "`docs/results/bf16/` (binary of commit " + ", ".join(commits) + "). Design, fixed before "
        "the runs: " + DESIGN["settings"] + "; worlds " + ", ".join(DESIGN["worlds"]) + f"; seeds "
        f"{DESIGN['seeds'][0]}-{DESIGN['seeds'][-1]}; {DESIGN['eval']['episodes']} held-out episodes "
        "per model (seed 1000 + the training seed), mean action; one thread per run. Rule: "
        + DESIGN["rule"] + ".",
        "",
        "| world | f32 success IQM | bf16 success IQM | bf16 - f32 | P(bf16 > f32) | within 0.05 | s per run f32 / bf16 |",
        "|---|---|---|---|---|---|---|",
    ]
    for w, c in s["worlds"].items():
        f, b = c["f32"], c["bf16"]
        secs = "n/a" if f["mean_seconds"] is None or b["mean_seconds"] is None else f"{f['mean_seconds']:.0f} / {b['mean_seconds']:.0f}"
        if c["complete"]:
            lines.append(
                f"| {w} | {iv(f['iqm'])} | {iv(b['iqm'])} | {c['iqm_difference']:+.2f} | {c['p_bf16_better']:.2f} | "
                f"{'yes' if c['within_rule'] else 'no'} | {secs} |"
            )
        else:
            lines.append(f"| {w} | {iv(f['iqm'])} ({len(f['seeds'])} runs) | {iv(b['iqm'])} ({len(b['seeds'])} runs) | missing runs | | | {secs} |")
    lines.append("")
    v = s["recommended"]
    lines.append(
        "Verdict: "
        + ("not decided (runs missing)." if v is None else "**recommended** (within the rule in both worlds)." if v else "**not recommended** (outside the rule).")
    )
    arith = sorted({a for c in s["worlds"].values() for a in c["bf16"]["arithmetic"]})
    lines += ["", "What the bf16 runs report they ran: " + "; ".join(f'"{a}"' for a in arith)]
    lines += ["", "Per-run success (seeds in order):", ""]
    for w, c in s["worlds"].items():
        for p in DESIGN["precisions"]:
            lines.append(f"- {w}, {p}: " + ", ".join(f"{x:.2f}" for x in c[p]["success"]))
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m bench.bf16.validate", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="train and evaluate every run not yet done")
    r.add_argument("--bin", required=True, help="a copy of the reppo binary")
    r.add_argument("--work", required=True, help="folder for the run folders (outside the repository)")
    r.add_argument("--out", default=OUT)
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--commit", help="the commit the binary was built from")
    r.add_argument("--only", help="comma-separated run names (PRECISION-WORLD-sSEED)")
    r.add_argument("--steps", type=int, help=argparse.SUPPRESS)
    r.add_argument("--episodes", type=int, default=100, help=argparse.SUPPRESS)
    rep = sub.add_parser("report", help="the comparison and the verdict")
    rep.add_argument("--out", default=OUT, help="the per-run files")
    rep.add_argument("--md", default=repo_path("docs", "results", "BF16.md"))
    rep.add_argument("--json", default=repo_path("docs", "results", "BF16.json"))
    sub.add_parser("design", help="print the design")
    a = ap.parse_args(argv)
    if a.cmd == "design":
        print(json.dumps(DESIGN, indent=2))
        return 0
    if a.cmd == "report":
        recs = design_records(a.out)
        if not recs:
            print(f"no per-run files in {a.out}", file=sys.stderr)
            return 1
        s = summary(recs)
        commits = sorted({str(r["commit"]) for r in recs})
        write_text(a.md, markdown(s, commits))
        write_json(a.json, s, newline=True)
        print(markdown(s, commits))
        return 0
    todo = selected(runs(), a.only, name)
    print(f"{len(todo)} runs, {a.jobs} at a time", flush=True)
    run_parallel([lambda t=t: one(a.bin, a.work, a.out, *t, a.commit, a.steps, a.episodes) for t in todo], a.jobs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
