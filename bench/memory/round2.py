"""The memory ablation's second round (issue 42, items 2-3): the map window read by its own
MLP beside the GRU (OMI's `map` option, docs/ENVIRONMENT.md section 14), where round one's
window read with the state did not help; and the window in `b-dense`, the one rung still
short of 0.90. Written, with its rules, before any of its runs.

    python -m bench.memory.round2 design
    python -m bench.memory.round2 run --bin BINARY --work DIR [--jobs 2] [--commit SHA]
    python -m bench.memory.round2 report [--out docs/results/memory]

Part A trains the new arm in round one's worlds with round one's recipe, budget, seed and
held-out episodes, so its rows sit beside round one's (bench/memory/ablation.py, the same
per-run file format in the same folder). Part B takes the committed configs of the study
under `strong-novelty` (docs/results/novelty-study/runs/b-dense) and changes one thing, the
map observation (and, for the recurrent arm, the map MLP), so each run has a twin in the
study: same method, seed, budget, world and held-out episodes. ``run`` resumes; ``report``
writes MEMORY-2.md from the per-run files alone.
"""

from __future__ import annotations

import json
import os

from bench.common import add_commit, commit_note, design_run_report, load_json, rates, repo_path, reppo, run_parallel, train_run, write_json, write_text
from bench.memory import ablation

DESIGN = {
    "version": 2,
    "map": ablation.DESIGN["map"],
    # arm -> (method, recipe, map MLP widths). The window is on in every arm here.
    "arms": {
        "gru+mapnet": ("re-ppo", "strong-novelty", [128, 64]),
        "map": ("drpar-ppo", "strong-novelty-ppo", None),
    },
    "part_a": {
        "arms": ["gru+mapnet"],
        "worlds": ablation.DESIGN["worlds"],
        "seeds": [1],
        "budget": ablation.DESIGN["budget"],
        "eval": "round one's: 100 episodes of seed 1000 + the training seed, mean action, fresh layouts and the example scene",
        "compared_with": "round one's arms and baselines on the same episodes (docs/results/memory/MEMORY.md)",
    },
    "part_b": {
        "world": "b-dense",
        # arm -> seeds; each run is the study's run of that method and seed with the map on.
        "runs": {"map": [1, 2, 3], "gru+mapnet": [1]},
        "study": "docs/results/novelty-study/runs/b-dense",
        "budget": "the study's 1,500,000 steps",
        "eval": "the study's: 100 episodes of eval seed 1000 + the training seed, mean action",
    },
    # Fixed before the runs.
    "rules": [
        "Part A: gru+mapnet goes to three seeds (round three) unless it is clearly behind by round one's drop rule (success on fresh layouts > 0.20 below the best arm's of both rounds in both worlds).",
        "Part A: the map MLP 'helps' only where its success on the same episodes is above both round one's gru and gru+map arms with non-overlapping 95% intervals; otherwise the reading is 'no evidence'.",
        "Part B: the goal (issue 42) is the best b-dense specialist with the map memory at >= 0.90 IQM over three seeds; the map arm's IQM and P(map > study's DRPAR-PPO) over its three seeds decide it; gru+mapnet at one seed is exploratory.",
    ],
    "bootstrap_seed": 43,
}

STUDY_NAMES = {"map": "drpar-ppo-b-ASN-s{}", "gru+mapnet": "re-ppo-b-ASN-s{}"}


def with_map(text, map_mlp):
    """A config's text with the map observation on (and OMI's map MLP where given)."""
    m = DESIGN["map"]
    if map_mlp:
        head = "[net.body]\nkind = \"omi\"\n"
        if head not in text:
            raise SystemExit("the config has no OMI body to give a map MLP")
        text = text.replace(head, head + f"map = {json.dumps(map_mlp)}\n", 1)
    return text.rstrip("\n") + f"\n\n[sim.map]\nwindow = {m['window']}\ncell = {m['cell']}\n"


def part_a_run(binary, work, arm, world, seed):
    method, recipe, map_mlp = DESIGN["arms"][arm]
    folder = os.path.join(work, ablation.run_name(arm, world, seed))

    def config():
        text = reppo(binary, "train", "--recipe", recipe, "--scenario", world, "--method", method,
                     "--seed", str(seed), "--steps", str(DESIGN["part_a"]["budget"]),
                     "--eval-seed", str(1000 + seed), "--eval-episodes", "100", "--print-config")
        path = folder + ".toml"
        write_text(path, with_map(text, map_mlp))
        return ["--config", path]

    train_run(binary, folder, config)
    return folder


def part_b_run(binary, work, arm, seed):
    _, _, map_mlp = DESIGN["arms"][arm]
    source = repo_path(DESIGN["part_b"]["study"], STUDY_NAMES[arm].format(seed))
    folder = os.path.join(work, "b-dense", f"{arm.replace('+', '-')}-b-dense-s{seed}")

    def config():
        with open(os.path.join(source, "config.toml")) as f:
            text = f.read()
        path = folder + ".toml"
        os.makedirs(os.path.dirname(path), exist_ok=True)
        write_text(path, with_map(text, map_mlp))
        return ["--config", path]

    train_run(binary, folder, config)
    return folder, source


def keep_b(out, arm, seed, folder):
    """The run's own held-out evaluation (the study's episodes) as a per-run file."""
    path = ablation.result_path(out, f"{arm}-b-dense", seed, "b-dense")
    if not os.path.exists(path):
        e = load_json(os.path.join(folder, "eval.json"))
        keep = rates(e, "spl")
        keep["outcomes"] = "".join(r["outcome"][0] for r in e["results"])
        write_json(path, {"who": f"{arm}-b-dense", "seed": seed, "place": "b-dense", **keep}, newline=True)
    return f"{arm} b-dense s{seed}: success {load_json(path)['success_rate']:.2f}"


def run(args):
    os.makedirs(args.work, exist_ok=True)
    if args.commit:
        add_commit(args.out, args.commit)
    jobs = []
    a = DESIGN["part_a"]
    for seed in a["seeds"]:
        for world in a["worlds"]:
            for arm in a["arms"]:
                def job(arm=arm, world=world, seed=seed):
                    folder = part_a_run(args.bin, args.work, arm, world, seed)
                    return "\n".join(ablation.evaluate(args.bin, args.out, args.work, f"{arm}-{world}", seed, world, w, folder)
                                     for w in ablation.DESIGN["eval"]["where"][world])
                jobs.append(job)
    for arm, seeds in DESIGN["part_b"]["runs"].items():
        for seed in seeds:
            def job(arm=arm, seed=seed):
                folder, _ = part_b_run(args.bin, args.work, arm, seed)
                return keep_b(args.out, arm, seed, folder)
            jobs.append(job)
    run_parallel(jobs, args.jobs)


def _cell(r):
    _, lo, hi = ablation._interval(r)
    return f"{r['success_rate']:.2f} [{lo:.2f}, {hi:.2f}] (c {r['collision_rate']:.2f}, t {r['timeout_rate']:.2f}; SPL {r['spl']:.2f})"


def _study(arm, seed):
    e = load_json(repo_path(DESIGN["part_b"]["study"], STUDY_NAMES[arm].format(seed), "eval.json"))
    return {"success_rate": e["success_rate"], "collision_rate": e["collision_rate"],
            "timeout_rate": e["timeout_rate"], "spl": e["spl"],
            "outcomes": "".join(r["outcome"][0] for r in e["results"])}


def report(out):
    from reppo.stats import iqm_interval, poi_interval

    get = lambda who, seed, place: (load_json(p) if os.path.exists(p := ablation.result_path(out, who, seed, place)) else None)  # noqa: E731
    lines = [
        "# Memory ablation, round two: a map MLP beside the GRU, and the map in b-dense",
        "",
        "Made by `python -m bench.memory.round2 report` from the per-run files in this folder;",
        "the design and its rules (committed before the runs) are `python -m bench.memory.round2 design`.",
        "`gru+mapnet` is RE-PPO under `strong-novelty` whose OMI reads the map window "
        f"({DESIGN['map']['window']} x {DESIGN['map']['window']} cells of {DESIGN['map']['cell']} m) through its own MLP "
        f"{DESIGN['arms']['gru+mapnet'][2]} beside the ray and state embeddings; round one's `gru+map` read it with the state.",
        "",
        "## Part A: round one's worlds, seed 1, 3,000,000 steps",
        "",
        "Success with a 95% bootstrap interval over the 100 held-out episodes (the same episodes in every column).",
        "",
        "| world | flown in | gru | gru+map | gru+mapnet | best of round one | frontier |",
        "|---|---|---|---|---|---|---|",
    ]
    verdicts = []
    for world in DESIGN["part_a"]["worlds"]:
        for w in ablation.DESIGN["eval"]["where"][world]:
            place = ablation.where_name(world, w)
            rows = {a: get(f"{a}-{world}", 1, place) for a in ablation.DESIGN["arms"]}
            new = get(f"gru+mapnet-{world}", 1, place)
            best = max((a for a in rows if rows[a]), key=lambda a: rows[a]["success_rate"], default=None)
            fr = get("frontier", 1, place)
            cell = lambda r: _cell(r) if r else "(not run)"  # noqa: E731
            best_cell = f"{best} {rows[best]['success_rate']:.2f}" if best else "(not run)"
            lines.append(f"| {world} | {place} | {cell(rows['gru'])} | {cell(rows['gru+map'])} | {cell(new)} | "
                         f"{best_cell} | {cell(fr)} |")
            if new and rows["gru"] and rows["gru+map"]:
                lo = ablation._interval(new)[1]
                helps = all(lo > ablation._interval(rows[a])[2] for a in ("gru", "gru+map"))
                verdicts.append(f"{place}: {'helps' if helps else 'no evidence'}")
    fresh = {}
    for world in DESIGN["part_a"]["worlds"]:
        place = f"{world}-fresh"
        every = {a: get(f"{a}-{world}", 1, place) for a in list(ablation.DESIGN["arms"]) + ["gru+mapnet"]}
        if all(every.values()):
            fresh[world] = max(v["success_rate"] for v in every.values()) - every["gru+mapnet"]["success_rate"] > 0.20
    lines += ["", "By the rules:", ""]
    lines += [f"- the map MLP on {v}" for v in verdicts]
    if len(fresh) == len(DESIGN["part_a"]["worlds"]):
        lines.append("- `gru+mapnet` " + ("is clearly behind: not run at three seeds" if all(fresh.values())
                                         else "is not clearly behind: it goes to three seeds in round three"))
    lines += [
        "",
        "## Part B: `b-dense` with the map, each run beside its twin in the study under `strong-novelty`",
        "",
        "Each run is the study's committed config of that method and seed with `[sim.map]` added (and, for",
        "`gru+mapnet`, the map MLP); the same 100 held-out episodes as its twin, 1,500,000 steps.",
        "",
        "| arm | seed | with the map | the study's twin (no map) |",
        "|---|---|---|---|",
    ]
    per = {}
    for arm, seeds in DESIGN["part_b"]["runs"].items():
        for seed in seeds:
            r = get(f"{arm}-b-dense", seed, "b-dense")
            twin = _study(arm, seed)
            lines.append(f"| {arm} | {seed} | {_cell(r) if r else '(not run)'} | {_cell(twin)} |")
            if r:
                per.setdefault(arm, []).append((r, twin))
    runs = per.get("map", [])
    if len(runs) == len(DESIGN["part_b"]["runs"]["map"]):
        ours = [[r["success_rate"] for r, _ in runs]]
        theirs = [[t["success_rate"] for _, t in runs]]
        iqm = iqm_interval(ours, DESIGN["bootstrap_seed"])
        twin_iqm = iqm_interval(theirs, DESIGN["bootstrap_seed"])
        p = poi_interval(ours, theirs, DESIGN["bootstrap_seed"])
        lines += [
            "",
            f"The map arm over its three seeds: success IQM {iqm[0]:.2f} [{iqm[1]:.2f}, {iqm[2]:.2f}] against the study's "
            f"DRPAR-PPO {twin_iqm[0]:.2f} [{twin_iqm[1]:.2f}, {twin_iqm[2]:.2f}]; P(map > no map) {p[0]:.2f} [{p[1]:.2f}, {p[2]:.2f}].",
            f"The issue's goal, b-dense >= 0.90 with the map memory: {'met' if iqm[0] >= 0.90 else 'not met'}.",
        ]
    note = commit_note(out)
    if note:
        lines += ["", "Trained and flown by the binaries of the commits in COMMIT."]
    write_text(os.path.join(out, "MEMORY-2.md"), "\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    design_run_report(__doc__, DESIGN, run, report, "reppo-memory", repo_path("docs", "results", "memory"))


if __name__ == "__main__":
    main()
