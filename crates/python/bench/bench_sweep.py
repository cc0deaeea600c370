"""The same small grid through `reppo reproduce --jobs 2` and through `python -m
reppo.sweep` on a local 2-CPU Ray: wall times, and Ray's overhead per task (docs/CLUSTER.md).

    target/py-venv/bin/python crates/python/bench/bench_sweep.py --reppo target/release/reppo

Both drivers run the same 24 runs (`--scale 0.02 --seeds 1`, 50 evaluation episodes);
the order alternates over `--repeats` so that a busy machine hurts both alike. Ray's own
cost per task is also measured with empty tasks. Ray starts its workers at niceness 15
(its `worker_niceness`), so on a machine where other work competes they yield to it;
this script sets RAY_worker_niceness=0 to compare like with like.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

GRID = ["--scale", "0.02", "--seeds", "1", "--eval-episodes", "50"]


def cli(reppo: str, out: str) -> float:
    t0 = time.perf_counter()
    subprocess.run([reppo, "reproduce", *GRID, "--jobs", "2", "--out", out], check=True, capture_output=True)
    return time.perf_counter() - t0


def sweep(out: str) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "reppo.sweep", "reproduce", *GRID, "--num-cpus", "2", "--out", out],
        check=True,
        capture_output=True,
        env=dict(os.environ, RAY_worker_niceness="0"),
    )
    return time.perf_counter() - t0


def empty_task_overhead(n: int = 400) -> float:
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)

    @ray.remote(num_cpus=1)
    def nothing() -> int:
        return 0

    ray.get([nothing.remote() for _ in range(20)])  # workers started
    t0 = time.perf_counter()
    ray.get([nothing.remote() for _ in range(n)])
    per = (time.perf_counter() - t0) / n
    ray.shutdown()
    return per


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--reppo", default="target/release/reppo")
    p.add_argument("--repeats", type=int, default=2)
    a = p.parse_args()
    times = {"cli": [], "ray": []}
    root = tempfile.mkdtemp(prefix="bench_sweep_")
    for k in range(a.repeats):
        order = [("cli", lambda o: cli(a.reppo, o)), ("ray", sweep)]
        if k % 2:
            order.reverse()
        for name, f in order:
            out = os.path.join(root, f"{name}{k}")
            times[name].append(f(out))
            print(f"{name} run {k}: {times[name][-1]:.1f} s", flush=True)
            shutil.rmtree(out)
    runs = 24
    per_task = empty_task_overhead()
    med = {k: sorted(v)[len(v) // 2] for k, v in times.items()}
    print(json.dumps({
        "runs": runs,
        "cli_wall_s": times["cli"],
        "ray_wall_s": times["ray"],
        "ray_minus_cli_per_run_s": (med["ray"] - med["cli"]) / runs,
        "empty_task_s": per_task,
    }, indent=1))


if __name__ == "__main__":
    main()
