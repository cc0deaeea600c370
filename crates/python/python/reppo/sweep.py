"""``python -m reppo.sweep reproduce|study --out DIR [--address ADDR] ...``: the grids of
``reppo reproduce`` and ``reppo study`` with each run a Ray task.

The flags are the CLI's (``--seeds``, ``--quick``, ``--scale``, ``--eval-episodes``;
``--paper-seeds`` and ``--long-factor`` for the study), plus the sweep's own:
``--address`` (a running Ray cluster; default: start a local one), ``--threads-per-run``
(threads of each run and its task's ``num_cpus``, default 1; results do not depend on
it), ``--max-retries`` (re-runs of a task whose worker died, default 3). ``--jobs``
caps the tasks in flight (default: as many as the cluster takes).

Every run writes its folder under ``DIR/runs/`` (``DIR`` must be one path that every
node reaches: a shared filesystem); finished runs (their ``DONE`` marker) are skipped,
interrupted ones resume from their checkpoint, so rerunning the command after a crash
continues the grid. At the end the CLI's report code writes ``REPORT.md`` /
``results.json`` (or ``STUDY.md`` / ``study.json``) and the figures: the same seeds give
the same numbers as ``reppo reproduce`` / ``reppo study``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Optional, Sequence

from . import _reppo


def run_task(kind: str, options_json: str, out: str, name: str, threads: int) -> float:
    """One run of the grid (what each Ray task executes); resumes an interrupted run.
    Returns the seconds it took."""
    t0 = time.perf_counter()
    _reppo.grid_run(kind, options_json, out, name, threads)
    return time.perf_counter() - t0


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m reppo.sweep",
        description="The reproduce / study grids on Ray: one task per run.",
    )
    sub = p.add_subparsers(dest="kind", required=True)
    for kind, text in (
        ("reproduce", "the paper's section 4 (as `reppo reproduce`)"),
        ("study", "the difficulty ladder (as `reppo study`)"),
    ):
        s = sub.add_parser(kind, help=text)
        s.add_argument("--out", required=True, help="output folder, reachable from every node")
        s.add_argument(
            "--seeds",
            type=int,
            help="seeds per cell (reproduce, default 3) or on the non-paper rungs (study, default 5)",
        )
        if kind == "study":
            s.add_argument("--paper-seeds", type=int, help="seeds on the paper's worlds (default 10)")
            s.add_argument("--long-factor", type=float, help="the long-budget column's factor (default 5; 0 = none)")
            s.add_argument(
                "--recipe",
                help="train the learned methods with this recipe (e.g. strong; see `reppo study --recipe`)",
            )
            s.add_argument(
                "--rungs",
                type=lambda v: [x for x in v.split(",") if x],
                help="only these rungs, comma-separated (a study in chunks)",
            )
            s.add_argument(
                "--methods",
                type=lambda v: [x for x in v.split(",") if x],
                help="with --recipe: only these learned methods, comma-separated",
            )
        s.add_argument("--quick", action="store_true", help="the quick variant (a tenth of the budgets)")
        s.add_argument("--scale", type=float, help="fraction of the paper's budgets")
        s.add_argument("--eval-episodes", type=int, help="evaluation episodes per model")
        s.add_argument("--num-steps", type=int, help=argparse.SUPPRESS)
        s.add_argument("--jobs", type=int, help="most tasks in flight (default: what the cluster takes)")
        s.add_argument("--address", help="Ray cluster address (default: start a local Ray)")
        s.add_argument("--num-cpus", type=int, help="CPUs of the local Ray (default: the cores)")
        s.add_argument("--threads-per-run", type=int, default=1, help="threads and num_cpus per task (default 1)")
        s.add_argument("--max-retries", type=int, default=3, help="retries of a task whose worker died (default 3)")
    return p


def _options(a: argparse.Namespace) -> dict:
    keys = [
        "seeds",
        "paper_seeds",
        "long_factor",
        "scale",
        "eval_episodes",
        "num_steps",
        "jobs",
        "recipe",
        "rungs",
        "methods",
    ]
    opts = {k: getattr(a, k) for k in keys if getattr(a, k, None) is not None}
    if a.quick:
        opts["quick"] = True
    return opts


def _fmt(secs: float) -> str:
    s = int(round(max(secs, 0.0)))
    if s >= 3600:
        return f"{s // 3600} h {(s % 3600) // 60:02d} min"
    return f"{(s + 30) // 60} min" if s >= 60 else f"{s} s"


def run_grid(
    ray,
    kind: str,
    options_json: str,
    out: str,
    runs: Sequence[tuple],
    threads: int,
    max_retries: int,
    jobs: Optional[int],
    log=print,
) -> None:
    """Runs every run of ``runs`` (``(name, cost)``) not yet done as a Ray task; raises
    after the tasks in flight finish if one fails."""
    todo = [(n, c) for n, c in runs if not _reppo.grid_done(out, n)]
    if len(todo) < len(runs):
        log(f"{len(runs) - len(todo)} of {len(runs)} runs already done, skipped")
    if not todo:
        return
    remote = ray.remote(num_cpus=threads, max_retries=max_retries)(run_task)
    total = sum(c for _, c in todo) or 1
    cost = dict(todo)
    queue = list(todo)
    in_flight: dict = {}
    done_cost, done, failure = 0, len(runs) - len(todo), None
    t0 = time.perf_counter()
    while queue or in_flight:
        while queue and failure is None and (jobs is None or len(in_flight) < jobs):
            name, _ = queue.pop(0)
            ref = remote.remote(kind, options_json, out, name, threads)
            in_flight[ref] = name
        if not in_flight:
            break
        ready, _ = ray.wait(list(in_flight), num_returns=1)
        for ref in ready:
            name = in_flight.pop(ref)
            try:
                seconds = ray.get(ref)
            except Exception as e:  # noqa: BLE001 - reported, then re-raised below
                log(f"run {name} failed: {e}")
                failure = failure or RuntimeError(f"run {name} failed: {e}")
                continue
            done += 1
            done_cost += cost[name]
            frac = done_cost / total
            eta = (time.perf_counter() - t0) * (1 - frac) / max(frac, 1e-9)
            log(
                f"[{done}/{len(runs)}] {name} done in {seconds:.0f} s; "
                f"ETA {_fmt(eta)}"
            )
    if failure is not None:
        raise failure


def main(argv: Optional[Sequence[str]] = None) -> int:
    a = _parser().parse_args(argv)
    try:
        import ray
    except ImportError:
        print("python -m reppo.sweep needs Ray: pip install 'ray[default]'", file=sys.stderr)
        return 2
    opts = _options(a)
    jobs = opts.pop("jobs", None)
    if jobs is not None and jobs < 1:
        print(f"invalid --jobs {jobs}: must be >= 1", file=sys.stderr)
        return 2
    if a.threads_per_run < 1 or a.max_retries < 0:
        print("--threads-per-run must be >= 1 and --max-retries >= 0", file=sys.stderr)
        return 2
    options_json = json.dumps(opts)
    out = os.path.abspath(a.out)
    t0 = time.perf_counter()
    try:
        runs = _reppo.grid_prepare(a.kind, options_json, out)
    except (ValueError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if ray.is_initialized():
        pass  # a driver that started Ray itself (a notebook, the tests)
    elif a.address:
        ray.init(address=a.address)
    else:
        ray.init(num_cpus=a.num_cpus)
    cores = int(ray.cluster_resources().get("CPU", 1))
    log = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
    log(f"{a.kind}: {len(runs)} runs on Ray ({cores} CPUs, {a.threads_per_run} per run) -> {out}")
    try:
        run_grid(ray, a.kind, options_json, out, runs, a.threads_per_run, a.max_retries, jobs, log)
        log("evaluating the oracle and reactive baselines")
        ray.get(ray.remote(num_cpus=1, max_retries=a.max_retries)(_baselines).remote(a.kind, options_json, out))
        rungs, long_runs = _reppo.grid_long_runs(a.kind, options_json, out)
        if long_runs:
            log(f"long-budget column on {', '.join(rungs)}: {len(long_runs)} runs")
            run_grid(ray, a.kind, options_json, out, long_runs, a.threads_per_run, a.max_retries, jobs, log)
    except RuntimeError as e:
        log(f"error: {e}; rerun the same command to continue")
        return 1
    command = " ".join(["python -m reppo.sweep", *(argv if argv is not None else sys.argv[1:])])
    _reppo.grid_report(a.kind, options_json, out, command, cores, time.perf_counter() - t0)
    report = "STUDY.md" if a.kind == "study" else "REPORT.md"
    log(f"wrote {os.path.join(out, report)} in {_fmt(time.perf_counter() - t0)}")
    return 0


def _baselines(kind: str, options_json: str, out: str) -> None:
    _reppo.grid_baselines(kind, options_json, out)


if __name__ == "__main__":
    sys.exit(main())
