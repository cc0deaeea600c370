"""Copies what a study's report is made of, minus the checkpoints and logs, from a study
folder into the repository, so that each chunk of a long study commits its per-run result
files (and a lost scratch folder can be checked against them after a rerun: the same
binary and seeds give the same bytes).

    python -m bench.strong.collect SRC DST [--commit SHA]

Copies, for every finished run (its ``DONE`` marker) under ``SRC/runs/``, the files
``eval.json``, ``eval_sampled.json``, ``config.toml`` and ``timing.json``; every baseline
evaluation under ``SRC/baselines/``; and the report (``STUDY.md``, ``study.json``,
``study.toml``, ``wall.json``, the figures). ``--commit`` records the commit the study's
binary was built from in ``DST/COMMIT``. Files already in ``DST`` with other bytes are an
error (a rerun must reproduce them), unless ``--replace`` is given. ``--runs-only`` leaves
the report out (a chunk run in a folder of its own, e.g. one method's, whose report covers
that chunk only).
"""

from __future__ import annotations

import argparse
import os
import sys

from bench.common import add_commit

RUN_FILES = ("eval.json", "eval_sampled.json", "config.toml", "timing.json")
REPORT_FILES = ("STUDY.md", "study.json", "study.toml", "wall.json")


def _copy(src: str, dst: str, replace: bool, report: bool) -> str:
    """Copies one file; returns 'new', 'same' or 'replaced'."""
    data = open(src, "rb").read()
    if os.path.exists(dst):
        if open(dst, "rb").read() == data:
            return "same"
        if not (replace or report):
            raise SystemExit(
                f"{dst} exists with other bytes than {src}: a rerun should reproduce it (--replace to overwrite)"
            )
    os.makedirs(os.path.dirname(dst), exist_ok=True)
    tmp = dst + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, dst)
    return "replaced" if report else "new"


def collect(src: str, dst: str, replace: bool = False, commit: str | None = None, runs_only: bool = False) -> dict:
    counts = {"runs": 0, "new": 0, "same": 0, "replaced": 0}
    runs = os.path.join(src, "runs")
    for cell in sorted(os.listdir(runs)) if os.path.isdir(runs) else []:
        for run in sorted(os.listdir(os.path.join(runs, cell))):
            d = os.path.join(runs, cell, run)
            if not os.path.exists(os.path.join(d, "DONE")):
                continue
            counts["runs"] += 1
            for f in RUN_FILES:
                if os.path.exists(os.path.join(d, f)):
                    counts[_copy(os.path.join(d, f), os.path.join(dst, "runs", cell, run, f), replace, False)] += 1
    base = os.path.join(src, "baselines")
    for root, _, files in os.walk(base):
        for f in sorted(files):
            if f.endswith(".json"):
                rel = os.path.relpath(os.path.join(root, f), src)
                counts[_copy(os.path.join(src, rel), os.path.join(dst, rel), replace, False)] += 1
    for f in [] if runs_only else sorted(os.listdir(src)):
        if f in REPORT_FILES or f.endswith(".png"):
            counts[_copy(os.path.join(src, f), os.path.join(dst, f), replace, True)] += 1
    if commit:
        add_commit(dst, commit)
    return counts


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.strong.collect", description=__doc__.split("\n\n")[0])
    p.add_argument("src")
    p.add_argument("dst")
    p.add_argument("--commit", help="the commit the study's binary was built from")
    p.add_argument("--replace", action="store_true", help="overwrite run files with other bytes")
    p.add_argument("--runs-only", action="store_true", help="copy the runs and baselines, not the report")
    a = p.parse_args(argv)
    c = collect(a.src, a.dst, a.replace, a.commit, a.runs_only)
    print(f"{c['runs']} finished runs; files: {c['new']} new, {c['same']} unchanged, {c['replaced']} report files rewritten")
    return 0


if __name__ == "__main__":
    sys.exit(main())
