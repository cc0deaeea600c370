"""The memory ablation's first round (issue 42, item 3): which memory lets a learned pilot
fly a maze and a forest, the worlds that defeat every pilot this project ships. Four arms,
each with the kept aid (the novelty bonus): no memory, the map observation (`[map]`,
docs/ENVIRONMENT.md section 14), the GRU, both. One seed of every arm first, as the issue
asks; the rule that drops arms clearly behind is written below, before any run.

    python -m bench.memory.ablation design
    python -m bench.memory.ablation run --bin BINARY --work DIR [--jobs 2] [--commit SHA]
    python -m bench.memory.ablation report [--out docs/results/memory]

``run`` trains every run not yet finished (resuming interrupted ones), then flies each
held-out evaluation not yet written (one JSON file per run and world under ``--out``,
written atomically). Stop it at any time; rerunning continues. ``report`` writes
MEMORY.md from the per-run files alone.
"""

from __future__ import annotations

import os

from bench.common import add_commit, commit_note, design_run_report, load_json, rates, repo_path, reppo, run_parallel, train_run, write_json, write_text

DESIGN = {
    "version": 1,
    # arm -> (method, recipe, map observation on). The memoryless arms are DRPAR-PPO, the
    # best memoryless method of the strong study (bench/generalist's selection rule); the
    # recurrent ones RE-PPO, the paper's method.
    "arms": {
        "none": ("drpar-ppo", "strong-novelty-ppo", False),
        "map": ("drpar-ppo", "strong-novelty-ppo", True),
        "gru": ("re-ppo", "strong-novelty", False),
        "gru+map": ("re-ppo", "strong-novelty", True),
    },
    "map": {"window": 9, "cell": 2.0},
    "worlds": ["maze", "forest"],
    "seeds": [1],
    "budget": 3_000_000,
    "eval": {
        "episodes": 100,
        "seed": "1000 + the training seed",
        "actions": "mean",
        # Fresh layouts of the training generator, and the committed example scene of the
        # same kind (zero-shot: a fixed file no run trained on).
        "where": {"maze": ["generator", "examples/scenes/maze.toml"], "forest": ["generator", "examples/scenes/forest.toml"]},
    },
    # The bar: the frontier explorer flown on the same episodes.
    "baselines": ["frontier", "reactive"],
    # Fixed before the runs: an arm is clearly behind when, on both worlds' fresh layouts,
    # its success is more than 0.20 below the best arm's; such an arm is not run at three
    # seeds. The survivors go to three seeds (2, 3 added) in version 2 of this design.
    "drop_rule": "success on fresh layouts > 0.20 below the best arm's in both worlds",
    "bootstrap_seed": 43,
}


def run_name(arm, world, seed):
    return f"{arm.replace('+', '-')}-{world}-s{seed}"


def runs():
    return [(a, w, s) for s in DESIGN["seeds"] for w in DESIGN["worlds"] for a in DESIGN["arms"]]


def map_config(work):
    path = os.path.join(work, "map.toml")
    m = DESIGN["map"]
    write_text(path, f"[sim.map]\nwindow = {m['window']}\ncell = {m['cell']}\n")
    return path


def train_arm(binary, work, arm, world, seed):
    method, recipe, mapped = DESIGN["arms"][arm]
    folder = os.path.join(work, run_name(arm, world, seed))
    args = ["--recipe", recipe, "--scenario", world, "--method", method, "--seed", str(seed),
            "--steps", str(DESIGN["budget"]), "--eval-seed", str(1000 + seed),
            "--eval-episodes", str(DESIGN["eval"]["episodes"])]
    if mapped:
        args = ["--config", map_config(work)] + args
    train_run(binary, folder, args)
    return folder


def where_args(world, where):
    return ["--scenario", world] if where == "generator" else ["--scene", repo_path(where)]


def where_name(world, where):
    return f"{world}-fresh" if where == "generator" else f"scene-{os.path.basename(where).split('.')[0]}"


def result_path(out, who, seed, place):
    return os.path.join(out, f"{who}__s{seed}__{place}.json")


def evaluate(binary, out, work, who, seed, world, where, folder=None):
    place = where_name(world, where)
    path = result_path(out, who, seed, place)
    if os.path.exists(path):
        return f"{who} s{seed} {place}: done"
    tmp = os.path.join(work, f"{who}-s{seed}-{place}.eval.json")
    source = ["--run", folder] if folder else ["--policy", who]
    reppo(binary, "eval", *source, *where_args(world, where), "--episodes", str(DESIGN["eval"]["episodes"]),
          "--seed", str(1000 + seed), "--out", tmp)
    e = load_json(tmp)
    keep = rates(e, "spl")
    keep["outcomes"] = "".join(r["outcome"][0] for r in e["results"])
    write_json(path, {"who": who, "seed": seed, "place": place, **keep}, newline=True)
    return f"{who} s{seed} {place}: success {e['success_rate']:.2f}"


def run(args):
    os.makedirs(args.work, exist_ok=True)
    if args.commit:
        add_commit(args.out, args.commit)
    jobs = []
    for (arm, world, seed) in runs():
        def job(arm=arm, world=world, seed=seed):
            folder = train_arm(args.bin, args.work, arm, world, seed)
            msgs = [evaluate(args.bin, args.out, args.work, f"{arm}-{world}", seed, world, w, folder)
                    for w in DESIGN["eval"]["where"][world]]
            return "\n".join(msgs)
        jobs.append(job)
    for b in DESIGN["baselines"]:
        for world in DESIGN["worlds"]:
            for seed in DESIGN["seeds"]:
                for w in DESIGN["eval"]["where"][world]:
                    jobs.append(lambda b=b, world=world, seed=seed, w=w:
                                evaluate(args.bin, args.out, args.work, b, seed, world, w))
    run_parallel(jobs, args.jobs)


def _interval(res):
    from reppo.stats import bootstrap

    return bootstrap([[1.0 if c == "s" else 0.0 for c in res["outcomes"]]], DESIGN["bootstrap_seed"])


def report(out):
    """Writes the report into ``out``, the folder of its per-run files."""
    places = [(world, where_name(world, w)) for world in DESIGN["worlds"] for w in DESIGN["eval"]["where"][world]]
    lines = [
        "# Memory ablation, round one (one seed per arm)",
        "",
        "Made by `python -m bench.memory.ablation report` from the per-run files in this folder;",
        "the design (committed before the runs) is `python -m bench.memory.ablation design`.",
        f"Each arm trained {DESIGN['budget']:,} steps in the world of its row (fresh layouts, the novelty",
        "bonus on), flown with the mean action on 100 held-out episodes (seed 1000 + training seed) of",
        "that generator and, zero-shot, in the committed example scene of its kind. Success with a 95%",
        "bootstrap interval over episodes; one seed, so the interval says nothing of seed-to-seed spread.",
        "",
        "| world | flown in | " + " | ".join(list(DESIGN["arms"]) + DESIGN["baselines"]) + " |",
        "|---|---|" + "---|" * (len(DESIGN["arms"]) + len(DESIGN["baselines"])),
    ]
    table = {}
    for world, place in places:
        cells = []
        for who in [f"{a}-{world}" for a in DESIGN["arms"]] + DESIGN["baselines"]:
            vals = [load_json(result_path(out, who, s, place)) for s in DESIGN["seeds"]
                    if os.path.exists(result_path(out, who, s, place))]
            if not vals:
                cells.append("(not run)")
                continue
            r = vals[0]
            _, lo, hi = _interval(r)
            table[(who, place)] = r
            cells.append(f"{r['success_rate']:.2f} [{lo:.2f}, {hi:.2f}] (c {r['collision_rate']:.2f}, t {r['timeout_rate']:.2f}; SPL {r['spl']:.2f})")
        lines.append(f"| {world} | {place} | " + " | ".join(cells) + " |")
    # The drop rule, on fresh layouts.
    behind = []
    for arm in DESIGN["arms"]:
        gaps = []
        for world in DESIGN["worlds"]:
            place = f"{world}-fresh"
            got = {a: table.get((f"{a}-{world}", place)) for a in DESIGN["arms"]}
            if any(v is None for v in got.values()):
                gaps = None
                break
            best = max(v["success_rate"] for v in got.values())
            gaps.append(best - got[arm]["success_rate"] > 0.20)
        if gaps is not None and all(gaps):
            behind.append(arm)
    lines += ["", "## The drop rule (from the design)", "", f"Rule: {DESIGN['drop_rule']}.",
              "Clearly behind: " + (", ".join(behind) if behind else "none") + "."]
    note = commit_note(out)
    if note:
        lines += ["", f"Trained and flown by the binary of commit {note.split()[0]}."]
    write_text(os.path.join(out, "MEMORY.md"), "\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    design_run_report(__doc__, DESIGN, run, report, "reppo-memory", repo_path("docs", "results", "memory"))


if __name__ == "__main__":
    main()
