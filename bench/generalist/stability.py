"""A stability diagnosis (one seed; a lead for a design, not a result): does an entropy
bonus stop the memoryless generalist's late decay?

Looking at the learner's own metrics (after the dense exploration, bench/generalist/dense.py,
was run and reported): in version 3's seed-1 run and in the dense run, the policy's entropy
falls from about 1.7 (log std 0) to -6.4 to -6.9 by the end (a standard deviation near
0.01 on each action), and from about 3M steps on, 55-64% of the samples of each epoch
are clipped (`clip_coef` 0.1), the mean approximate KL is 0.04-0.07 per update and the
gradient norm 13-72 against a clipping threshold of 1: PPO's trust region is gone, and in
the dense run training success fell (maze 0.56 -> 0.29, forest 0.97 -> 0.67). Every kept
recipe has `ent_coef = 0` (CleanRL's and SB3's default for continuous actions). This run
trains the dense run again (its twelve worlds, DRPAR-PPO, `strong-novelty-ppo`, 13.5M
steps, seed 1, one thread) with an entropy bonus of 0.003 and of 0.01, everything else
equal, and flies version 3's places (the dense run's).

What is compared: each arm's entropy, clip fraction, KL and training success per world over
training against the dense run's (ent_coef 0), and the held-out places' success. Designed
after looking at those metrics and at the dense run's results (so nothing here is a
held-out result for the example forest, which motivated the dense run); committed before
its runs.

    python -m bench.generalist.stability run --bin BINARY --work DIR [--arm ent-0.003] [--commit SHA]
    python -m bench.generalist.stability report [--dense-run DIR]
"""

from __future__ import annotations

import argparse
import csv
import os

from bench.common import add_commit, commit_note, load_json, repo_path, train_run, write_json, write_text
from bench.generalist import dense
from bench.generalist import v3

OUT = repo_path("docs", "results", "generalist-guided", "stability")
DESIGN = {
    "arms": {"ent-0.003": 0.003, "ent-0.01": 0.01},
    "baseline": "the dense run (docs/results/generalist-guided/dense/dense-s1): ent_coef 0, otherwise the same",
    "worlds": "the dense run's twelve (version 3's nine, the forest at 3.0 and 6.0, the clutter at 3.0)",
    "method": dense.DESIGN["method"],
    "recipe": dense.DESIGN["recipe"],
    "budget": dense.DESIGN["budget"],
    "seed": dense.DESIGN["seed"],
    "places": "version 3's, without a map (arm `none`), the run's own mixture last: 100 episodes of eval "
    "seed 1001, mean action",
    "losses": ["losses/entropy", "losses/clipfrac", "losses/approx_kl", "losses/grad_norm"],
}


def recipe_text(ent_coef: float) -> str:
    """`strong-novelty-ppo`'s recipe file with its `ent_coef` replaced."""
    text = open(repo_path("recipes", "aids", "strong-ppo-novelty.toml")).read()
    assert "\nent_coef = 0.0\n" in text
    return text.replace("\nent_coef = 0.0\n", f"\nent_coef = {ent_coef}\n")


def _metrics(folder: str) -> list[dict]:
    with open(os.path.join(folder, "metrics.csv")) as f:
        return list(csv.DictReader(f))


def _column_mean(rows: list[dict], k: str):
    """The mean of column `k` over `rows` (NaN and empty cells skipped), 5 decimals."""
    v = [float(r[k]) for r in rows if r.get(k) not in (None, "", "NaN", "nan")]
    return round(sum(v) / len(v), 5) if v else None


def loss_summary(folder: str) -> dict:
    """The mean of each loss column over eight equal spans of the run's updates."""
    rows = _metrics(folder)
    spans, out = 8, {}
    per = max(1, len(rows) // spans)
    for b in range(spans):
        chunk = rows[b * per:(b + 1) * per]
        out[chunk[-1]["global_step"]] = {k: _column_mean(chunk, k) for k in DESIGN["losses"] + ["charts/success_rate"]}
    return out


def start_summary(folder: str, updates: int = 10) -> dict:
    """The mean training success and entropy over a run's first `updates` updates (how
    the untrained pilot flies while it explores)."""
    rows = _metrics(folder)[:updates]
    out = {"updates": len(rows), "global_step": int(rows[-1]["global_step"]) if rows else 0}
    out.update({k: _column_mean(rows, k) for k in ["charts/success_rate", "charts/collision_rate", "losses/entropy"]})
    return out


def losses_table(losses: dict) -> list[str]:
    """A `loss_summary` as a markdown table, in step order."""
    lines = ["| step | entropy | clip fraction | approx KL | grad norm | training success |", "|---:|---:|---:|---:|---:|---:|"]
    for step, m in sorted(losses.items(), key=lambda kv: int(kv[0])):
        g = lambda k: "-" if m[k] is None else f"{m[k]:.3g}"  # noqa: E731
        lines.append(f"| {int(step):,} | {g('losses/entropy')} | {g('losses/clipfrac')} | {g('losses/approx_kl')} | "
                     f"{g('losses/grad_norm')} | {g('charts/success_rate')} |")
    return lines


def run(a) -> None:
    work = os.path.abspath(a.work)
    os.makedirs(work, exist_ok=True)
    if a.commit:
        add_commit(OUT, a.commit)
    seed = DESIGN["seed"]
    mix = os.path.join(work, "mix-dense.toml")
    write_text(mix, dense.mixture_text())
    for arm, ent in DESIGN["arms"].items():
        if a.arm and arm != a.arm:
            continue
        name = f"{arm}-s{seed}"
        folder = os.path.join(work, name)
        recipe = os.path.join(work, f"{arm}.recipe.toml")
        write_text(recipe, recipe_text(ent))
        train_run(a.bin, folder, ["--recipe", recipe, "--worlds", mix, "--method", DESIGN["method"],
                                  "--seed", str(seed), "--eval-seed", str(1000 + seed), "--eval-episodes", "100",
                                  "--steps", str(DESIGN["budget"]), "--threads", "1"])
        write_json(os.path.join(OUT, name, "training.json"), dense.training_summary(folder))
        write_json(os.path.join(OUT, name, "losses.json"), loss_summary(folder))
        places = [(pl, args) for pl, args in v3.places(work, "none") if pl != "mixture-fresh"]
        places.append(("mixture-fresh", ["--worlds", mix]))
        for path in v3.fly_places(a.bin, folder, seed, places, "mean", os.path.join(OUT, name),
                                  {"run": name, "seed": seed, "commit": a.commit, "ent_coef": ent}):
            print(f"{name} {os.path.basename(path)}: {load_json(path)['success_rate']:.2f}", flush=True)


def report(out: str = OUT, dense_run=None) -> None:
    """STABILITY.md in `out` (the arms' folder): the arms beside the dense run, losses over
    training and each place. `dense_run` (the dense run's folder) writes the baseline's
    losses from its metrics.csv (not committed: its run folder is not in the repository)."""
    base = os.path.join(out, "dense-s1-losses.json")
    if dense_run and os.path.exists(os.path.join(dense_run, "metrics.csv")):
        write_json(base, loss_summary(dense_run))
    seed = DESIGN["seed"]
    runs = {"ent 0 (the dense run)": (repo_path("docs", "results", "generalist-guided", "dense", "dense-s1"), base)}
    for arm in DESIGN["arms"]:
        runs[arm.replace("-", " ")] = (os.path.join(out, f"{arm}-s{seed}"), os.path.join(out, f"{arm}-s{seed}", "losses.json"))
    lines = ["# Stability: an entropy bonus against the late collapse (one seed)", "",
             "Generated by `python -m bench.generalist.stability report`; design in bench/generalist/stability.py "
             "(committed before its runs, after the metrics that motivated it were seen).", "",
             "## Over training (mean of each eighth of the updates)", ""]
    for label, (_, losses) in runs.items():
        if not os.path.exists(losses):
            continue
        lines += [f"### {label}", ""] + losses_table(load_json(losses)) + [""]
    lines += ["## Training success per world (50 updates before a quarter, a half and the end)", ""]
    for label, (folder, _) in runs.items():
        p = os.path.join(folder, "training.json")
        if not os.path.exists(p):
            continue
        t = load_json(p)
        worlds = list(next(iter(t.values())))
        lines += [f"### {label}", "", "| step | " + " | ".join(worlds) + " |", "|---:|" + "---:|" * len(worlds)]
        for step, m in sorted(t.items(), key=lambda kv: int(kv[0])):
            lines.append(f"| {int(step):,} | " + " | ".join("-" if m[w] is None else f"{m[w]:.2f}" for w in worlds) + " |")
        lines.append("")
    import tempfile

    places = [pl for pl, _ in v3.places(tempfile.mkdtemp(prefix="reppo-stability-"), "none")]
    lines += ["## Held-out places (100 episodes, mean action)", "", "| place | " + " | ".join(runs) + " |",
              "|---|" + "---:|" * len(runs)]
    for pl in places:
        cells = []
        for folder, _ in runs.values():
            p = os.path.join(folder, f"{pl}-mean.json")
            cells.append(f"{load_json(p)['success_rate']:.2f}" if os.path.exists(p) else "-")
        lines.append(f"| {pl} | " + " | ".join(cells) + " |")
    note = commit_note(out)
    if note:
        lines += ["", f"Run by the binary of commit {note.replace(chr(10), ', ')}."]
    write_text(os.path.join(out, "STABILITY.md"), "\n".join(lines) + "\n")
    print(os.path.join(out, "STABILITY.md"))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.generalist.stability", description=__doc__.split("\n\n")[0])
    p.add_argument("cmd", choices=["run", "design", "report"])
    p.add_argument("--bin")
    p.add_argument("--work")
    p.add_argument("--arm", choices=list(DESIGN["arms"]))
    p.add_argument("--commit")
    p.add_argument("--dense-run", help="the dense run's folder (its metrics.csv gives the baseline's losses)")
    a = p.parse_args(argv)
    if a.cmd == "design":
        print(DESIGN)
    elif a.cmd == "run":
        run(a)
    else:
        report(OUT, a.dense_run)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
