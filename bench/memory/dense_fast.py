"""The memory ablation's fourth round (issue 42, goal 3): `b-dense` with the map memory under
the `fast` recipe, the one rung still short of 0.90.

Round two (MEMORY-2.md, part B) gave the study's `b-dense` runs the map window at the
study's 1.5M steps: DRPAR-PPO with the map 0.71 IQM over three seeds, the study's twin 0.77,
RE-PPO with the map MLP (one seed) 0.72. Since then `fast` (recipes/fast.toml,
docs/results/fast/FAST.md) trains RE-PPO in 31 compute-seconds per million steps against
`strong-novelty`'s 112 and flew `b-dense` at 0.88 mean over three seeds at 60 cs (about
1.9M steps) and 0.86 at 1.5M. This round gives `fast` the map window through OMI's map MLP
and twice the study's budget, beside `fast` without it at the same budget, so the map's
effect is measured at equal steps and the goal is tried where its cost is lowest. Written,
with its rules, before any of its runs; designed after FAST.md's and MEMORY-2.md's results.

    python -m bench.memory.dense_fast design
    python -m bench.memory.dense_fast run --bin BINARY [--work DIR] [--jobs 2] [--commit SHA]
    python -m bench.memory.dense_fast report

``run`` resumes (each run folder, each per-run file); ``report`` writes MEMORY-4.md from
the per-run files alone.
"""

from __future__ import annotations

import os

from bench.common import add_commit, commit_note, design_run_report, load_json, rates, repo_path, reppo, run_parallel, train_run, write_json, write_text
from bench.fast import search
from bench.memory import ablation, round2

OUT = repo_path("docs", "results", "memory")

DESIGN = {
    "version": 4,
    "world": "b-dense (Scenario B with 16-24 pillars: FAST.md's test rung)",
    "sim": search.DESIGN["test"]["rungs"]["b-dense"],
    "recipe": "fast",
    "method": "re-ppo",
    "map": ablation.DESIGN["map"],
    # arm -> the map MLP's widths (None: no map observation, `fast` as built in).
    "arms": {"fast+mapnet": [128, 64], "fast": None},
    "seeds": [1, 2, 3],
    "budget": 3_000_000,
    "threads": 1,
    "eval": "100 episodes of eval seed 1000 + the training seed, mean action (the study's and FAST.md's b-dense episodes)",
    "rules": [
        "The goal (issue 42): the best b-dense specialist with the map memory at >= 0.90 IQM over three seeds; here that is arm fast+mapnet's IQM.",
        "The map's effect: fast+mapnet against fast at the same steps, seeds and episodes: both IQMs and P(fast+mapnet > fast) with its stratified-bootstrap interval; 'helps' only if that interval lies above 0.5, 'hurts' only if below, else 'no evidence'.",
    ],
    "bootstrap_seed": 44,
}


def run_name(arm: str, seed: int) -> str:
    return f"{arm.replace('+', '-')}-b-dense-s{seed}"


def result_path(out: str, arm: str, seed: int) -> str:
    return os.path.join(out, "round4", f"{run_name(arm, seed)}.json")


def train_one(binary: str, work: str, out: str, arm: str, seed: int) -> str:
    folder = os.path.join(work, run_name(arm, seed))
    dst = result_path(out, arm, seed)
    if os.path.exists(dst):
        return f"{arm} s{seed}: done"

    def config():
        world = folder + ".world.toml"
        write_text(world, search.world_toml(DESIGN["sim"]))
        text = reppo(binary, "train", "--config", world, "--recipe", DESIGN["recipe"], "--scenario", "b",
                     "--method", DESIGN["method"], "--seed", str(seed), "--steps", str(DESIGN["budget"]),
                     "--eval-seed", str(1000 + seed), "--eval-episodes", "100", "--print-config")
        if DESIGN["arms"][arm] is not None:
            text = with_map(text, DESIGN["arms"][arm])
        path = folder + ".toml"
        write_text(path, text)
        return ["--config", path, "--threads", str(DESIGN["threads"])]

    train_run(binary, folder, config)
    e = load_json(os.path.join(folder, "eval.json"))
    keep = rates(e, "spl")
    keep["outcomes"] = "".join(r["outcome"][0] for r in e["results"])
    keep["train_seconds"] = round(search.learner_seconds(folder), 1)
    write_json(dst, {"who": arm, "seed": seed, "place": "b-dense", "steps": DESIGN["budget"], **keep}, newline=True)
    return f"{arm} s{seed}: success {keep['success_rate']:.2f}"


def with_map(text: str, widths: list) -> str:
    """Round two's map window and OMI map MLP on a printed config (this design's map)."""
    assert DESIGN["map"] == round2.DESIGN["map"]
    return round2.with_map(text, widths)


def run(args) -> None:
    os.makedirs(args.work, exist_ok=True)
    if args.commit:
        add_commit(os.path.join(args.out, "round4"), args.commit)
    jobs = [lambda arm=arm, seed=seed: train_one(args.bin, os.path.abspath(args.work), args.out, arm, seed)
            for seed in DESIGN["seeds"] for arm in DESIGN["arms"]]
    run_parallel(jobs, args.jobs)


def report(out: str = OUT) -> None:
    from reppo.stats import iqm_interval, poi_interval

    recs = {(a, s): (lambda p: load_json(p) if os.path.exists(p) else None)(result_path(out, a, s))
            for a in DESIGN["arms"] for s in DESIGN["seeds"]}
    lines = ["# Memory ablation, round four: b-dense under `fast`, with and without the map", "",
             "Made by `python -m bench.memory.dense_fast report` from the per-run files in round4/; the design and its",
             "rules (committed before the runs): `python -m bench.memory.dense_fast design`. RE-PPO under `fast`",
             f"(recipes/fast.toml) in b-dense, {DESIGN['budget']:,} steps, one thread; `fast+mapnet` adds the map window",
             f"({DESIGN['map']['window']} x {DESIGN['map']['window']} cells of {DESIGN['map']['cell']} m) read by OMI's map MLP "
             f"{DESIGN['arms']['fast+mapnet']}. {DESIGN['eval']}.", "",
             "| arm | seed 1 | seed 2 | seed 3 | IQM [95%] |", "|---|---|---|---|---|"]
    done = {}
    for a in DESIGN["arms"]:
        cells, vals = [], []
        for s in DESIGN["seeds"]:
            r = recs[(a, s)]
            cells.append("-" if r is None else f"{r['success_rate']:.2f} (c {r['collision_rate']:.2f}, t {r['timeout_rate']:.2f}; SPL {r['spl']:.2f})")
            if r:
                vals.append(r["success_rate"])
        iqm = "-"
        if len(vals) == len(DESIGN["seeds"]):
            p, lo, hi = iqm_interval([vals], DESIGN["bootstrap_seed"])
            iqm, done[a] = f"{p:.2f} [{lo:.2f}, {hi:.2f}]", (p, vals)
        lines.append(f"| {a} | " + " | ".join(cells) + f" | {iqm} |")
    if len(done) == len(DESIGN["arms"]):
        m, f = done["fast+mapnet"], done["fast"]
        poi = poi_interval([m[1]], [f[1]], DESIGN["bootstrap_seed"])
        effect = "helps" if poi[1] > 0.5 else "hurts" if poi[2] < 0.5 else "no evidence"
        lines += ["", "By the rules:", "",
                  f"- the goal, b-dense >= 0.90 with the map memory: IQM {m[0]:.2f}: **{'met' if m[0] >= 0.90 else 'not met'}**",
                  f"- the map's effect at equal steps: IQM {m[0]:.2f} against {f[0]:.2f}; P(fast+mapnet > fast) "
                  f"{poi[0]:.2f} [{poi[1]:.2f}, {poi[2]:.2f}]: **{effect}**"]
        secs = {a: [recs[(a, s)]["train_seconds"] for s in DESIGN["seeds"]] for a in DESIGN["arms"]}
        lines += ["", "Learner wall-clock per run (metrics.csv's own clock, evaluation excluded; two runs at a time on "
                  "the machine's 2 vCPUs beside other work: context, not a benchmark): "
                  + "; ".join(f"{a} " + ", ".join(f"{x:.0f} s" for x in v) for a, v in secs.items()) + "."]
    note = commit_note(os.path.join(out, "round4"))
    if note:
        lines += ["", f"Trained and flown by the binary of commit {note.replace(chr(10), ', ')}."]
    write_text(os.path.join(out, "MEMORY-4.md"), "\n".join(lines) + "\n")
    print(os.path.join(out, "MEMORY-4.md"))


def main(argv=None) -> None:
    design_run_report(__doc__, DESIGN, run, report, "reppo-memory-4", OUT, argv)


if __name__ == "__main__":
    main()
