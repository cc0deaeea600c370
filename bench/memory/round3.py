"""The memory ablation's third round (issue 42, item 3): seeds 2 and 3 of every arm of rounds
one and two in their worlds, so that each arm has three seeds, and the rule that picks the
memory of the generalist (version 3). Written, with its rules, before any of its runs.

    python -m bench.memory.round3 design
    python -m bench.memory.round3 run --bin BINARY --work DIR [--jobs 2] [--commit SHA]
    python -m bench.memory.round3 report [--out docs/results/memory]

Every run is trained exactly as its seed-1 twin of round one (bench/memory/ablation.py: the
arm's method, recipe, map window, 3,000,000 steps) or round two (``gru+mapnet``,
bench/memory/round2.py), and flown the same way: 100 held-out episodes of seed 1000 + the
training seed, mean action, on fresh layouts of its generator and, zero-shot, in the
committed example scene of its kind. The per-run files go beside rounds one and two's, in
their format, so seed 1 comes from those rounds. ``run`` does the memoryless arms first
(minutes each), then the recurrent ones seed by seed, and resumes; ``report`` writes
MEMORY-3.md from the per-run files alone. Not in this round (the issue's further worlds:
blocks, clutter, two B rungs): a later round, once this one has named the survivors.
"""

from __future__ import annotations

import os

from bench.common import add_commit, commit_note, design_run_report, load_json, repo_path, run_parallel, write_text
from bench.memory import ablation, round2

#: Every arm of the two rounds, cheapest first (the order ties are broken in).
ARMS = ["none", "map", "gru", "gru+map", "gru+mapnet"]

DESIGN = {
    "version": 3,
    "arms": ARMS,
    "worlds": ablation.DESIGN["worlds"],
    "seeds": [2, 3],
    "seed_1_from": "rounds one (none, map, gru, gru+map) and two (gru+mapnet)",
    "budget": ablation.DESIGN["budget"],
    "eval": "round one's: 100 episodes of seed 1000 + the training seed, mean action, fresh layouts and the example scene",
    "baselines": ablation.DESIGN["baselines"],
    # Fixed before the runs.
    "rules": [
        "An arm's score is the mean over the four places (maze-fresh, scene-maze, forest-fresh, scene-forest) of its success IQM over seeds 1-3 (mean action).",
        "The winner is the cheapest arm whose score is at least the best score minus 0.02 (cheapest first: none, map, gru, gru+map, gru+mapnet; scores rounded to 1e-9 before comparing). The winner is the memory of the generalist, version 3. (Worded so on 2026-12-25, after a review found the first wording, 'an arm within 0.02 of a cheaper arm's score loses to it', ambiguous when such losses chain; by then the memoryless arms' seeds 2-3 had finished (their per-run lines were in the run's log) but no recurrent arm's, and no score had been computed.)",
        "Beside it, per place, P(arm > none) over the three seeds with its 95% interval: 'helps' where the interval lies above 0.5, 'hurts' where below, else 'undecided'.",
    ],
    "bootstrap_seed": 43,
}


def places():
    return [(world, w, ablation.where_name(world, w)) for world in DESIGN["worlds"] for w in ablation.DESIGN["eval"]["where"][world]]


def train_one(binary, work, arm, world, seed):
    if arm == "gru+mapnet":
        return round2.part_a_run(binary, work, arm, world, seed)
    return ablation.train_arm(binary, work, arm, world, seed)


def run(args):
    os.makedirs(args.work, exist_ok=True)
    if args.commit:
        add_commit(args.out, args.commit)
    todo = [(a, w, s) for s in DESIGN["seeds"] for a in ARMS for w in DESIGN["worlds"]]
    recurrent = lambda a: ablation.DESIGN["arms"].get(a, ("re-ppo",))[0] == "re-ppo"  # noqa: E731
    todo.sort(key=lambda t: (recurrent(t[0]), t[2]))
    jobs = []
    for b in DESIGN["baselines"]:
        for seed in DESIGN["seeds"]:
            for world, w, _ in places():
                jobs.append(lambda b=b, world=world, seed=seed, w=w: ablation.evaluate(args.bin, args.out, args.work, b, seed, world, w))
    for arm, world, seed in todo:
        def job(arm=arm, world=world, seed=seed):
            folder = train_one(args.bin, args.work, arm, world, seed)
            return "\n".join(ablation.evaluate(args.bin, args.out, args.work, f"{arm}-{world}", seed, world, w, folder)
                             for w in ablation.DESIGN["eval"]["where"][world])
        jobs.append(job)
    run_parallel(jobs, args.jobs)


def report(out):
    from reppo.stats import iqm_interval, poi_interval

    seeds = [1] + DESIGN["seeds"]
    get = lambda who, seed, place: (load_json(p) if os.path.exists(p := ablation.result_path(out, who, seed, place)) else None)  # noqa: E731
    lines = [
        "# Memory ablation, round three: three seeds of every arm",
        "",
        "Made by `python -m bench.memory.round3 report` from the per-run files in this folder (seed 1 from",
        "rounds one and two); the design and its rules (committed before the runs) are",
        "`python -m bench.memory.round3 design`. Success IQM over the seeds with a 95% bootstrap interval,",
        "mean action, 100 held-out episodes per run; the seeds' own rates after it.",
        "",
        "| world | flown in | " + " | ".join(ARMS + DESIGN["baselines"]) + " |",
        "|---|---|" + "---|" * (len(ARMS) + len(DESIGN["baselines"])),
    ]
    scores, complete = {a: [] for a in ARMS}, {a: True for a in ARMS}
    per_place = {}
    for world, _, place in places():
        cells = []
        for who in [f"{a}-{world}" for a in ARMS] + DESIGN["baselines"]:
            got = [get(who, s, place) for s in seeds]
            rates = [g["success_rate"] for g in got if g]
            arm = who[: -len(world) - 1] if who.endswith(f"-{world}") else None
            if arm:
                per_place[(arm, place)] = rates if len(rates) == len(seeds) else None
            if not rates:
                cells.append("(not run)")
                if arm:
                    complete[arm] = False
                continue
            iqm, lo, hi = iqm_interval([rates], DESIGN["bootstrap_seed"]) if len(rates) > 1 else (rates[0],) * 3
            cells.append(f"{iqm:.2f} [{lo:.2f}, {hi:.2f}] ({' / '.join(f'{r:.2f}' for r in rates)})")
            if arm:
                if len(rates) == len(seeds):
                    scores[arm].append(iqm)
                else:
                    complete[arm] = False
        lines.append(f"| {world} | {place} | " + " | ".join(cells) + " |")
    done = [a for a in ARMS if complete[a] and len(scores[a]) == len(places())]
    lines += ["", "## By the rules", ""]
    for a in ARMS:
        if a in done:
            lines.append(f"- `{a}`: score {sum(scores[a]) / len(scores[a]):.3f}")
        else:
            lines.append(f"- `{a}`: not every run done")
    if len(done) == len(ARMS):
        score = {a: sum(scores[a]) / len(scores[a]) for a in ARMS}
        best = max(round(v, 9) for v in score.values())
        winner = next(a for a in ARMS if round(score[a], 9) >= round(best - 0.02, 9))
        lines.append(f"- the winner, the generalist's memory: `{winner}`")
    lines += ["", "P(arm > none) per place over the three seeds:", "", "| arm | " + " | ".join(p for _, _, p in places()) + " |",
              "|---|" + "---|" * len(places())]
    for a in ARMS[1:]:
        cells = []
        for _, _, place in places():
            x, y = per_place.get((a, place)), per_place.get(("none", place))
            if not x or not y:
                cells.append("-")
                continue
            p, lo, hi = poi_interval([x], [y], DESIGN["bootstrap_seed"])
            verdict = "helps" if lo > 0.5 else "hurts" if hi < 0.5 else "undecided"
            cells.append(f"{p:.2f} [{lo:.2f}, {hi:.2f}] {verdict}")
        lines.append(f"| {a} | " + " | ".join(cells) + " |")
    if commit_note(out):
        lines += ["", "Trained and flown by the binaries of the commits in COMMIT."]
    write_text(os.path.join(out, "MEMORY-3.md"), "\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    design_run_report(__doc__, DESIGN, run, report, "reppo-memory", repo_path("docs", "results", "memory"))


if __name__ == "__main__":
    main()
