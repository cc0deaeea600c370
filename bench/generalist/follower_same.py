"""The guide's follower alone on the evaluations' own episodes: a reference for the
residual arms (issue 42), added after the residual arm's first two seeds were flown.

bench/generalist/follower.py flew the follower (a zero action in a `guide.follow` world)
on Python reset seeds, not on the episodes the arms are scored on. Here each residual run
folder of seed s is copied with the actor's last layer set to zero, so its mean action is
exactly zero and the env flies the follower's action unchanged; that folder then flies
every place of the guided design on eval seed 1000 + s with the mean action, the same
episodes as the arms' seed s. Nothing is trained; the numbers are what the learned
residual adds to (or takes from) the rule it corrects. (Checked before this was committed
on 30 episodes of the example forest, seed 1: the follower 0.97, the residual arm 0.47.)

    python -m bench.generalist.follower_same run --bin BINARY --work DIR [--commit SHA]
    python -m bench.generalist.follower_same pictures --bin BINARY --work DIR

``pictures`` flies, with `reppo render`, the first episode of the example forest that the
residual arm's seed 1 fails and the follower flies, once by each (fly_residual_forest.png,
fly_follower_forest.png in docs/results/generalist-guided/).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import struct

from bench.common import add_commit, load_json, repo_path, reppo, write_json
from bench.generalist import generalist as v1
from bench.generalist import guided, v3

OUT = guided.OUT
ZEROED = ("actor.4.weight", "actor.4.bias")  # the mean head: CleanRL's last actor layer


def zero_mean_head(src: str, dst: str) -> None:
    """Copies the safetensors checkpoint `src` to `dst` with the mean head's tensors
    zeroed (the header and every other byte unchanged)."""
    with open(src, "rb") as f:
        data = bytearray(f.read())
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n])
    base = 8 + n
    for name in ZEROED:
        t = header[name]
        if t["dtype"] != "F32":
            raise SystemExit(f"{src}: {name} is {t['dtype']}, not F32")
        lo, hi = t["data_offsets"]
        data[base + lo:base + hi] = bytes(hi - lo)
    tmp = dst + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, dst)


def follower_folder(work: str, seed: int) -> str:
    """A run folder flying the follower: the residual arm's seed-`seed` config and
    checkpoint, the mean head zeroed."""
    src = os.path.join(work, guided.run_name(seed, arm="residual"))
    dst = os.path.join(work, f"follower-s{seed}")
    os.makedirs(os.path.join(dst, "checkpoints"), exist_ok=True)
    shutil.copyfile(os.path.join(src, "config.toml"), os.path.join(dst, "config.toml"))
    zero_mean_head(os.path.join(src, "checkpoints", "latest.safetensors"),
                   os.path.join(dst, "checkpoints", "latest.safetensors"))
    return dst


def run(a) -> None:
    work = os.path.abspath(a.work)
    if a.commit:
        add_commit(OUT, a.commit)
    for seed in (1, 2, 3):
        folder = follower_folder(work, seed)
        v3.fly_places(a.bin, folder, seed, guided.places(work, None, "residual"), "mean",
                      os.path.join(OUT, "runs", f"follower-s{seed}"),
                      {"run": f"follower-s{seed}", "arm": "follower", "seed": seed, "left_out": None,
                       "commit": a.commit})
        print(f"follower-s{seed}: done", flush=True)


def pictures(a) -> None:
    work = os.path.abspath(a.work)
    runs = os.path.join(OUT, "runs")
    res = load_json(os.path.join(runs, guided.run_name(1, arm="residual"), "scene-forest-mean.json"))["results"]
    fol = load_json(os.path.join(runs, "follower-s1", "scene-forest-mean.json"))["results"]
    k = next(i for i, (r, f) in enumerate(zip(res, fol)) if r[0] != "success" and f[0] == "success")
    scene = repo_path(v1.DESIGN["held_out_scenes"]["forest"])
    for who, folder in [("residual", os.path.join(work, guided.run_name(1, arm="residual"))),
                        ("follower", follower_folder(work, 1))]:
        tmp = os.path.join(work, f"render-{who}")
        reppo(a.bin, "render", "--run", folder, "--scene", scene, "--seed", "1001", "--episodes", str(k + 1), "--out", tmp)
        shutil.copyfile(os.path.join(tmp, f"episode_{k}.png"), os.path.join(OUT, f"fly_{who}_forest.png"))
    write_json(os.path.join(OUT, "pictures.json"), {"scene": "forest", "seed": 1, "episode": k,
                                                    "residual": res[k][0], "follower": fol[k][0]}, newline=True)
    print(f"scene forest, seed 1, episode {k}: residual {res[k][0]}, follower {fol[k][0]}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.generalist.follower_same", description=__doc__.split("\n\n")[0])
    p.add_argument("cmd", choices=["run", "pictures"])
    p.add_argument("--bin", required=True)
    p.add_argument("--work", required=True, help="the residual arm's work folder (its run folders)")
    p.add_argument("--commit")
    a = p.parse_args(argv)
    (run if a.cmd == "run" else pictures)(a)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
