"""An exploration (one seed; a lead for a design, not a result): does training on denser
forests and clutter carry the memoryless generalist into the dense example scenes?

The forest-density diagnosis (bench/generalist/density.py, DENSITY in GUIDED.md) found the
learned pilots' success falling from 0.97-0.99 at the forest generator's default density
(1.5 trunks per 100 m^2) to 0.20-0.22 at 6.0, where `frontier` still flies 0.93; the
example forest is about 5.6. This run adds three denser worlds to version 3's nine (the
forest at densities 3.0 and 6.0, the clutter at 3.0: twelve worlds, equal weights) and
trains version 3's pilot (DRPAR-PPO, `strong-novelty-ppo`, no guide) for version 3's 13.5M
steps on seed 1, then flies version 3's places. It was designed after the example scenes
were looked at (they motivated it), so its example-forest number is not a held-out result;
the others' (maze, footprints, grove, the families, the rungs) are as clean as version 3's.
Committed before its run.

    python -m bench.generalist.dense run --bin BINARY --work DIR [--commit SHA]
"""

from __future__ import annotations

import argparse
import os

from bench.common import add_commit, load_json, repo_path, train_run, write_json, write_text
from bench.generalist import generalist as v1
from bench.generalist import v3

OUT = repo_path("docs", "results", "generalist-guided", "dense")
DESIGN = {
    "added_worlds": [("forest-d30", "forest", 3.0), ("forest-d60", "forest", 6.0), ("clutter-d30", "clutter", 3.0)],
    "method": "drpar-ppo",
    "recipe": "strong-novelty-ppo",
    "budget": v3.DESIGN["budget"],
    "seed": 1,
    "compared_with": "version 3's seed 1 (docs/results/generalist-v3/runs/v3-none-fixed-s1), the same places and episodes",
}


def mixture_text():
    text = v1.mixture_text(None).rstrip("\n") + "\n"
    for name, scenario, density in DESIGN["added_worlds"]:
        text += f'\n[[worlds]]\nname = "{name}"\nscenario = "{scenario}"\nworld = {{ density = {density} }}\n'
    return text


def training_summary(folder):
    """Each world's training success (metrics.csv's `worlds/<name>/success_rate`) as the
    mean over the 50 updates before a quarter, a half and the end of the run."""
    import csv

    with open(os.path.join(folder, "metrics.csv")) as f:
        rows = list(csv.DictReader(f))
    keys = [k for k in rows[0] if k.startswith("worlds/") and k.endswith("/success_rate")]
    out = {}
    for i in (len(rows) // 4, len(rows) // 2, len(rows) - 1):
        window = rows[max(0, i - 50):i + 1]
        means = {}
        for k in keys:
            v = [float(r[k]) for r in window if r[k] not in ("", "NaN", "nan")]
            means[k.split("/")[1]] = round(sum(v) / len(v), 3) if v else None
        out[rows[i]["global_step"]] = means
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.generalist.dense", description=__doc__.split("\n\n")[0])
    p.add_argument("cmd", choices=["run", "design"])
    p.add_argument("--bin")
    p.add_argument("--work")
    p.add_argument("--commit")
    a = p.parse_args(argv)
    if a.cmd == "design":
        print(DESIGN)
        return 0
    work = os.path.abspath(a.work)
    os.makedirs(work, exist_ok=True)
    if a.commit:
        add_commit(OUT, a.commit)
    seed = DESIGN["seed"]
    name = f"dense-s{seed}"
    folder = os.path.join(work, name)
    mix = os.path.join(work, "mix-dense.toml")
    write_text(mix, mixture_text())
    train_run(a.bin, folder, ["--recipe", DESIGN["recipe"], "--worlds", mix, "--method", DESIGN["method"],
                              "--seed", str(seed), "--eval-seed", str(1000 + seed), "--eval-episodes", "100",
                              "--steps", str(DESIGN["budget"]), "--threads", "1"])
    write_json(os.path.join(OUT, name, "training.json"), training_summary(folder))
    # Version 3's places without a map (its arm `none`), the run's own mixture last.
    places = [(pl, args) for pl, args in v3.places(work, "none") if pl != "mixture-fresh"]
    places.append(("mixture-fresh", ["--worlds", mix]))
    for path in v3.fly_places(a.bin, folder, seed, places, "mean", os.path.join(OUT, name),
                              {"run": name, "seed": seed, "commit": a.commit}):
        print(f"{os.path.basename(path)}: {load_json(path)['success_rate']:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
