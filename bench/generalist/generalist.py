"""The generalist (issue 25, item 4): one pilot trained on a mixture of worlds
(bench/generalist/generalist.toml), flown zero-shot in the committed example scenes it
never saw, on the study's ladder rungs beside the specialists trained there, and under
noise; and the generalisation gap against the number of distinct training layouts
(Procgen's measure). The design below is fixed, and committed, before any of its runs.

    python -m bench.generalist.generalist design
    python -m bench.generalist.generalist run --bin BINARY --work DIR [--jobs 2] [--commit SHA]
    python -m bench.generalist.generalist report [--out docs/results/generalist]

``run`` trains every run not yet finished (resuming interrupted ones with ``reppo train
--resume``), then flies every evaluation not yet written; each result is one JSON file
under ``--out`` (written atomically). Run folders live under ``--work``, outside the
repository. Stop it at any time; rerunning continues. ``report`` writes GENERALIST.md and
generalist.json from the per-run files alone (and the committed strong study's
specialists), so anyone can recompute it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from bench.common import load_json, rates, read_text, repo_path, reppo, run_parallel, train_run, write_json, write_text

MIXTURE = "bench/generalist/generalist.toml"
STUDY = "docs/results/strong-study"

DESIGN = {
    "version": 1,
    # Selection rule (fixed before the runs): the method with the highest mean IQM
    # success over the six rungs of the committed strong study at design time (b,
    # b-sensor-5, b-arena-80, b-far, b-dense, city; docs/results/strong-study at f3b1e6a):
    # DRPAR-PPO 0.81, PPO 0.79, RE-PPO 0.75, OMI-PPO 0.73. Its settings are the study's
    # for it: recipe strong-ppo with DRPAR's start-relative state (checked against the
    # study's pinned study.toml before training).
    "method": "drpar-ppo",
    "recipe": "strong-ppo",
    "mixture": MIXTURE,
    "position_scale_m": 20.0,
    "budget": 6_000_000,
    "seeds": [1, 2, 3],
    # Distinct layouts per training world (Procgen's num_levels; `layouts` in the sim
    # config): 9 worlds x N layouts. None = a fresh layout every episode: the generalist.
    "layouts": [10, 100, 1000, None],
    "eval": {
        "episodes": 100,
        "seed": "1000 + the training seed (the strong study's held-out episodes)",
        "actions": "mean",
    },
    "held_out_scenes": {
        "maze": "examples/scenes/maze.toml",
        "forest": "examples/scenes/forest.toml",
        "footprints": "examples/scenes/footprints.toml",
        "grove": "examples/scenes/grove.toml",
    },
    # The strong study's rungs (crates/lab/src/study.rs, `ladder`), as sections over
    # Scenario B or the City.
    "rungs": {
        "b": ("b", {}),
        "b-sensor-8": ("b", {"sensor": {"length": 8.0}}),
        "b-sensor-5": ("b", {"sensor": {"length": 5.0}}),
        "b-arena-80": ("b", {"arena": {"size": 80.0}, "pillars": {"min_count": 16, "max_count": 32}}),
        "b-far": ("b", {"spawn": {"min_distance": 25.0}}),
        "b-dense": ("b", {"pillars": {"min_count": 16, "max_count": 24}}),
        "city": ("city", {}),
    },
    # The robustness goal: 0.1 m distance noise, 10% ray dropout, 0.3 m/s wind.
    "noise": "distance_sd=0.1,dropout=0.1,wind=0.3",
    "baselines": ["reactive", "astar-oracle"],
    "goals": {
        "held_out_success": 0.85,
        "within_best_specialist": 0.05,
        "spl_vs_reactive": 2.0,
        "noise_within": 0.05,
    },
    "bootstrap": {"resamples": 2000, "seed": 25, "levels": "seeds, then episodes within a seed"},
    # Version 2, added after version 1's results (its generalist was below every
    # specialist): the same generalist, each seed trained for the specialists' budget per
    # world, 9 x 1.5M env steps, evaluated exactly as version 1's. Nothing else changes.
    "v2": {"budget": 13_500_000, "layouts": None},
}


def run_name(layouts, seed, budget=None):
    """`generalist-l<N|all>-s<seed>`; version 2's runs `generalist-v2-lall-s<seed>`."""
    v2 = "v2-" if budget == DESIGN["v2"]["budget"] else ""
    return f"generalist-{v2}l{layouts if layouts else 'all'}-s{seed}"


def runs():
    """Every training run as (layouts, seed, budget): version 1's (the generalist's three
    seeds first), then version 2's."""
    order = [None] + [n for n in DESIGN["layouts"] if n is not None]
    v1 = [(n, s, DESIGN["budget"]) for n in order for s in DESIGN["seeds"]]
    v2 = [(DESIGN["v2"]["layouts"], s, DESIGN["v2"]["budget"]) for s in DESIGN["seeds"]]
    return v1 + v2


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    return repr(v)


def _inline(d):
    return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in d.items()) + " }"


def mixture_text(layouts=None):
    """The training mixture, with `layouts` distinct layouts per world when given."""
    text = read_text(repo_path(MIXTURE))
    if layouts is not None:
        # A top-level key applies to every world (docs/WORLDS.md); it goes before the
        # first table.
        text = f"layouts = {layouts}\n" + text
    return text


def one_world_mixture(name, scenario, sections):
    """A mixture of one world (a rung) under the generalist's state scale."""
    lines = [f'name = "{name}"', "[state]", f"position_scale = {DESIGN['position_scale_m']}", "",
             "[[worlds]]", f'name = "{name}"', f'scenario = "{scenario}"']
    lines += [f"{k} = {_inline(v)}" for k, v in sections.items()]
    return "\n".join(lines) + "\n"


def config_text(binary, work, layouts, seed, budget, steps=None):
    """The run's config: the strong-ppo recipe over the mixture, DRPAR's method and state."""
    mix = os.path.join(work, f"mix-l{layouts if layouts else 'all'}.toml")
    write_text(mix, mixture_text(layouts))
    text = reppo(
        binary, "train", "--recipe", DESIGN["recipe"], "--worlds", mix, "--seed", str(seed),
        "--eval-seed", str(1000 + seed), "--eval-episodes", str(DESIGN["eval"]["episodes"]),
        "--steps", str(steps or budget), "--print-config",
    )
    return as_method(text, DESIGN["method"], "relative")


def as_method(text, method, obs_mode):
    """A printed config with its method and its network's observation mode replaced: a
    method trained under another method's recipe, as the study resolves it (`StudyRecipe`:
    the recipe's network, the method's own state)."""
    out, in_net = [], False
    for ln in text.splitlines():
        if ln.startswith("method = "):
            ln = f'method = "{method}"'
        if ln.startswith("["):
            in_net = ln == "[net]"
        if in_net and ln.startswith("obs_mode = "):
            ln = f'obs_mode = "{obs_mode}"'
        out.append(ln)
    return "\n".join(out) + "\n"


def check_settings_match_the_study(text):
    """The generalist's learner settings are the strong study's DRPAR-PPO ones."""
    import tomllib

    cfg = tomllib.loads(text)
    study = tomllib.loads(read_text(repo_path(STUDY, "study.toml")))
    pinned = next(m for m in study["recipe"]["methods"] if m["method"] == DESIGN["method"])
    for key in ("ppo", "net"):
        if cfg[key] != pinned[key]:
            raise SystemExit(f"the generalist's [{key}] differs from the study's {DESIGN['method']}:\n{cfg[key]}\n{pinned[key]}")


def evaluations(layouts):
    """(name, eval args) of one run's evaluations, not counting --run/--seed/--out."""
    ev = []
    for scene, path in DESIGN["held_out_scenes"].items():
        ev.append((f"scene-{scene}", ["--scene", repo_path(path)]))
        if layouts is None:
            ev.append((f"scene-{scene}-noise", ["--scene", repo_path(path), "--noise", DESIGN["noise"]]))
    for rung in DESIGN["rungs"]:
        ev.append((f"rung-{rung}", ["--worlds", f"@rung-{rung}"]))
        if layouts is None:
            ev.append((f"rung-{rung}-noise", ["--worlds", f"@rung-{rung}", "--noise", DESIGN["noise"]]))
    # The training mixture on fresh layouts; with a layout limit also on its own layouts.
    ev.append(("mixture-fresh", ["--worlds", "@mix-fresh"]))
    if layouts is not None:
        ev.append(("mixture-train-layouts", ["--worlds", f"@mix-l{layouts}"]))
    return ev


def _files(work):
    """Writes the mixture files the evaluations name; returns name -> path."""
    files = {}
    for rung, (scenario, sections) in DESIGN["rungs"].items():
        p = os.path.join(work, f"rung-{rung}.toml")
        write_text(p, one_world_mixture(rung, scenario, sections))
        files[f"@rung-{rung}"] = p
    for n in [None] + [x for x in DESIGN["layouts"] if x is not None]:
        p = os.path.join(work, f"eval-mix-l{n if n else 'fresh'}.toml")
        write_text(p, mixture_text(n))
        files[f"@mix-l{n}" if n else "@mix-fresh"] = p
    return files


def eval_record(e):
    """The scores kept of an evaluation, with every episode's outcome, world, path length
    and shortest path (what the report's bootstrap resamples) and the per-world scores."""
    out = rates(e, "spl")
    out["results"] = [[r["outcome"], r.get("world"), r["path_length"], r.get("shortest")] for r in e["results"]]
    if e.get("worlds"):
        out["worlds"] = e["worlds"]
    return out


def train_and_evaluate(binary, work, out, layouts, seed, budget, commit, steps=None, episodes=None):
    name = run_name(layouts, seed, budget)
    version = 2 if budget == DESIGN["v2"]["budget"] else DESIGN["version"]
    d = os.path.join(work, name)
    t0 = time.time()

    def config():
        cfg_path = os.path.join(work, f"{name}.toml")
        text = config_text(binary, work, layouts, seed, budget, steps)
        check_settings_match_the_study(text)
        write_text(cfg_path, text)
        return ["--config", cfg_path]

    train_run(binary, d, config)
    train_seconds = time.time() - t0
    files = _files(work)
    episodes = episodes or DESIGN["eval"]["episodes"]
    for ev, args in evaluations(layouts):
        path = os.path.join(out, "runs", name, f"{ev}.json")
        if os.path.exists(path):
            continue
        args = [files.get(a, a) for a in args]
        tmp = os.path.join(d, "eval", f"{ev}.json")
        os.makedirs(os.path.dirname(tmp), exist_ok=True)
        if os.path.exists(tmp):
            os.remove(tmp)
        reppo(binary, "eval", "--run", d, "--seed", str(1000 + seed), "--episodes", str(episodes), *args, "--out", tmp)
        write_json(path, {"run": name, "layouts": layouts, "seed": seed, "eval": ev,
                          "design_version": version, "commit": commit,
                          **eval_record(load_json(tmp))})
    meta = os.path.join(out, "runs", name, "run.json")
    if not os.path.exists(meta):
        write_json(meta, {"run": name, "layouts": layouts, "seed": seed, "commit": commit,
                          "design_version": version, "budget": budget, "train_seconds_last_invocation": train_seconds,
                          "config": read_text(os.path.join(d, "config.toml")),
                          "final_eval": eval_record(load_json(os.path.join(d, "eval.json")))})
    return f"{name}: done in {time.time() - t0:.0f} s"


def baselines(binary, work, out, commit, episodes=None):
    """The floor and the ceiling on the held-out scenes and the rungs, same episodes."""
    files = _files(work)
    episodes = episodes or DESIGN["eval"]["episodes"]
    done = []
    for pilot in DESIGN["baselines"]:
        for seed in DESIGN["seeds"]:
            targets = [(f"scene-{s}", ["--scene", repo_path(p)]) for s, p in DESIGN["held_out_scenes"].items()]
            targets += [(f"scene-{s}-noise", ["--scene", repo_path(p), "--noise", DESIGN["noise"]])
                        for s, p in DESIGN["held_out_scenes"].items()]
            targets += [(f"rung-{r}", ["--worlds", files[f"@rung-{r}"]]) for r in DESIGN["rungs"]]
            for ev, args in targets:
                path = os.path.join(out, "baselines", f"{pilot}-s{seed}", f"{ev}.json")
                if os.path.exists(path):
                    continue
                tmp = os.path.join(work, "baselines", f"{pilot}-s{seed}-{ev}.json")
                os.makedirs(os.path.dirname(tmp), exist_ok=True)
                if os.path.exists(tmp):
                    os.remove(tmp)
                reppo(binary, "eval", "--policy", pilot, "--seed", str(1000 + seed), "--episodes", str(episodes), *args, "--out", tmp)
                write_json(path, {"pilot": pilot, "seed": seed, "eval": ev, "commit": commit,
                                  "design_version": DESIGN["version"], **eval_record(load_json(tmp))})
                done.append(ev)
    return f"baselines: {len(done)} evaluations"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.generalist.generalist", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="train and evaluate everything not yet done")
    r.add_argument("--bin", required=True, help="a copy of the reppo binary")
    r.add_argument("--work", required=True, help="folder for run folders (outside the repository)")
    r.add_argument("--out", default=repo_path("docs", "results", "generalist"))
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--commit", help="the commit the binary was built from")
    r.add_argument("--only", help="comma-separated run names, or `baselines`")
    r.add_argument("--steps", type=int, help=argparse.SUPPRESS)
    r.add_argument("--episodes", type=int, help=argparse.SUPPRESS)
    rep = sub.add_parser("report", help="write GENERALIST.md and generalist.json")
    rep.add_argument("--out", default=repo_path("docs", "results", "generalist"))
    sub.add_parser("design", help="print the design and the runs")
    a = p.parse_args(argv)
    if a.cmd == "design":
        print(json.dumps(DESIGN, indent=2))
        print("\n".join(run_name(*r) for r in runs()))
        return 0
    if a.cmd == "report":
        from .report import write_report

        write_report(a.out, DESIGN)
        return 0
    os.makedirs(a.work, exist_ok=True)
    a.work = os.path.abspath(a.work)
    todo = runs()
    want = set(a.only.split(",")) if a.only else None
    if want:
        todo = [t for t in todo if run_name(*t) in want]
    print(f"{len(todo)} runs, {a.jobs} at a time", flush=True)
    calls = [lambda t=t: train_and_evaluate(a.bin, a.work, a.out, *t, a.commit, a.steps, a.episodes) for t in todo]
    if want is None or "baselines" in want:
        calls.append(lambda: baselines(a.bin, a.work, a.out, a.commit, a.episodes))
    run_parallel(calls, a.jobs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
