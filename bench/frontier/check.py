"""A check of the frontier explorer's version 2 on episodes neither version had flown.

Version 2 of the pilot (commit 8c47a98: a blind scan is not mapped and the pilot backs out
the way it came; a search that finds nothing may cross the margin near the UAV) was
written after looking at version 1's failures on the design's held-out seed 1 (scene-forest,
FRONTIER.md). So seed 1 no longer holds out version 2; this check flies both versions on
seed 2, which neither had flown, in every world of the design, 100 episodes each. (A first
cut of version 2, 38af911, was flown here once: 0.98 in scene-forest with 2 collisions,
every world at or above 0.96. A code review then made its blind test tolerate dropout and
distance noise and kept the escape off the world's outermost cells; those changes were not
made for seed 2's episodes, which are re-flown by the final version.)

    python -m bench.frontier.check run --bin BINARY_V2 --before BINARY_V1 [--jobs 2]
    python -m bench.frontier.check report

Per-run files go to docs/results/frontier/seed-2/ (the design's summary format); CHECK.md
is written from them alone.
"""

from __future__ import annotations

import argparse
import os
import tempfile

from bench.common import load_json, repo_path, reppo, run_parallel, write_json, write_text
from bench.frontier import frontier

SEED = 2
VERSIONS = ["v1", "v2"]
OUT = repo_path("docs", "results", "frontier", "seed-2")


def path(world, version):
    return os.path.join(OUT, f"{world}__frontier-{version}.json")


def fly(binary, world, kind, value, version, work):
    p = path(world, version)
    if os.path.exists(p):
        return f"{world} {version}: done"
    tmp = os.path.join(work, f"{world}__{version}.eval.json")
    reppo(binary, "eval", "--policy", "frontier", *frontier.world_args(world, kind, value, work),
          "--episodes", str(frontier.DESIGN["eval"]["episodes"]), "--seed", str(SEED), "--out", tmp)
    e = load_json(tmp)
    write_json(p, {"world": world, "pilot": f"frontier-{version}", **frontier.summary(e)}, newline=True)
    return f"{world} {version}: success {e['success_rate']:.2f} SPL {e['spl']:.3f}"


def report(out=OUT):
    """Writes CHECK.md into ``out`` (default: beside the per-run files, which it reads)."""
    lines = [
        "# The frontier explorer, versions 1 and 2, on seed 2",
        "",
        "Made by `python -m bench.frontier.check report` (module docs: why this check). 100 episodes",
        f"per world of seed {SEED}, which neither version had flown; success with a 95% bootstrap interval.",
        "",
        "| world | v1 | SPL | v1's failures | v2 | SPL | v2's failures |",
        "|---|---|---|---|---|---|---|",
    ]
    low = {v: [] for v in VERSIONS}
    for world, _, _ in frontier.worlds():
        cells = []
        for v in VERSIONS:
            if not os.path.exists(path(world, v)):
                cells += ["(not run)", "", ""]
                continue
            r = load_json(path(world, v))
            if r["success_rate"] < frontier.DESIGN["goals"]["frontier_success_every_planar_world"]:
                low[v].append(world)
            cells += [frontier._cell(r), f"{r['spl']:.2f}",
                      f"{r['collision_rate']:.2f} collisions, {r['timeout_rate']:.2f} timeouts"]
        lines.append(f"| {world} | " + " | ".join(cells) + " |")
    lines += [""] + [f"- Below 0.95 with {v}: {', '.join(low[v]) or 'none'}." for v in VERSIONS]
    write_text(os.path.join(out, "CHECK.md"), "\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--bin", required=True, help="version 2's binary")
    r.add_argument("--before", required=True, help="version 1's binary")
    r.add_argument("--work", default=os.path.join(tempfile.gettempdir(), "reppo-frontier-check"))
    r.add_argument("--jobs", type=int, default=2)
    sub.add_parser("report")
    args = ap.parse_args()
    if args.cmd == "report":
        return report()
    os.makedirs(args.work, exist_ok=True)
    bins = {"v1": args.before, "v2": args.bin}
    todo = [(w, k, v, ver) for (w, k, v) in frontier.worlds() for ver in VERSIONS]
    run_parallel([lambda t=t: fly(bins[t[3]], *t, args.work) for t in todo], args.jobs)


if __name__ == "__main__":
    main()
