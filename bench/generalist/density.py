"""A diagnosis, not a result to tune on: does the learned pilots' success fall with the
forest's density? The example forest (examples/scenes/forest.toml: 200 trees in 60 m x
60 m, about 5.6 trunks per 100 m^2) is about 3.7 times as dense as the forest generator the
mixture trains on (1.5 per 100 m^2), and there the learned pilots park in front of trees.
This flies the forest generator's fresh layouts at four densities, 100 episodes each (seed
1001), with the guided pilot and version 3's pilot (their seed-1 runs) and `frontier`. The
grid is committed before any of its evaluations; nothing here selects or trains anything.

    python -m bench.generalist.density run --bin BINARY --guided-work DIR --v3-work DIR
"""

from __future__ import annotations

import argparse
import os

from bench.common import load_json, repo_path, reppo, write_json, write_text
from bench.generalist import generalist as v1
from bench.generalist import guided, v3

OUT = repo_path("docs", "results", "generalist-guided", "density")
DESIGN = {
    "densities": [1.5, 3.0, 4.5, 6.0],  # trunks per 100 m^2; 1.5 is the generator's default
    "episodes": 100,
    "seed": 1001,
    "pilots": ["guided-s1", "v3-none-fixed-s1", "frontier"],
}


def world_text(density, with_guide):
    """A one-world mixture of the forest generator at `density`, the mixture's state scale
    (and the guide for the guided pilot)."""
    name = f"forest-d{int(round(density * 10))}"  # a mixture name holds no dot
    text = v1.one_world_mixture(name, "forest", {"world": {"density": density}})
    return guided.with_guide(text) if with_guide else text


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.generalist.density", description=__doc__.split("\n\n")[0])
    p.add_argument("cmd", choices=["run", "design"])
    p.add_argument("--bin")
    p.add_argument("--guided-work", help="bench.generalist.guided's --work")
    p.add_argument("--v3-work", help="bench.generalist.v3's --work")
    a = p.parse_args(argv)
    if a.cmd == "design":
        print(DESIGN)
        return 0
    for density in DESIGN["densities"]:
        for who in DESIGN["pilots"]:
            path = os.path.join(OUT, f"{who}__forest-{density}.json")
            if os.path.exists(path):
                continue
            world = os.path.join(a.guided_work, f"density-{density}-{'guide' if who.startswith('guided') else 'plain'}.toml")
            write_text(world, world_text(density, who.startswith("guided")))
            tmp = path + ".tmp.json"
            os.makedirs(OUT, exist_ok=True)
            if who == "frontier":
                src = ["--policy", "frontier"]
            elif who.startswith("guided"):
                src = ["--run", os.path.join(a.guided_work, guided.run_name(1))]
            else:
                src = ["--run", os.path.join(a.v3_work, v3.run_name("none", "fixed", 1))]
            reppo(a.bin, "eval", *src, "--worlds", world, "--seed", str(DESIGN["seed"]), "--episodes",
                  str(DESIGN["episodes"]), "--out", tmp)
            write_json(path, {"pilot": who, "density": density, **v1.eval_record(load_json(tmp))})
            os.remove(tmp)
            print(f"{who} at {density}: {load_json(path)['success_rate']:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
