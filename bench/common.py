"""What the bench scripts share: the repository's root, the runner of the ``reppo``
binary, training a run folder or resuming it, the design's jobs in parallel, the result
files (JSON written atomically, the scores kept from an ``eval.json``) and the ``COMMIT``
files of the committed results.

The bench scripts are modules of the package ``bench``, run from the repository's root
(``python -m bench.bf16.validate report``), with the ``reppo`` package installed (their
statistics come from the public :mod:`reppo.stats`, Rust's). Nothing outside ``bench/``
imports them; the test suite runs the ones it tests (crates/python/tests).
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import random
import subprocess
import threading
from typing import Any, Callable, Iterable, Optional, Sequence, Union

#: The repository's root (every default path of the bench scripts is under it).
REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

#: The scores a result file keeps of an ``eval.json``.
RATES = ("episodes", "success_rate", "collision_rate", "timeout_rate", "mean_length")


def repo_path(*parts: str) -> str:
    """A path under the repository's root."""
    return os.path.join(REPO, *parts)


def reppo(binary: str, *args: str, cwd: Optional[str] = None, capture: bool = True) -> str:
    """Runs ``binary`` (a copy of the ``reppo`` CLI) with ``args``; its standard output
    (when ``capture``). A failure raises ``RuntimeError`` with the command and its
    standard error."""
    r = subprocess.run([binary, *args], capture_output=capture, text=True, cwd=cwd)
    if r.returncode != 0:
        raise RuntimeError(f"reppo {' '.join(args)} failed:\n{r.stderr}")
    return r.stdout if capture else ""


def train_run(
    binary: str,
    folder: str,
    args: Union[Sequence[str], Callable[[], Sequence[str]]],
    resume_args: Sequence[str] = (),
    cwd: Optional[str] = None,
) -> None:
    """Trains the run folder ``folder`` with ``reppo train`` flags ``args`` (a callable
    is called only when the run is new, e.g. to write its config file first); a started
    run (its ``config.toml``) is resumed with ``--resume`` and ``resume_args``, a
    finished one (its ``eval.json``) left as it is. ``reppo`` runs in ``cwd`` (relative
    paths are read from there)."""
    at = lambda p: os.path.join(cwd, p) if cwd else p  # noqa: E731
    if os.path.exists(at(os.path.join(folder, "eval.json"))):
        return
    if os.path.exists(at(os.path.join(folder, "config.toml"))):
        reppo(binary, "train", "--resume", folder, "--quiet", *resume_args, cwd=cwd)
        return
    flags = args() if callable(args) else args
    reppo(binary, "train", *flags, "--out", folder, "--quiet", cwd=cwd)


def run_parallel(calls: Iterable[Callable[[], Any]], jobs: int) -> None:
    """Runs ``calls`` on ``jobs`` threads (each call runs ``reppo`` processes), printing
    each one's result as it finishes."""
    with cf.ThreadPoolExecutor(jobs) as ex:
        futs = [ex.submit(c) for c in calls]
        for f in cf.as_completed(futs):
            print(f.result(), flush=True)


def selected(todo: list, only: Optional[str], name: Callable[..., str]) -> list:
    """The jobs of ``todo`` (tuples) whose ``name(*job)`` is in the comma-separated
    ``only`` (all of them when ``only`` is empty)."""
    if not only:
        return todo
    want = set(only.split(","))
    return [t for t in todo if name(*t) in want]


def load_json(path: str) -> Any:
    with open(path) as f:
        return json.load(f)


def read_text(path: str) -> str:
    with open(path) as f:
        return f.read()


def write_text(path: str, text: str) -> None:
    """Writes ``text`` to ``path`` atomically (its folder made; two threads or processes
    may write the same file at once)."""
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    tmp = f"{path}.{os.getpid()}.{threading.get_ident()}.tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def write_json(path: str, value: Any, *, newline: bool = False, indent: int = 1, allow_nan: bool = True) -> None:
    """Writes a result file atomically: ``value`` as JSON, indented by ``indent``, keys
    sorted (the committed files' format; ``newline`` ends it with one)."""
    text = json.dumps(value, indent=indent, sort_keys=True, allow_nan=allow_nan)
    write_text(path, text + ("\n" if newline else ""))


def rates(e: dict, *extra: str) -> dict:
    """The scores a result file keeps of an ``eval.json`` report: :data:`RATES`, and
    those of ``extra`` it has."""
    out = {k: e[k] for k in RATES}
    out.update({k: e[k] for k in extra if k in e})
    return out


def commits(path: str) -> list[str]:
    """The commits a ``COMMIT`` file names: each line names its commit first; what
    follows on the line (which runs that binary made) is a note."""
    if not os.path.exists(path):
        return []
    return [ln.split()[0] for ln in read_text(path).splitlines() if ln.split()]


def add_commit(folder: str, commit: str) -> None:
    """Adds ``commit`` to ``folder/COMMIT`` (made if missing) unless a line names it."""
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, "COMMIT")
    if commit.strip() not in commits(path):
        with open(path, "a") as fh:
            fh.write(commit.strip() + "\n")


def commit_note(folder: str) -> Optional[str]:
    """The text of ``folder/COMMIT`` (its commits and their notes), or ``None``."""
    path = os.path.join(folder, "COMMIT")
    return read_text(path).strip() if os.path.exists(path) else None


def frozen_bootstrap(groups: list, stat: Callable[[list], float], resamples: int, seed: int):
    """The two-level percentile bootstrap the generalist's and the robustness reports were
    made with (``random.Random(seed)``: resample the runs, then the episodes within each;
    ``(point, lo, hi)`` of the mean of ``stat`` over runs, ``(None, None, None)`` without
    data). Kept only so that those committed reports regenerate byte for byte: its draws
    are not those of the Rust bootstrap (``reppo.stats.bootstrap``, Pcg64), so its
    intervals differ from it in the second decimal. New reports use :mod:`reppo.stats`.
    ``groups`` is one list of per-episode values per run."""
    groups = [g for g in groups if g]
    if not groups:
        return None, None, None
    point = sum(stat(g) for g in groups) / len(groups)
    rng = random.Random(seed)
    draws = []
    for _ in range(resamples):
        runs = [groups[rng.randrange(len(groups))] for _ in groups]
        draws.append(sum(stat([g[rng.randrange(len(g))] for _ in g]) for g in runs) / len(runs))
    draws.sort()
    return point, draws[int(0.025 * resamples)], draws[int(0.975 * resamples) - 1]


def design_run_report(doc: str, design: dict, run: Callable[[Any], Any], report: Callable[[str], Any],
                      work: str, out: str, argv: Optional[Sequence[str]] = None) -> None:
    """The command line of a committed experiment: ``design`` (print the design), ``run
    --bin B [--work DIR] [--out DIR] [--jobs N] [--commit SHA]`` and ``report [--out DIR]``;
    ``work`` and ``out`` are the defaults (``work`` under the system's temporary folder)."""
    import argparse
    import tempfile

    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("design")
    r = sub.add_parser("run")
    r.add_argument("--bin", required=True)
    r.add_argument("--work", default=os.path.join(tempfile.gettempdir(), work))
    r.add_argument("--out", default=out)
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--commit")
    p = sub.add_parser("report")
    p.add_argument("--out", default=out)
    args = ap.parse_args(argv)
    if args.cmd == "design":
        print(json.dumps(design, indent=1))
    elif args.cmd == "run":
        run(args)
    else:
        report(args.out)
