"""Regenerates every committed report that is made from committed per-run files alone:
docs/results/BF16.md, FINETUNE.md, GENERALIST.md, GENERALIST-3.md, ROBUSTNESS.md, STRONG.md, PARITY.md, FRONTIER.md
(with the frontier's seed-2 CHECK.md), MEMORY.md, MEMORY-2.md, MEMORY-3.md, TIME.md, ENVELOPE.md, FAST.md, STABILITY.md, GENERALIST-4.md and FLOOR.md
(with their JSON files and PARITY's figure, which needs matplotlib), each by its own
script's ``report`` command.

    python -m bench.reports              # in place (docs/results)
    python -m bench.reports --into DIR   # into DIR/docs/results/..., to compare

The model cards (bench/models/make_models.py) are not here: they fly checkpoints that are
not in the repository.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys

from bench.common import REPO

#: Each report: the files it writes (under the repository's root) and its inputs' folder
#: when the report is written into it.
REPORTS = {
    "bf16": ["docs/results/BF16.md", "docs/results/BF16.json"],
    "finetune": ["docs/results/finetune/FINETUNE.md"],
    "generalist": ["docs/results/generalist/GENERALIST.md", "docs/results/generalist/generalist.json"],
    "generalist-v3": ["docs/results/generalist-v3/GENERALIST-3.md"],
    "robustness": ["docs/results/robustness/ROBUSTNESS.md", "docs/results/robustness/robustness.json"],
    "strong": ["docs/results/STRONG.md", "docs/results/STRONG.json"],
    "parity": ["docs/results/PARITY.md", "docs/results/parity_curves.png"],
    "frontier": ["docs/results/frontier/FRONTIER.md", "docs/results/frontier/frontier.json",
                 "docs/results/frontier/seed-2/CHECK.md"],
    "memory": ["docs/results/memory/MEMORY.md", "docs/results/memory/MEMORY-2.md", "docs/results/memory/MEMORY-3.md",
               "docs/results/memory/MEMORY-4.md"],
    "guided": ["docs/results/generalist-guided/GUIDED.md", "docs/results/generalist-guided/guided.json"],
    "time": ["docs/results/time/TIME.md", "docs/results/time/time_curves.png"],
    "envelope": ["docs/results/space-envelope/ENVELOPE.md"],
    "fast": ["docs/results/fast/FAST.md"],
    "stability": ["docs/results/generalist-guided/stability/STABILITY.md"],
    "generalist-v4": ["docs/results/generalist-v4/GENERALIST-4.md", "docs/results/generalist-v4/floor/FLOOR.md"],
}


def _in(root: str, rel: str) -> str:
    return os.path.join(root, *rel.split("/"))


def _copy_into(root: str, rel: str) -> None:
    """Copies ``rel`` (a file or folder of the repository) to ``root`` unless it is there."""
    src, dst = _in(REPO, rel), _in(root, rel)
    if os.path.abspath(src) == os.path.abspath(dst) or os.path.exists(dst):
        return
    if os.path.isdir(src):
        shutil.copytree(src, dst)
    else:
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        shutil.copyfile(src, dst)


def regenerate(name: str, root: str = REPO) -> list[str]:
    """Writes report ``name`` under ``root`` (the repository's root: in place); returns
    the paths written."""
    from pathlib import Path

    out = lambda rel: _in(root, rel)  # noqa: E731
    if name == "bf16":
        from bench.bf16 import validate

        validate.main(["report", "--md", out("docs/results/BF16.md"), "--json", out("docs/results/BF16.json")])
    elif name == "finetune":
        from bench.finetune import finetune

        finetune.report(_in(REPO, "docs/results/finetune"), out("docs/results/finetune/FINETUNE.md"))
    elif name == "generalist":
        from bench.generalist import generalist, report

        # The report is written into the folder of its per-run files.
        _copy_into(root, "docs/results/generalist")
        report.write_report(out("docs/results/generalist"), generalist.DESIGN)
    elif name == "generalist-v3":
        from bench.generalist import v3

        # It reads the committed per-run files (and MEMORY-3.md's winner) where they are.
        os.makedirs(out("docs/results/generalist-v3"), exist_ok=True)
        v3.report(out("docs/results/generalist-v3"))
    elif name == "robustness":
        from bench.robustness import robustness

        _copy_into(root, "docs/results/robustness")
        robustness.report(out("docs/results/robustness"))
    elif name == "strong":
        from bench.strong import strong

        strong.main(["--md", out("docs/results/STRONG.md"), "--json", out("docs/results/STRONG.json")])
    elif name == "parity":
        from bench.parity import parity, report as parity_report

        # The hand-written reading is read from beside the report.
        _copy_into(root, "docs/results/parity_notes.md")
        parity_report.write_report(Path(_in(REPO, "docs/results/parity")), Path(out("docs/results/PARITY.md")), parity.DESIGN)
    elif name == "frontier":
        from bench.frontier import frontier

        from bench.frontier import check

        _copy_into(root, "docs/results/frontier")
        frontier.report(out("docs/results/frontier"))
        check.report(out("docs/results/frontier/seed-2"))
    elif name == "memory":
        from bench.memory import ablation, dense_fast, round2, round3

        _copy_into(root, "docs/results/memory")
        ablation.report(out("docs/results/memory"))
        round2.report(out("docs/results/memory"))
        round3.report(out("docs/results/memory"))
        dense_fast.report(out("docs/results/memory"))
    elif name == "guided":
        from bench.generalist import guided_report

        # It reads the committed per-run files (its own and version 3's) where they are.
        os.makedirs(out("docs/results/generalist-guided"), exist_ok=True)
        guided_report.report(out("docs/results/generalist-guided"))
    elif name == "time":
        from bench.time import time_to_quality

        _copy_into(root, "docs/results/time")
        time_to_quality.report(out("docs/results/time"))
    elif name == "envelope":
        from bench.space import envelope

        _copy_into(root, "docs/results/space-envelope")
        envelope.report(out("docs/results/space-envelope"))
    elif name == "fast":
        from bench.fast import report as fast_report

        _copy_into(root, "docs/results/fast")
        fast_report.report(out("docs/results/fast"))
    elif name == "stability":
        from bench.generalist import stability

        _copy_into(root, "docs/results/generalist-guided/stability")
        stability.report(out("docs/results/generalist-guided/stability"))
    elif name == "generalist-v4":
        from bench.generalist import floor, v4

        _copy_into(root, "docs/results/generalist-v4")
        v4.report(out("docs/results/generalist-v4"))
        floor.report(out("docs/results/generalist-v4/floor"))
    else:
        raise ValueError(f"unknown report {name!r}: expected one of {', '.join(REPORTS)}")
    return [out(rel) for rel in REPORTS[name]]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.reports", description=__doc__.split("\n\n")[0])
    p.add_argument("--into", help="a folder to write into (the same layout) instead of the repository")
    p.add_argument("--only", help="comma-separated reports: " + ", ".join(REPORTS))
    a = p.parse_args(argv)
    root = os.path.abspath(a.into) if a.into else REPO
    for name in a.only.split(",") if a.only else REPORTS:
        for path in regenerate(name, root):
            print(f"{name}: {os.path.relpath(path, root)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
