"""Writes two of the committed example scenes (stdlib only, deterministic):

* forest.toml: a 60 m x 60 m arena with 200 trees (discs of 0.3-0.8 m) at least 3.4 m
  apart (centre to centre), jittered by 0.5 m per episode;
* grove.toml: 200 trees at least 6 m apart in a 120 m x 120 m arena (the City's size and
  about its obstacle count), the env benchmark's 200-obstacle scene;
* footprints.geojson: a made-up city block as building footprints in WGS84 (an L-shaped
  building, a courtyard building with a hole, a MultiPolygon of two wings, turned and
  plain rectangles), around 47.3769 N 8.5417 E. It is invented here, not downloaded;
  `reppo scene import --geojson footprints.geojson --out footprints.toml` turns it into
  a scene.

Run from anywhere: python3 examples/scenes/make_examples.py
"""

import json
import math
import random
from pathlib import Path

HERE = Path(__file__).resolve().parent


def forest(file="forest.toml", name="forest", half=30.0, min_gap=3.4, jitter=0.5, seed=20261215):
    rng = random.Random(seed)
    trees = []
    while len(trees) < 200:
        x, y = rng.uniform(-half + 1.5, half - 1.5), rng.uniform(-half + 1.5, half - 1.5)
        if all((x - a) ** 2 + (y - b) ** 2 >= min_gap**2 for a, b, _ in trees):
            trees.append((round(x, 2), round(y, 2), round(rng.uniform(0.3, 0.8), 2)))
    lines = [
        f"# {name}: 200 trees in a {2 * half:.0f} m x {2 * half:.0f} m arena, each moved by up to {jitter} m",
        "# per episode. Written by make_examples.py (seeded); see docs/SCENES.md.",
        f'name = "{name}"',
        "",
        "[arena]",
        f"size = [{2 * half}, {2 * half}]",
        "",
        "[randomize]",
        f"jitter = {jitter}",
        "",
    ]
    for x, y, r in trees:
        lines += ["[[obstacles]]", 'kind = "circle"', f"center = [{x}, {y}]", f"radius = {r}", ""]
    (HERE / file).write_text("\n".join(lines))


# Local metres -> WGS84 around this origin: the inverse of the importer's tangent-plane
# projection (meridian radius M, prime-vertical radius N of the WGS84 ellipsoid), so the
# sample's buildings have their designed sizes to a few millimetres.
LAT0, LON0 = 47.3769, 8.5417
A, F = 6_378_137.0, 1 / 298.257223563
E2 = F * (2 - F)
_W = math.sqrt(1 - E2 * math.sin(math.radians(LAT0)) ** 2)
N = A / _W
M = A * (1 - E2) / _W**3


def to_lonlat(x, y):
    lat = LAT0 + math.degrees(y / M)
    lon = LON0 + math.degrees(x / (N * math.cos(math.radians(LAT0))))
    return [round(lon, 8), round(lat, 8)]


def ring(points):
    pts = [to_lonlat(x, y) for x, y in points]
    return pts + [pts[0]]


def rect(cx, cy, w, h, yaw_deg=0.0):
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    out = []
    for dx, dy in [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]:
        out.append((cx + c * dx - s * dy, cy + s * dx + c * dy))
    return out


def footprints():
    feats = []

    def add(name, geom):
        feats.append({"type": "Feature", "properties": {"name": name}, "geometry": geom})

    # An L-shaped building (west), 24 m x 20 m overall.
    add("L house", {"type": "Polygon", "coordinates": [ring(
        [(-38, -10), (-14, -10), (-14, -2), (-28, -2), (-28, 10), (-38, 10)])]})
    # A courtyard building (centre): 20 m x 16 m with an 8 m x 6 m courtyard.
    add("courtyard", {"type": "Polygon", "coordinates": [
        ring([(-6, 2), (14, 2), (14, 18), (-6, 18)]),
        ring([(0, 7), (8, 7), (8, 13), (0, 13)]),
    ]})
    # Two wings of one building (east) as a MultiPolygon.
    add("twin wings", {"type": "MultiPolygon", "coordinates": [
        [ring(rect(28, 12, 10, 14))],
        [ring(rect(28, -8, 10, 12))],
    ]})
    # A turned block (south) and a small kiosk.
    add("turned block", {"type": "Polygon", "coordinates": [ring(rect(2, -16, 14, 7, 20.0))]})
    add("kiosk", {"type": "Polygon", "coordinates": [ring(rect(-20, 16, 4, 4))]})
    doc = {"type": "FeatureCollection", "features": feats}
    (HERE / "footprints.geojson").write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    forest()
    # The same count at the City's size (120 m): the broadphase benchmark's scene.
    forest("grove.toml", "grove", half=60.0, min_gap=6.0, seed=7)
    footprints()
