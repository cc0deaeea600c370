"""The classical frontier explorer (issue 42, item 1) flown wherever `reactive` flies:
the study's rungs, the paper's Scenario A, the four scene generators, the committed
example scenes and the example mixture, beside `reactive` (the floor) and `astar-oracle`
(the ceiling: it knows where the target is, so its SPL is 1 by construction and its
success says whether an episode can be solved at all). The design below is fixed, and
committed, before any of its held-out runs.

    python -m bench.frontier.frontier design
    python -m bench.frontier.frontier run --bin BINARY [--jobs 2] [--commit SHA]
    python -m bench.frontier.frontier report [--out docs/results/frontier]

``run`` flies every (world, pilot) evaluation not yet written; each is one JSON file under
``--out`` (written atomically, per-episode outcomes kept). Stop it at any time; rerunning
continues. ``report`` writes FRONTIER.md and frontier.json from the per-run files alone.
"""

from __future__ import annotations

import json
import os

from bench.common import add_commit, commit_note, design_run_report, load_json, rates, repo_path, reppo, run_parallel, write_json, write_text
from bench.generalist.generalist import DESIGN as GENERALIST

DESIGN = {
    "version": 1,
    "pilots": ["frontier", "reactive", "astar-oracle"],
    # Held-out episodes: seed 1. The explorer's rules were written and checked on seed 7
    # (30 episodes per world) and on the hand-made maze of crates/pilots/tests/frontier.rs;
    # seed 1 was not flown by it before this design was committed.
    "eval": {"episodes": 100, "seed": 1, "actions": "deterministic (hand-written pilots)"},
    # The strong study's rungs (crates/lab/src/study.rs, `ladder`), as one-world mixtures:
    # the generalist's design holds them once.
    "rungs": GENERALIST["rungs"],
    # The paper's scenario the rungs lack, and the generators (a fresh layout per episode).
    "scenarios": ["a", "maze", "forest", "clutter", "blocks"],
    # Fixed files none of the pilots was written against.
    "scenes": {
        "maze": "examples/scenes/maze.toml",
        "forest": "examples/scenes/forest.toml",
        "footprints": "examples/scenes/footprints.toml",
        "grove": "examples/scenes/grove.toml",
    },
    "mixtures": {"mix": "examples/worlds/mix.toml"},
    "metrics": [
        "success, collision and timeout rates",
        "SPL against the exact planner (reppo_sim::planner)",
        "a 95% percentile-bootstrap interval of success over episodes (reppo.stats.bootstrap, one seed)",
    ],
    # The goal for the explorer, stated before the runs.
    "goals": {"frontier_success_every_planar_world": 0.95, "frontier_beats_reactive_everywhere": True},
    "bootstrap_seed": 42,
    # Added on 2026-12-25, after the runs: version 1 (f67fa88) met the goal in 16 of 17
    # worlds; its scene-forest timeouts were looked at on seed 1's episodes (the UAV hovered
    # where its sensor went blind beside a trunk, or where the margins of what it had just
    # seen closed every cell around it), and version 2 (8c47a98) fixes both. Seed 1 is then
    # no longer held out for version 2: bench/frontier/check.py flies both versions on
    # seed 2, which neither had flown (seed-2/CHECK.md).
    "version_2": "the frontier pilot re-flown on seed 1 by 8c47a98; reactive and astar-oracle unchanged (f67fa88)",
}


def worlds():
    """Every world of the design as (name, kind, value): kind is rung, scenario, scene or
    mixture."""
    out = [(f"rung-{r}", "rung", v) for r, v in DESIGN["rungs"].items()]
    out += [(f"scenario-{s}", "scenario", s) for s in DESIGN["scenarios"]]
    out += [(f"scene-{s}", "scene", p) for s, p in DESIGN["scenes"].items()]
    out += [(f"mixture-{m}", "mixture", p) for m, p in DESIGN["mixtures"].items()]
    return out


def _inline(d):
    return "{ " + ", ".join(f"{k} = {json.dumps(v) if isinstance(v, str) else repr(v)}" for k, v in d.items()) + " }"


def rung_mixture(name, scenario, sections):
    """A mixture file of one world: a rung (a scenario with its sections changed)."""
    lines = [f'name = "{name}"', "", "[[worlds]]", f'name = "{name}"', f'scenario = "{scenario}"']
    lines += [f"{k} = {_inline(v)}" for k, v in sections.items()]
    return "\n".join(lines) + "\n"


def world_args(name, kind, value, work):
    """The `reppo eval` flags that select a world."""
    if kind == "rung":
        path = os.path.join(work, f"{name}.toml")
        write_text(path, rung_mixture(name, *value))
        return ["--worlds", path]
    if kind == "scenario":
        return ["--scenario", value]
    if kind == "scene":
        return ["--scene", repo_path(value)]
    return ["--worlds", repo_path(value)]


def result_path(out, world, pilot):
    return os.path.join(out, f"{world}__{pilot}.json")


def summary(e):
    """What a result file keeps of an eval.json: the rates, SPL and each episode."""
    keep = rates(e, "spl", "unreachable")
    keep["results"] = [
        {k: r.get(k) for k in ("seed", "outcome", "length", "path_length", "shortest")} for r in e["results"]
    ]
    return keep


def fly(binary, world, kind, value, pilot, out, work):
    path = result_path(out, world, pilot)
    if os.path.exists(path):
        return f"{world} {pilot}: done"
    tmp = os.path.join(work, f"{world}__{pilot}.eval.json")
    ev = DESIGN["eval"]
    reppo(binary, "eval", "--policy", pilot, *world_args(world, kind, value, work), "--episodes", str(ev["episodes"]),
          "--seed", str(ev["seed"]), "--out", tmp)
    e = load_json(tmp)
    write_json(path, {"world": world, "pilot": pilot, **summary(e)}, newline=True)
    return f"{world} {pilot}: success {e['success_rate']:.2f} SPL {e['spl']:.3f}"


def run(args):
    os.makedirs(args.work, exist_ok=True)
    if args.commit:
        add_commit(args.out, args.commit)
    todo = [(w, k, v, p) for (w, k, v) in worlds() for p in DESIGN["pilots"]]
    run_parallel([lambda t=t: fly(args.bin, *t, args.out, args.work) for t in todo], args.jobs)


def _interval(res):
    from reppo.stats import bootstrap

    wins = [1.0 if r["outcome"] == "success" else 0.0 for r in res["results"]]
    return bootstrap([wins], DESIGN["bootstrap_seed"])


def _cell(res):
    if res is None:
        return "(not run)"
    _, lo, hi = _interval(res)
    return f"{res['success_rate']:.2f} [{lo:.2f}, {hi:.2f}]"


def report(out):
    """Writes the report into ``out``, the folder of its per-run files."""
    table, rows = {}, []
    for world, _, _ in worlds():
        row = {}
        for p in DESIGN["pilots"]:
            path = result_path(out, world, p)
            row[p] = load_json(path) if os.path.exists(path) else None
        table[world] = row
    goal = DESIGN["goals"]["frontier_success_every_planar_world"]
    met = [w for w, r in table.items() if r["frontier"] and r["frontier"]["success_rate"] >= goal]
    beats = [w for w, r in table.items() if r["frontier"] and r["reactive"]
             and r["frontier"]["success_rate"] > r["reactive"]["success_rate"]]
    lines = [
        "# The frontier explorer beside the floor and the ceiling",
        "",
        "Made by `python -m bench.frontier.frontier report` from the per-run files in this folder",
        "(`python -m bench.frontier.frontier run --bin target/release/reppo` flies them; the design,",
        "committed before the held-out runs, is `python -m bench.frontier.frontier design`).",
        f"{DESIGN['eval']['episodes']} held-out episodes per world (seed {DESIGN['eval']['seed']}); success with a 95%",
        "bootstrap interval over episodes; SPL against the exact planner. `astar-oracle` knows where",
        "the target is: its success says the episodes can be solved, and no searcher can reach its SPL.",
        "",
        "| world | frontier | SPL | reactive | SPL | astar-oracle | SPL | frontier's failures |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for world, r in table.items():
        f = r["frontier"]
        fails = "" if f is None else f"{f['collision_rate']:.2f} collisions, {f['timeout_rate']:.2f} timeouts"
        cells = []
        for p in DESIGN["pilots"]:
            cells += [_cell(r[p]), "" if r[p] is None else f"{r[p]['spl']:.2f}"]
        lines.append(f"| {world} | " + " | ".join(cells) + f" | {fails} |")
        rows.append({"world": world, **{p: (None if r[p] is None else {k: v for k, v in r[p].items() if k != "results"})
                                        for p in DESIGN["pilots"]}})
    done = sum(1 for r in table.values() if r["frontier"])
    lines += [
        "",
        "## Goals (from the design)",
        "",
        f"- Frontier success >= {goal} in every planar world: met in {len(met)} of {done} worlds flown"
        + ("" if len(met) == done else f" (not in {', '.join(w for w in table if w not in met and table[w]['frontier'])})") + ".",
        f"- Frontier above `reactive`: in {len(beats)} of {done} worlds.",
    ]
    note = commit_note(out)
    if note:
        lines += ["", "Flown by the binaries of these commits: " + "; ".join(note.splitlines()) + "."]
    lines += ["", "The frontier pilot is version 2, fixed after version 1's scene-forest failures were looked at",
              "on these episodes (the design's `version_2`); both versions on seed 2, which neither had",
              "flown: [seed-2/CHECK.md](seed-2/CHECK.md)."]
    write_text(os.path.join(out, "FRONTIER.md"), "\n".join(lines) + "\n")
    write_json(os.path.join(out, "frontier.json"), {"design": DESIGN, "rows": rows}, newline=True)
    print("\n".join(lines))


def main():
    design_run_report(__doc__, DESIGN, run, report, "reppo-frontier", repo_path("docs", "results", "frontier"))


if __name__ == "__main__":
    main()
