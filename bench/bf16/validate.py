"""Is the bf16 path (``ppo.precision = "bf16"``, issue 22) safe to recommend? RE-PPO with
the paper's settings in Scenarios A and B, 10 seeds each, trained once in f32 and once
in bf16 by the same binary, every final model flown on the same 100 held-out episodes
with the mean action. The design below is fixed before any of its runs.

    python bench/bf16/validate.py run --bin BINARY --work DIR [--jobs 2] [--commit SHA]
    python bench/bf16/validate.py report [--md docs/results/BF16.md]
    python bench/bf16/validate.py design

``run`` trains every run not yet finished (resuming interrupted ones), and writes one JSON
per run into ``--out`` (default docs/results/bf16): its evaluation, the arithmetic the
run reports (``report.md``), its wall time, config and commit. Run folders live under
``--work`` (outside the repository). Stop it at any time; rerunning continues.
``report`` writes the comparison (IQM with 95% stratified-bootstrap intervals, the
project's ``reppo_lab::rliable`` through ``reppo._reppo``) and applies the rule.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import glob
import json
import os
import subprocess
import sys
import time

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
REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
OUT = os.path.join(REPO, "docs", "results", "bf16")
SALT = 2212


def runs():
    return [(p, w, s) for w in DESIGN["worlds"] for s in DESIGN["seeds"] for p in DESIGN["precisions"]]


def name(p, w, s):
    return f"{p}-{w}-s{s}"


def _reppo(binary, *args):
    r = subprocess.run([binary, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"reppo {' '.join(args)} failed:\n{r.stderr}")
    return r.stdout


def one(binary, work, out, p, w, s, commit, steps=None, episodes=100):
    n = name(p, w, s)
    result = os.path.join(out, f"{n}.json")
    if os.path.exists(result):
        return f"{n}: done before"
    d = os.path.join(work, n)
    t0 = time.time()
    if not os.path.exists(os.path.join(d, "eval.json")):
        if os.path.exists(os.path.join(d, "config.toml")):
            _reppo(binary, "train", "--resume", d, "--quiet", "--threads", str(DESIGN["threads"]))
        else:
            _reppo(
                binary, "train", "--method", DESIGN["method"], "--scenario", w, "--seed", str(s),
                "--eval-seed", str(1000 + s), "--eval-episodes", str(episodes), "--precision", p,
                "--threads", str(DESIGN["threads"]), "--out", d, "--quiet",
                *(["--steps", str(steps)] if steps else []),
            )
    e = json.load(open(os.path.join(d, "eval.json")))
    report = open(os.path.join(d, "report.md")).read()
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
        "eval": {k: e[k] for k in ("episodes", "success_rate", "collision_rate", "timeout_rate", "mean_length")},
        "seconds_this_invocation": time.time() - t0,
        "config": open(os.path.join(d, "config.toml")).read(),
    }
    os.makedirs(out, exist_ok=True)
    tmp = result + ".tmp"
    with open(tmp, "w") as f:
        json.dump(rec, f, indent=1, sort_keys=True)
    os.replace(tmp, result)
    return f"{n}: success {e['success_rate']:.2f}"


def load(out):
    recs = [json.load(open(p)) for p in sorted(glob.glob(os.path.join(out, "*.json")))]
    return [r for r in recs if r.get("design_version") == DESIGN["version"]]


def summary(recs):
    """Per world: each precision's success per seed, its IQM interval, the difference and
    whether the rule holds; `None` for a world whose runs are not all there."""
    from reppo import _reppo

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
                "iqm": _reppo.stats_iqm_interval([scores], SALT + 10 * k + j) if scores else None,
                "mean_seconds": sum(secs) / len(secs) if secs else None,
                "arithmetic": sorted({r["arithmetic"] for r in rs}),
            }
        complete = all(cell[p]["seeds"] == DESIGN["seeds"] for p in DESIGN["precisions"])
        if complete:
            diff = cell["bf16"]["iqm"][0] - cell["f32"]["iqm"][0]
            cell["iqm_difference"] = diff
            cell["p_bf16_better"] = _reppo.stats_poi([cell["bf16"]["success"]], [cell["f32"]["success"]])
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
        "Generated by `python bench/bf16/validate.py report` from the per-run files in "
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
    ap = argparse.ArgumentParser(prog="bench/bf16/validate.py", description=__doc__.split("\n\n")[0])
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
    rep.add_argument("--md", default=os.path.join(REPO, "docs", "results", "BF16.md"))
    rep.add_argument("--json", default=os.path.join(REPO, "docs", "results", "BF16.json"))
    sub.add_parser("design", help="print the design")
    a = ap.parse_args(argv)
    if a.cmd == "design":
        print(json.dumps(DESIGN, indent=2))
        return 0
    if a.cmd == "report":
        recs = load(a.out)
        if not recs:
            print(f"no per-run files in {a.out}", file=sys.stderr)
            return 1
        s = summary(recs)
        commits = sorted({str(r["commit"]) for r in recs})
        for path, text in ((a.md, markdown(s, commits)), (a.json, json.dumps(s, indent=1, sort_keys=True) + "\n")):
            tmp = path + ".tmp"
            with open(tmp, "w") as f:
                f.write(text)
            os.replace(tmp, path)
        print(markdown(s, commits))
        return 0
    todo = runs()
    if a.only:
        want = set(a.only.split(","))
        todo = [t for t in todo if name(*t) in want]
    print(f"{len(todo)} runs, {a.jobs} at a time", flush=True)
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        futs = [ex.submit(one, a.bin, a.work, a.out, *t, a.commit, a.steps, a.episodes) for t in todo]
        for f in cf.as_completed(futs):
            print(f.result(), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
