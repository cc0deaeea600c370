"""Time to a good pilot (issue 43, item 1): each learner trained in `b-far` with a
snapshot every 100k env steps, each snapshot flown afterwards on the same 100 held-out
episodes (mean action), so the curve of success against the learner's own wall-clock
leaves evaluation out of the clock. Reported per run: seconds and core-seconds to reach
success 0.8 and 0.9, and the success reached within 60, 300 and 1200 s. The design below
is committed before any of its runs.

    python -m bench.time.time_to_quality design
    python -m bench.time.time_to_quality run --learner reppo-strong-novelty --seed 1 --bin BINARY --work DIR
    python -m bench.time.time_to_quality run --all --bin BINARY --work DIR      # every missing run, in order
    python -m bench.time.time_to_quality report [--out docs/results/time]

One learner at a time on a quiet machine (the numbers are wall-clock). The SB3 learners
need stable-baselines3 and sb3-contrib (and so PyTorch) in the venv beside ``reppo``.
Each run's result is one JSON file under ``--out`` (its snapshots' successes and clock),
written when the run and its evaluations are done; a run interrupted before that starts
again.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import tempfile
import time

from bench.common import add_commit, commit_note, load_json, repo_path, reppo, train_run, write_json, write_text

DESIGN = {
    "version": 2,
    "world": {"name": "b-far", "scenario": "b", "kwargs": {"spawn_min_distance": 25.0}},
    # learner -> what trains it. Ours: a built-in recipe, 2 threads. SB3's PPO with the
    # parity settings (bench/parity: SB3's common continuous-control settings, MlpPolicy),
    # and sb3-contrib's RecurrentPPO with its defaults (MlpLstmPolicy), 8 envs each, torch
    # on 2 threads.
    "learners": {
        "reppo-strong-novelty": {"recipe": "strong-novelty", "method": "re-ppo"},
        "reppo-strong-novelty-ppo": {"recipe": "strong-novelty-ppo", "method": "ppo"},
        # Version 2 (added after version 1's runs, once the fast-recipe search had chosen
        # it: bench/fast, docs/results/fast/FAST.md): the search's selection, a recurrent
        # recipe file; its runs are made by a later binary (COMMIT).
        "reppo-fast-selection": {"recipe": "docs/results/fast/selection.toml", "method": "re-ppo"},
        "sb3-ppo": {"sb3": "PPO"},
        "sb3-recurrent-ppo": {"sb3": "RecurrentPPO"},
    },
    "threads": 2,
    "seeds": [1, 2, 3],
    "steps": 1_500_000,
    # A run also stops at this much learner wall-clock (the largest budget reported), so
    # RecurrentPPO (about 40 minutes per 1.5M steps on two cores) ends within the session.
    "wall_cap_s": 1200,
    "snapshot_every": 100_000,
    "eval": {"episodes": 100, "seed": "1000 + the training seed", "actions": "mean"},
    "targets": [0.8, 0.9],
    "budgets_s": [60, 300, 1200],
    "sb3_ppo_settings": dict(n_steps=256, batch_size=512, n_epochs=10, gamma=0.99, gae_lambda=0.95,
                             learning_rate=3e-4, ent_coef=0.0, clip_range=0.2, vf_coef=0.5, max_grad_norm=0.5),
    "sb3_envs": 8,
}


def result_path(out, learner, seed):
    return os.path.join(out, f"{learner}-s{seed}.json")


def _eval_seeds(seed):
    import reppo

    return reppo.eval_episode_seeds(1000 + seed, DESIGN["eval"]["episodes"])


def _env():
    import gymnasium as gym

    import reppo  # noqa: F401  (registers the ids)

    return gym.make("reppo/UAV-B-v0", **DESIGN["world"]["kwargs"]).unwrapped


def _fly(env, act, reset, seeds):
    """Success rate of `act(obs) -> action` on the episodes `seeds` (`reset()` at each
    start clears a recurrent policy's state)."""
    wins = 0
    for s in seeds:
        obs, _ = env.reset(options={"episode_seed": int(s)})
        reset()
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(act(obs))
            done = term or trunc
        wins += info["outcome"] == "success"
    return wins / len(seeds)


# --- this project's learner ------------------------------------------------------------


def _learner_clock(metrics_csv):
    """(global_step, learner seconds so far) after each update: the sum of each update's
    steps over its own `charts/SPS` (the learner's time, no evaluation)."""
    out, t, prev = [], 0.0, 0
    with open(metrics_csv) as f:
        for row in csv.DictReader(f):
            step, sps = int(row["global_step"]), float(row["charts/SPS"])
            t += (step - prev) / max(sps, 1e-9)
            prev = step
            out.append((step, t))
    return out


def run_reppo(binary, work, learner, seed, steps):
    spec = DESIGN["learners"][learner]
    folder = os.path.join(work, f"{learner}-s{seed}")
    cfg_path = os.path.join(work, "b-far.toml")
    # The world and the snapshots through a config (no `reppo train` flag sets them).
    write_text(cfg_path, f"snapshot_every_steps = {DESIGN['snapshot_every']}\n[sim.spawn]\nmin_distance = 25.0\n")
    recipe = repo_path(spec["recipe"]) if spec["recipe"].endswith(".toml") else spec["recipe"]
    args = ["--config", cfg_path, "--recipe", recipe, "--method", spec["method"], "--scenario", "b",
            "--seed", str(seed), "--steps", str(steps), "--threads", str(DESIGN["threads"]),
            "--eval-episodes", "0"]
    train_run(binary, folder, args)
    clock = _learner_clock(os.path.join(folder, "metrics.csv"))
    points = []
    snaps = sorted(
        (int(f[len("step_"):-len(".safetensors")]), os.path.join(folder, "checkpoints", f))
        for f in os.listdir(os.path.join(folder, "checkpoints"))
        if f.startswith("step_") and f.endswith(".safetensors")
    )
    for n, snap in snaps:
        t = next((s for g, s in clock if g >= n), clock[-1][1])
        if t > DESIGN["wall_cap_s"]:
            break
        ev = os.path.join(work, f"{learner}-s{seed}-{n}.eval.json")
        reppo(binary, "eval", "--run", folder, "--checkpoint", snap, "--episodes", str(DESIGN["eval"]["episodes"]),
              "--seed", str(1000 + seed), "--out", ev)
        points.append({"step": n, "seconds": t, "success": load_json(ev)["success_rate"]})
    return points


# --- Stable-Baselines3 ---------------------------------------------------------------


def run_sb3(work, learner, seed, steps):
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecMonitor

    from reppo.sb3 import UavVecEnv

    torch.set_num_threads(DESIGN["threads"])
    kind = DESIGN["learners"][learner]["sb3"]
    folder = os.path.join(work, f"{learner}-s{seed}")
    os.makedirs(folder, exist_ok=True)
    venv = VecMonitor(UavVecEnv(DESIGN["sb3_envs"], "b", seed=seed, **DESIGN["world"]["kwargs"]))
    if kind == "PPO":
        model = PPO("MlpPolicy", venv, seed=seed, verbose=0, device="cpu", **DESIGN["sb3_ppo_settings"])
    else:
        from sb3_contrib import RecurrentPPO

        model = RecurrentPPO("MlpLstmPolicy", venv, seed=seed, verbose=0, device="cpu")

    class Clock(BaseCallback):
        """Saves a snapshot at every multiple of the snapshot step, its clock paused."""

        def __init__(self):
            super().__init__()
            self.learner_s, self.since, self.next = 0.0, time.perf_counter(), DESIGN["snapshot_every"]
            self.snaps = []

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next:
                now = time.perf_counter()
                self.learner_s += now - self.since
                path = os.path.join(folder, f"step_{self.next}.zip")
                self.model.save(path)
                self.snaps.append((self.next, self.learner_s, path))
                self.next += DESIGN["snapshot_every"]
                self.since = time.perf_counter()
            return self.learner_s + (time.perf_counter() - self.since) < DESIGN["wall_cap_s"]

    clock = Clock()
    model.learn(total_timesteps=steps, callback=clock)
    env, seeds = _env(), _eval_seeds(seed)
    points = []
    for n, t, path in clock.snaps:
        if kind == "PPO":
            m = PPO.load(path, device="cpu")
            succ = _fly(env, lambda o, m=m: m.predict(o, deterministic=True)[0], lambda: None, seeds)
        else:
            import numpy as np
            from sb3_contrib import RecurrentPPO

            m = RecurrentPPO.load(path, device="cpu")
            st = {"h": None, "start": np.ones((1,), dtype=bool)}

            def act(o, m=m, st=st):
                a, st["h"] = m.predict(o, state=st["h"], episode_start=st["start"], deterministic=True)
                st["start"] = np.zeros((1,), dtype=bool)
                return a

            def reset(st=st):
                st["h"], st["start"] = None, np.ones((1,), dtype=bool)

            succ = _fly(env, act, reset, seeds)
        points.append({"step": n, "seconds": t, "success": succ})
    return points


# --- the summary of one run ------------------------------------------------------------


def summarise(points):
    """Seconds (and core-seconds) to each target, and the best success within each budget
    (the latest snapshot at or before it: a deployed pilot is the newest one)."""
    out = {"to_target": {}, "at_budget": {}}
    for q in DESIGN["targets"]:
        hit = next((p for p in points if p["success"] >= q), None)
        out["to_target"][str(q)] = None if hit is None else {
            "seconds": hit["seconds"], "core_seconds": hit["seconds"] * DESIGN["threads"], "step": hit["step"]}
    for b in DESIGN["budgets_s"]:
        before = [p for p in points if p["seconds"] <= b]
        out["at_budget"][str(b)] = before[-1]["success"] if before else None
    return out


def run_one(args, learner, seed):
    path = result_path(args.out, learner, seed)
    if os.path.exists(path):
        return f"{learner} s{seed}: done"
    steps = args.steps or DESIGN["steps"]
    if "sb3" in DESIGN["learners"][learner]:
        points = run_sb3(args.work, learner, seed, steps)
    else:
        points = run_reppo(args.bin, args.work, learner, seed, steps)
    write_json(path, {"learner": learner, "seed": seed, "steps": steps, "points": points, **summarise(points)},
               newline=True)
    return f"{learner} s{seed}: {summarise(points)}"


def run(args):
    os.makedirs(args.work, exist_ok=True)
    if args.commit:
        add_commit(args.out, args.commit)
    # `--all`: every seed of the fast learners first, then RecurrentPPO's (20 minutes each
    # at the wall-clock cap), so a session that ends early has every fast learner's seeds.
    fast = [ln for ln in DESIGN["learners"] if ln != "sb3-recurrent-ppo"]
    todo = ([(args.learner, args.seed)] if not args.all else
            [(ln, s) for s in DESIGN["seeds"] for ln in fast] + [("sb3-recurrent-ppo", s) for s in DESIGN["seeds"]])
    for learner, seed in todo:  # one learner at a time: the numbers are wall-clock
        print(run_one(args, learner, seed), flush=True)


def figure(out, path):
    """Success against the learner's own wall-clock, a line per run, a colour per learner
    (log seconds: the learners differ by two orders of magnitude). Needs matplotlib."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for n, learner in enumerate(DESIGN["learners"]):
        runs = [load_json(p) for s in DESIGN["seeds"] if os.path.exists(p := result_path(out, learner, s))]
        for k, r in enumerate(runs):
            xs = [q["seconds"] for q in r["points"]]
            ys = [q["success"] for q in r["points"]]
            ax.plot(xs, ys, marker=".", color=f"C{n}", alpha=0.8, linewidth=1.2,
                    label=f"{learner} ({len(runs)} seeds)" if k == 0 else None)
    for q in DESIGN["targets"]:
        ax.axhline(q, color="grey", linewidth=0.6, linestyle=":")
    ax.set_xscale("log")
    ax.set_xlabel("learner wall-clock, seconds (2 threads, evaluation excluded)")
    ax.set_ylabel("held-out success (mean action)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("Time to a good pilot in b-far")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)


def report(out):
    """Writes TIME.md (and its figure, time_curves.png) into ``out`` from its per-run files."""
    lines = [
        "# Time to a good pilot",
        "",
        "Made by `python -m bench.time.time_to_quality report` from the per-run files in this folder",
        "(design: `python -m bench.time.time_to_quality design`). World `b-far`; each snapshot flown",
        f"with the mean action on {DESIGN['eval']['episodes']} held-out episodes (seed 1000 + training seed);",
        f"seconds are the learner's own wall-clock at {DESIGN['threads']} threads, evaluation excluded.",
        "Measured one learner at a time with nothing else on the machine's 2 vCPUs (AMD EPYC VM):",
        "runs that share the cores report 3-4x lower speeds.",
        "",
        "| learner | seed | s to 0.8 | s to 0.9 | success at 60 s | at 300 s | at 1200 s | best | steps flown | s to the last |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    fmt = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
    for learner in DESIGN["learners"]:
        for seed in DESIGN["seeds"]:
            p = result_path(out, learner, seed)
            if not os.path.exists(p):
                continue
            r = load_json(p)
            tt = [r["to_target"][str(q)] for q in DESIGN["targets"]]
            cells = ["not reached" if t is None else f"{t['seconds']:.0f} ({t['step'] // 1000}k steps)" for t in tt]
            ab = [fmt(r["at_budget"][str(b)]) for b in DESIGN["budgets_s"]]
            best = max((q["success"] for q in r["points"]), default=None)
            last = r["points"][-1]["step"] if r["points"] else 0
            secs = f"{r['points'][-1]['seconds']:.0f}" if r["points"] else "-"
            lines.append(f"| {learner} | {seed} | " + " | ".join(cells + ab + [fmt(best), f"{last // 1000}k", secs]) + " |")
    figure(out, os.path.join(out, "time_curves.png"))
    lines += ["", "![success against wall-clock](time_curves.png)"]
    note = commit_note(out)
    if note:
        shas = [ln.split()[0] for ln in note.splitlines() if ln.strip()]
        lines += ["", f"Run by the binary of commit {shas[0]}" + (f" (later runs: {', '.join(shas[1:])}; see COMMIT)." if shas[1:] else ".")]
    write_text(os.path.join(out, "TIME.md"), "\n".join(lines) + "\n")
    print("\n".join(lines))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("design")
    r = sub.add_parser("run")
    r.add_argument("--learner", choices=list(DESIGN["learners"]))
    r.add_argument("--seed", type=int, default=1)
    r.add_argument("--all", action="store_true")
    r.add_argument("--bin", default=repo_path("target", "release", "reppo"))
    r.add_argument("--work", default=os.path.join(tempfile.gettempdir(), "reppo-time"))
    r.add_argument("--out", default=repo_path("docs", "results", "time"))
    r.add_argument("--steps", type=int, help="a shorter budget, to try the harness (not the design's)")
    r.add_argument("--commit")
    p = sub.add_parser("report")
    p.add_argument("--out", default=repo_path("docs", "results", "time"))
    args = ap.parse_args(argv)
    if args.cmd == "design":
        print(json.dumps(DESIGN, indent=1))
    elif args.cmd == "run":
        if not args.all and not args.learner:
            ap.error("run needs --learner or --all")
        run(args)
    else:
        report(args.out)


if __name__ == "__main__":
    main()
