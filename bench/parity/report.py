"""docs/results/PARITY.md from the per-run files of bench/parity/parity.py.

Everything in the page is computed from the committed per-run JSON files, so anyone can
recompute it: `python -m bench.parity.parity report --out docs/results/parity --md
docs/results/PARITY.md` (numpy, and matplotlib for the figure).

Statistics are the study's design (crates/lab/src/stats.rs, `reppo.stats.bootstrap`): the
mean over seeds of each seed's held-out success rate, with a two-level bootstrap 95%
interval (seeds, then episodes within each drawn seed; 4000 resamples). A difference
between two learners is bootstrapped the same way, each side resampled independently,
which needs the resampled means themselves: so the bootstrap is done here, in numpy
(its draws are numpy's, not the Rust one's Pcg64, and its quantiles numpy's: the
committed report's intervals come from this code and regenerate byte for byte). With five seeds an
interval is coarse; the page says "no difference shown" when the difference's interval
contains 0, not "equal".
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

RESAMPLES = 4000


def _load(out: Path) -> list[dict]:
    runs = []
    for path in sorted(out.glob("*.json")):
        r = json.loads(path.read_text())
        r["_file"] = path.name
        runs.append(r)
    return runs


def _episodes(rate: float, n: int) -> np.ndarray:
    """Per-episode successes (1/0) of a seed whose rate over `n` episodes is `rate`:
    only the count matters to a bootstrap, not the order."""
    k = int(round(rate * n))
    return np.array([1.0] * k + [0.0] * (n - k))


def _boot(per_seed: list[np.ndarray], rng: np.random.Generator) -> np.ndarray:
    """RESAMPLES two-level bootstrap means of the mean over seeds of per-seed means."""
    k = len(per_seed)
    stats = np.empty(RESAMPLES)
    for i in range(RESAMPLES):
        total = 0.0
        for j in rng.integers(0, k, size=k):
            v = per_seed[j]
            total += v[rng.integers(0, len(v), size=len(v))].mean()
        stats[i] = total / k
    return stats


def _estimate(per_seed: list[np.ndarray], seed: int) -> tuple[float, float, float, np.ndarray]:
    stats = _boot(per_seed, np.random.default_rng(seed))
    mean = float(np.mean([v.mean() for v in per_seed]))
    return mean, float(np.quantile(stats, 0.025)), float(np.quantile(stats, 0.975)), stats


def _fmt(mean: float, lo: float, hi: float) -> str:
    return f"{mean:.2f} [{lo:.2f}, {hi:.2f}]"


def _diag(run: dict) -> dict:
    """Mean of each diagnostic over the last quarter of a run's updates."""
    rows = run["curve"][-max(1, len(run["curve"]) // 4):]
    out = {}
    for key in ("approx_kl", "clipfrac", "entropy", "explained_variance"):
        vals = [r[key] for r in rows if r.get(key) is not None]
        out[key] = float(np.mean(vals)) if vals else float("nan")
    return out


def _curve(run: dict, bin_steps: int, budget: int) -> np.ndarray:
    """Training success rate in bins of `bin_steps` environment steps (episodes that
    ended in the bin, pooled over its updates); NaN where no episode ended."""
    edges = np.arange(0, budget + bin_steps, bin_steps)
    wins = np.zeros(len(edges) - 1)
    ended = np.zeros(len(edges) - 1)
    for r in run["curve"]:
        if r.get("success_rate") is None or not r.get("episodes"):
            continue
        b = min(int((r["global_step"] - 1) // bin_steps), len(wins) - 1)
        wins[b] += r["success_rate"] * r["episodes"]
        ended[b] += r["episodes"]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(ended > 0, wins / ended, np.nan)


def _figure(runs: list[dict], design: dict, path: Path, worlds: list[str], learners: list[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    budget = design["steps"]
    bin_steps = budget // 30
    x = (np.arange(30) + 0.5) * bin_steps / 1e6
    fig, axes = plt.subplots(1, len(worlds), figsize=(5 * len(worlds), 3.6), squeeze=False)
    for ax, world in zip(axes[0], worlds):
        for learner in learners:
            cs = [_curve(r, bin_steps, budget)[:30] for r in runs
                  if r["learner"] == learner and r["world"] == world]
            if not cs:
                continue
            c = np.vstack(cs)
            with np.errstate(invalid="ignore"):
                m = np.nanmean(c, axis=0)
            line, = ax.plot(x, m, label=f"{learner} ({len(cs)} seeds)")
            for row in c:
                ax.plot(x, row, color=line.get_color(), alpha=0.2, linewidth=0.8)
        ax.set_title(f"world {world}")
        ax.set_xlabel("environment steps (millions)")
        ax.set_ylabel("training success rate")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)


def write_report(out: Path, md: Path, design: dict) -> None:
    """Writes `md` (and the learning-curve figure beside it) from the runs in `out`."""
    from . import parity  # the design's ablations and worlds

    runs = _load(out)
    if not runs:
        raise SystemExit(f"no per-run files in {out}: run `python -m bench.parity.parity design --out {out}` first")
    n = design["eval_episodes"]
    lines = ["# Parity with Stable-Baselines3 (issue 21, step 0)", ""]
    lines += [
        "SB3's `PPO` and this project's learner, trained on the same env (`reppo/UAV-B-v0`, "
        "DRPAR observations) with the same settings, network shape and initialisation "
        "(`--recipe sb3`, recipes/sb3.toml), each flown on the same held-out episodes. "
        "Generated by `python -m bench.parity.parity report --out docs/results/parity "
        "--md docs/results/PARITY.md` from the per-run files in `docs/results/parity/`; "
        "the harness and its design are in `bench/parity/parity.py`.",
        "",
        "## Design (committed before the results)",
        "",
        f"- learners: {', '.join(design['learners'])}; worlds: {', '.join(design['worlds'])} "
        "(`b`: Scenario B as the paper sets it; `b-far`: the same arena with targets at least "
        f"{parity.WORLDS['b-far']['kwargs'].get('spawn_min_distance', '?')} m from the start)",
        f"- seeds {design['seeds'][0]}..{design['seeds'][-1]}, {design['steps']:,} environment "
        f"steps each, {n} held-out evaluation episodes per run (the episodes of eval seed "
        f"{design['eval_seed_offset']} + seed; no training episode is one of them)",
        "- metric: held-out success rate, mean action (the policy's deterministic action) "
        "and sampled action; mean over seeds with a two-level bootstrap 95% interval",
        "- ablations (our learner with one difference put back, world "
        f"{', '.join(parity.ABLATION_WORLDS)}): "
        + "; ".join(f"`{k}`" for k in parity.ABLATIONS),
        "",
    ]
    commits = sorted({r.get("commit", "unknown") for r in runs})
    lines += [f"Commits the runs were made from: {', '.join(f'`{c[:10]}`' for c in commits)}.", ""]

    def cell_runs(learner, world):
        return sorted((r for r in runs if r["learner"] == learner and r["world"] == world),
                      key=lambda r: r["seed"])

    def per_seed(rs, mode):
        return [_episodes(r["eval"][mode]["success_rate"], n) for r in rs]

    # Main table and the difference per world.
    lines += ["## Held-out success", "",
              "| world | learner | seeds | mean action | sampled action | train seconds (median) |",
              "|---|---|---:|---|---|---:|"]
    diffs = []
    boot = {}
    for wi, world in enumerate(design["worlds"]):
        for li, learner in enumerate(design["learners"]):
            rs = cell_runs(learner, world)
            if not rs:
                lines.append(f"| {world} | {learner} | 0 | (not run yet) | | |")
                continue
            row = []
            for mi, mode in enumerate(("mean", "sampled")):
                e = _estimate(per_seed(rs, mode), 1000 * wi + 10 * li + mi)
                boot[(learner, world, mode)] = e
                row.append(_fmt(*e[:3]))
            secs = float(np.median([r["train_seconds"] for r in rs]))
            lines.append(f"| {world} | {learner} | {len(rs)} | {row[0]} | {row[1]} | {secs:.0f} |")
        for mode in ("mean", "sampled"):
            a, b = boot.get(("reppo", world, mode)), boot.get(("sb3", world, mode))
            if a and b:
                d = a[3] - b[3]
                diffs.append((world, mode, a[0] - b[0], float(np.quantile(d, 0.025)),
                              float(np.quantile(d, 0.975))))
    lines += ["", "Train seconds are wall-clock on the machine named in each run file, "
              "with other work sharing its cores: context, not a benchmark (BENCHMARKS.md "
              "has the controlled throughput figures).", ""]
    lines += ["## Verdict", "", "| world | action | reppo - sb3 | reading |", "|---|---|---|---|"]
    for world, mode, m, lo, hi in diffs:
        if lo > 0:
            reading = "ours higher"
        elif hi < 0:
            reading = "SB3 higher"
        else:
            reading = "no difference shown (interval contains 0)"
        lines.append(f"| {world} | {mode} | {_fmt(m, lo, hi)} | {reading} |")
    if not diffs:
        lines.append("| | | | both learners' runs are needed |")
    lines.append("")

    # Diagnostics side by side.
    lines += ["## Diagnostics (mean over the last quarter of updates, then over seeds)", "",
              "| world | learner | approx_kl | clipfrac | entropy | explained_variance |",
              "|---|---|---:|---:|---:|---:|"]
    for world in design["worlds"]:
        for learner in (design["learners"] + [f"reppo-{v}" for v in parity.ABLATIONS]
                        + list(parity.RECURRENT)):
            rs = cell_runs(learner, world)
            if not rs:
                continue
            d = [_diag(r) for r in rs]
            vals = [float(np.nanmean([x[k] for x in d])) for k in
                    ("approx_kl", "clipfrac", "entropy", "explained_variance")]
            lines.append(f"| {world} | {learner} | {vals[0]:.4f} | {vals[1]:.3f} | "
                         f"{vals[2]:.2f} | {vals[3]:.2f} |")
    lines += ["", "SB3 logs the entropy of its Gaussian as `-train/entropy_loss`; both "
              "learners compute approx_kl as the (ratio - 1) - log ratio estimator and "
              "clipfrac as the share of |ratio - 1| > clip.", ""]

    # Ablations.
    lines += ["## Ablations: what each difference from the old defaults costs", "",
              "Our learner with the parity settings but one setting as the paper's defaults "
              "had it, against the full parity settings in the same world and seeds.", "",
              "| world | variant | seeds | mean action | difference to `reppo` |",
              "|---|---|---:|---|---|"]
    for wi, world in enumerate(parity.ABLATION_WORLDS):
        base = cell_runs("reppo", world)
        for vi, variant in enumerate(parity.ABLATIONS):
            rs = cell_runs(f"reppo-{variant}", world)
            if not rs:
                lines.append(f"| {world} | {variant} | 0 | (not run yet) | |")
                continue
            e = _estimate(per_seed(rs, "mean"), 5000 + 100 * wi + vi)
            diff = ""
            if base:
                b = boot.get(("reppo", world, "mean")) or _estimate(per_seed(base, "mean"), 7)
                d = e[3] - b[3]
                diff = _fmt(e[0] - b[0], float(np.quantile(d, 0.025)), float(np.quantile(d, 0.975)))
            lines.append(f"| {world} | {variant} | {len(rs)} | {_fmt(*e[:3])} | {diff} |")
    lines.append("")
    for variant, change in parity.ABLATIONS.items():
        lines.append(f"- `{variant}`: {json.dumps(change, sort_keys=True)}")
    lines.append("")

    # The recurrent question.
    lines += ["## The recurrent body: shared or separate critic", "",
              "RE-PPO's OMI body (GRU 128, DRPAR) with the parity settings except minibatches "
              "of 32 sequences of 16 steps; its critic shares the actor's body (the paper's "
              "network) or has its own copy (`separate_critic`, sb3-contrib's RecurrentPPO "
              "default). Differences are against the memoryless `reppo` parity runs in the "
              "same world and seeds.", "",
              "| world | learner | seeds | mean action | sampled action | mean action - `reppo` |",
              "|---|---|---:|---|---|---|"]
    for wi, world in enumerate(parity.RECURRENT_WORLDS):
        rec = {}
        for li, learner in enumerate(parity.RECURRENT):
            rs = cell_runs(learner, world)
            if not rs:
                lines.append(f"| {world} | {learner} | 0 | (not run yet) | | |")
                continue
            e = _estimate(per_seed(rs, "mean"), 8000 + 100 * wi + li)
            es = _estimate(per_seed(rs, "sampled"), 8500 + 100 * wi + li)
            rec[learner] = e
            diff = ""
            b = boot.get(("reppo", world, "mean"))
            if b:
                d = e[3] - b[3]
                diff = _fmt(e[0] - b[0], float(np.quantile(d, 0.025)), float(np.quantile(d, 0.975)))
            lines.append(f"| {world} | {learner} | {len(rs)} | {_fmt(*e[:3])} | {_fmt(*es[:3])} | {diff} |")
        names = list(parity.RECURRENT)
        if all(n in rec for n in names[:2]):
            d = rec[names[1]][3] - rec[names[0]][3]
            lines += ["", f"{names[1]} - {names[0]} in {world} (mean action): "
                      + _fmt(rec[names[1]][0] - rec[names[0]][0], float(np.quantile(d, 0.025)),
                             float(np.quantile(d, 0.975))) + "."]
    lines.append("")

    # Per-run scores.
    lines += ["## Per run", "",
              "| learner | world | seed | success (mean) | success (sampled) | collision (mean) "
              "| timeout (mean) | steps | train s | commit |",
              "|---|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in sorted(runs, key=lambda r: (r["learner"], r["world"], r["seed"])):
        e, s = r["eval"]["mean"], r["eval"]["sampled"]
        lines.append(
            f"| {r['learner']} | {r['world']} | {r['seed']} | {e['success_rate']:.2f} | "
            f"{s['success_rate']:.2f} | {e['collision_rate']:.2f} | {e['timeout_rate']:.2f} | "
            f"{r['steps']:,} | {r['train_seconds']:.0f} | `{r.get('commit', 'unknown')[:10]}` |")
    cross = [r for r in runs if "mean_rust" in r["eval"]]
    agree = sum(abs(r["eval"]["mean_rust"]["success_rate"] - r["eval"]["mean"]["success_rate"]) < 1e-12
                for r in cross)
    lines += ["", f"Cross-check: for {agree} of {len(cross)} of our runs, the Rust evaluator's "
              "success rate on the same episodes equals the Gymnasium flight's.", ""]

    # The hand-written reading, kept beside the report (written after the results).
    notes = md.with_name("parity_notes.md")
    if notes.exists():
        lines += ["## Reading (hand-written, from the tables above)", "",
                  notes.read_text().strip(), ""]

    fig = md.with_name("parity_curves.png")
    _figure(runs, design, fig, design["worlds"], design["learners"])
    lines += ["## Learning curves", "",
              f"![training success rate per learner and world]({fig.name})", "",
              "Training success rate (episodes that ended in each 1/30 of the budget), mean "
              "over seeds in bold, each seed faint.", ""]
    md.write_text("\n".join(lines))
    print(f"wrote {md} and {fig}")
