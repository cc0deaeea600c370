"""Steps/s of the native vector env against SyncVectorEnv, from Python; prints JSON.

    python crates/python/bench/bench_vec.py [--envs 64] [--threads 2] [--seconds 3]
        [--scenario b] [--reppo target/release/reppo]

* ``native``: ``reppo.UavVectorEnv(envs, threads=threads)`` (copy=True, the default,
  and copy=False), random actions from a pre-drawn pool (NumPy's RNG not timed);
* ``sync``: ``gymnasium.vector.SyncVectorEnv`` over ``envs`` ``reppo.UavEnv``;
* ``overhead``: one ``step`` call of a 1-env native vector env and of a single
  ``UavEnv`` (microseconds; the simulator's own step is ~1 us of it);
* ``rust``: with ``--reppo``, ``reppo env bench --json`` for the same settings, and the
  ratios against it.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import time

import numpy as np
from gymnasium.vector import SyncVectorEnv

import reppo


def _time_vec(env, seconds: float, pool: np.ndarray) -> float:
    env.reset(seed=0)
    k = len(pool)
    for i in range(200):  # warm-up
        env.step(pool[i % k])
    calls, t0 = 0, time.perf_counter()
    while True:
        for i in range(64):
            env.step(pool[(calls + i) % k])
        calls += 64
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return calls * env.num_envs / dt


def _time_single(env, seconds: float, pool: np.ndarray) -> float:
    """Microseconds per step of a single env (resetting when episodes end)."""
    env.reset(seed=0)
    k = len(pool)
    calls, t0 = 0, time.perf_counter()
    while True:
        for i in range(64):
            _, _, te, tr, _ = env.step(pool[(calls + i) % k])
            if te or tr:
                env.reset()
        calls += 64
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return dt / calls * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--scenario", default="b")
    ap.add_argument("--reppo", help="path of the reppo binary, to run `reppo env bench` too")
    args = ap.parse_args()
    n = args.envs
    rng = np.random.default_rng(0)
    pool = rng.uniform(-1, 1, (256, n, 2)).astype(np.float32)
    pool1 = rng.uniform(-1, 1, (256, 1, 2)).astype(np.float32)

    out: dict = {
        "scenario": args.scenario,
        "envs": n,
        "threads": args.threads,
        "seconds": args.seconds,
    }
    native = reppo.UavVectorEnv(n, args.scenario, threads=args.threads)
    out["native_steps_per_s"] = _time_vec(native, args.seconds, pool)
    native_nc = reppo.UavVectorEnv(n, args.scenario, threads=args.threads, copy=False)
    out["native_nocopy_steps_per_s"] = _time_vec(native_nc, args.seconds, pool)
    sync = SyncVectorEnv([lambda: reppo.UavEnv(args.scenario) for _ in range(n)])
    out["sync_steps_per_s"] = _time_vec(sync, args.seconds, pool)
    out["native_over_sync"] = out["native_steps_per_s"] / out["sync_steps_per_s"]

    one = reppo.UavVectorEnv(1, args.scenario, threads=1)
    out["native_1env_step_us"] = 1e6 / _time_vec(one, args.seconds, pool1)
    single = reppo.UavEnv(args.scenario)
    out["single_env_step_us"] = _time_single(single, args.seconds, pool1[:, 0])

    if args.reppo:
        r = subprocess.run(
            [args.reppo, "env", "bench", "--scenario", args.scenario, "--envs", str(n),
             "--threads", str(args.threads), "--seconds", str(args.seconds), "--json"],
            check=True, capture_output=True, text=True,
        )
        rust = json.loads(r.stdout.strip().splitlines()[-1])
        out["rust_steps_per_s"] = rust["steps_per_second"]
        out["rust_over_native"] = rust["steps_per_second"] / out["native_steps_per_s"]
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
