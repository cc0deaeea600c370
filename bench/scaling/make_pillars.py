"""Writes the scenes of the world-size scaling benchmark (BENCHMARKS.md, "Cost against
the size of the world"): N round pillars of radius 0.5 m at about one per 36 m^2, in a
square arena of side 6 sqrt(N) m (at least 20 m), seeded by N.

    python -m bench.scaling.make_pillars OUT_DIR [N ...]

then, per scene: ``reppo env bench --scene OUT_DIR/pN.toml --envs 64 --threads 2``.
"""

from __future__ import annotations

import math
import os
import random
import sys


def write_scene(path: str, n: int) -> None:
    side = max(6.0 * math.sqrt(n), 20.0)
    rnd = random.Random(n)
    lines = [f'name = "pillars-{n}"', "", "[arena]", f"size = [{side:.1f}, {side:.1f}]", ""]
    for _ in range(n):
        x = rnd.uniform(-side / 2 + 1, side / 2 - 1)
        y = rnd.uniform(-side / 2 + 1, side / 2 - 1)
        lines += ["[[obstacles]]", 'kind = "circle"', f"center = [{x:.2f}, {y:.2f}]", "radius = 0.5", ""]
    with open(path, "w") as f:
        f.write("\n".join(lines))


def main() -> None:
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    counts = [int(a) for a in sys.argv[2:]] or [10, 100, 1000, 10000, 40000]
    os.makedirs(out, exist_ok=True)
    for n in counts:
        write_scene(os.path.join(out, f"p{n}.toml"), n)
        print(os.path.join(out, f"p{n}.toml"))


if __name__ == "__main__":
    main()
