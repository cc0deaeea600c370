"""Builds the pretrained models in `models/` (issue 25, item 5): each model's checkpoint,
its ONNX export, its full training config and its card (card.json, card.md), the card's
figures flown with `reppo eval --model NAME` on the card's own evaluation seed.

    python -m bench.models.make_models --bin BINARY --work DIR [--only NAME,...]
        [--generalist-work DIR] [--generalist-work-v2 DIR]
        [--generalist-out DIR]

Sources (fixed before the cards were made; the selection rule never reads the card's
evaluation seed). Version 2 of the cards (issue 42, item 4) takes the specialists from the
study under the kept aid, `strong-novelty` (docs/results/novelty-study, 1.5M steps, seeds
1-3), whose per-run files are committed:
- `b` and `city`: the method with the highest IQM success on that rung in that study
  (docs/results/STRONG.md, section "The paper's question under the kept aid": DRPAR-PPO in
  `b`, PPO in the City), and of its three seeds the one with the highest held-out success
  there (ties: the lower seed), read from the committed ``eval.json`` files. The chosen run
  is retrained here from its committed ``config.toml`` (training is deterministic: the
  retrained run's held-out evaluation must equal the committed one, or the build stops).
- `a`: trained here, DRPAR-PPO under the `strong-novelty-ppo` recipe (the study has no `a`
  rung; DRPAR-PPO is the best method over its rungs in the strong study), seed 1, the
  recipe's 1.5M steps.
- `guided` (only with ``--only guided --guided-work DIR``): the run bench/generalist/guided.py's
  shipping rule names (its median seed, only if it beats version 3 on the held-out scenes).
- `generalist` (with ``--generalist-v3-work``): the run bench/generalist/v3.py's shipping rule
  names (the median seed of the final arm, only if it beats the shipped generalist on the
  held-out scenes), from the folders under that flag.
- `generalist` (otherwise): bench/generalist/generalist.py's unlimited-layout runs of its latest design
  version whose three seeds are done (version 2 where done, else 1); of the three seeds the
  one with the highest success on fresh layouts of its training worlds (the
  `mixture-fresh` evaluation; not the held-out scenes), read from ``--generalist-out``
  (default: the committed per-run files, docs/results/generalist); the run folders are
  under ``--generalist-work`` (version 1's ``--work``) and ``--generalist-work-v2``.
  Issue 42 ships a new generalist only if it beats this one on the held-out scenes.

Every card evaluation flies 100 episodes of evaluation seed 7 (disjoint from the study's
1001-1003 used to select); `crates/cli/tests/model_cards.rs` reflies them exactly and
checks that 200 fresh episodes (seed 8) of the first agree with it (their Wilson interval
meets the card's).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys

from bench.common import REPO, load_json, repo_path, reppo, train_run, write_text
from bench.generalist.generalist import as_method  # the one rule for a method over a recipe

GENERALIST_RUN = {1: "generalist-lall-s{}", 2: "generalist-v2-lall-s{}"}
CARD_SEED, CARD_EPISODES = 7, 100

SCENES = [
    ("the maze scene (held out)", ["--scene", "examples/scenes/maze.toml"]),
    ("the forest scene (held out)", ["--scene", "examples/scenes/forest.toml"]),
    ("the footprints scene (held out)", ["--scene", "examples/scenes/footprints.toml"]),
    ("the grove scene (held out)", ["--scene", "examples/scenes/grove.toml"]),
]

#: Every generalist card's rows (each version's the same, so cards compare).
GENERALIST_EVALUATIONS = [
    ("its training worlds, fresh layouts", ["--worlds", "bench/generalist/generalist.toml"]),
] + SCENES + [
    ("Scenario B", ["--scenario", "b"]),
    ("the City", ["--scenario", "city"]),
]

COMMON_LIMITS = [
    "Flies at fixed altitude with the paper's sensor (15 rays of 13 m, 140 degrees) and UAV; other sensors or bodies are out of its contract.",
    "Trained and scored in simulation only: no sensor noise unless a card row says so, no dynamics beyond eq. 5.",
    "Success is reaching the target within 1000 steps; paths are longer than the shortest (SPL well below 1).",
]


def _at_root(binary, *args):
    """``reppo`` run from the repository's root (the cards' commands name files under it)."""
    return reppo(binary, *args, cwd=REPO)


def _needed(folder, flag):
    if not folder:
        raise SystemExit(f"{flag} is needed for this model (see the module's docs)")
    return folder


def best_seed(paths):
    """(success, -seed, path) best first among eval.json files."""
    scored = []
    for p in paths:
        e = load_json(p)
        seed = int(os.path.basename(os.path.dirname(p)).rsplit("-s", 1)[1])
        scored.append((e["success_rate"], -seed, os.path.dirname(p)))
    return max(scored)


NOVELTY_STUDY = repo_path("docs", "results", "novelty-study")


def study_source(binary, work, rung, method):
    """The chosen run of ``method`` on ``rung`` in the study under `strong-novelty`:
    retrained into ``work`` from its committed config, its evaluation checked against the
    committed one. Returns (run folder, the selection's sentence)."""
    name = f"{method}-{'city' if rung == 'city' else 'b'}-ASN-s{{}}"
    committed = [os.path.join(NOVELTY_STUDY, "runs", rung, name.format(s), "eval.json") for s in (1, 2, 3)]
    success, neg_seed, source = best_seed(committed)
    run = os.path.join(work, rung, name.format(-neg_seed))
    train_run(binary, run, ["--config", os.path.join(source, "config.toml")], cwd=REPO)
    ours, theirs = load_json(os.path.join(run, "eval.json")), load_json(os.path.join(source, "eval.json"))
    if ours["results"] != theirs["results"]:
        raise SystemExit(f"{run}: the retrained run's evaluation differs from the committed {source}/eval.json "
                         "(training is no longer bit-identical to the study's binary)")
    return run, f"seed {-neg_seed} of 3 (held-out success {success:.2f} in the study, the highest)"


def generalist_source(out, work):
    """``out``: the generalist's per-run files; ``work``: version -> its run folders."""
    for version in (2, 1):
        paths = [os.path.join(out, "runs", GENERALIST_RUN[version].format(s), "mixture-fresh.json")
                 for s in (1, 2, 3)]
        if all(os.path.exists(p) for p in paths):
            break
    scored = [(load_json(p)["success_rate"], -s) for s, p in zip((1, 2, 3), paths)]
    success, neg_seed = max(scored)
    run = GENERALIST_RUN[version].format(-neg_seed)
    flag = "--generalist-work-v2" if version == 2 else "--generalist-work"
    return (os.path.join(_needed(work[version], flag), run), version,
            f"design version {version}, seed {-neg_seed} of 3 (success {success:.2f} on fresh layouts of its training worlds, the highest)")


def train_a(binary, work):
    run = os.path.join(work, "drpar-ppo-a-s1")
    if os.path.exists(os.path.join(run, "eval.json")):
        return run
    text = _at_root(binary, "train", "--recipe", "strong-novelty-ppo", "--scenario", "a", "--seed", "1",
                  "--eval-seed", "1001", "--print-config")
    text = as_method(text, "drpar-ppo", "relative")
    cfg = os.path.join(work, "drpar-ppo-a-s1.toml")
    write_text(cfg, text)
    train_run(binary, run, ["--config", cfg], cwd=REPO)
    return run


def specs(binary, work, want, a):
    """The specs of the models in `want` (None: all); sources found only for those
    (``a``: the command line's source folders)."""
    out = []
    if (want is None or "generalist" in want) and a.generalist_v3_work:
        out.append(generalist_v3_spec(a.generalist_v3_work))
    elif want is None or "generalist" in want:
        g_run, version, g_sel = generalist_source(a.generalist_out, {1: a.generalist_work, 2: a.generalist_work_v2})
        out.append(generalist_spec(g_run, version, g_sel))
    if want is not None and "guided" in want:
        out.append(guided_spec(a.guided_work))
    if want is None or "a" in want:
        out.append(a_spec(train_a(binary, work)))
    if want is None or "b" in want:
        out.append(b_spec(*study_source(binary, work, "b", "drpar-ppo")))
    if want is None or "city" in want:
        out.append(city_spec(*study_source(binary, work, "city", "ppo")))
    return out


def generalist_spec(g_run, version, g_sel):
    budget = {1: "6,000,000", 2: "13,500,000"}[version]
    return {
            "name": "generalist", "run": g_run, "method": "drpar-ppo", "recipe": "strong-ppo",
            "summary": "One pilot for many worlds: DRPAR-PPO trained on nine worlds at once (bench/generalist/generalist.toml).",
            "trained_on": "bench/generalist/generalist.toml: b, b-far, b-arena-80, b-dense, the City and the maze, forest, clutter and blocks generators, a fresh layout every episode; state scale 20 m",
            "training": f"python -m bench.generalist.generalist run (design version {version}), {budget} env steps",
            "selection": g_sel,
            "evaluations": GENERALIST_EVALUATIONS,
            "intended_use": "Flying a user's scene or a procedural world zero-shot, as a baseline to beat or a starting point; docs/results/generalist/GENERALIST.md has its full evaluation.",
            "limits": ["Zero-shot success in the held-out example scenes is far below the issue's 0.85 (see the card's rows); it is not a pilot to trust in a new world."] + COMMON_LIMITS,
        }


def generalist_v3_spec(work):
    """The generalist of bench/generalist/v3.py, when its shipping rule ships one: the run
    of the seed the rule names, from the run folders under ``work`` (v3's ``--work``)."""
    from bench.generalist import v3

    decision = v3.ship_decision()
    if decision is None:
        raise SystemExit("bench.generalist.v3: its runs or the shipped generalist's evaluations are not all done")
    seed, reason = decision
    if seed is None:
        raise SystemExit(f"bench.generalist.v3's rule does not ship a generalist: {reason}")
    arm = v3.winner()
    method, recipe, _, _ = v3.arm_settings(arm)
    run = os.path.join(_needed(work, "--generalist-v3-work"), v3.run_name(arm, v3.picked_weighting(arm), seed))
    return {
        "name": "generalist", "run": run, "method": method, "recipe": recipe,
        "summary": f"One pilot for many worlds, version 3: {method.upper()} (memory `{arm}`, round three's winner) trained on nine worlds at once (bench/generalist/generalist.toml) under `{recipe}`.",
        "trained_on": "bench/generalist/generalist.toml: b, b-far, b-arena-80, b-dense, the City and the maze, forest, clutter and blocks generators, a fresh layout every episode, equal weights; state scale 20 m",
        "training": f"python -m bench.generalist.v3 run (design version 3), {v3.DESIGN['budget']:,} env steps",
        "selection": "bench.generalist.v3's shipping rule: " + reason,
        "evaluations": GENERALIST_EVALUATIONS,
        "intended_use": "Flying a user's scene or a procedural world zero-shot, as a baseline to beat or a starting point; docs/results/generalist-v3/GENERALIST-3.md has its full evaluation.",
        "limits": ["Zero-shot success in the example maze and forest is far below `frontier`'s (see the card's rows and GENERALIST-3.md): in an unknown scene of another shape, fly `frontier`."] + COMMON_LIMITS,
    }


def a_spec(a_run):
    return {
            "name": "a", "run": a_run, "method": "drpar-ppo", "recipe": "strong-novelty-ppo",
            "summary": "Scenario A specialist: DRPAR-PPO in the paper's empty walled square.",
            "trained_on": "Scenario A (40 m walled square, nothing inside), the paper's defaults",
            "training": "reppo train --recipe strong-novelty-ppo --scenario a --seed 1 with method drpar-ppo and the start-relative state (bench/models/make_models.py), 1,500,000 env steps",
            "selection": "the only run (seed 1)",
            "evaluations": [("Scenario A", ["--scenario", "a"])] + SCENES[:1],
            "intended_use": "The paper's easy world; a smoke test for a deployment (ONNX) pipeline.",
            "limits": ["Never saw an obstacle other than the walls."] + COMMON_LIMITS,
        }


def b_spec(b_run, b_sel):
    return {
            "name": "b", "run": b_run, "method": "drpar-ppo", "recipe": "strong-novelty-ppo",
            "summary": "Scenario B specialist: DRPAR-PPO (start-relative state, memoryless) among random pillars.",
            "trained_on": "Scenario B (40 m square, 4-8 random pillars), the paper's defaults",
            "training": "reppo study --recipe strong-novelty (docs/results/novelty-study), 1,500,000 env steps",
            "selection": f"DRPAR-PPO, the highest IQM in b in the study under strong-novelty; {b_sel}",
            "evaluations": [("Scenario B", ["--scenario", "b"]),
                            ("b-far (start and target 25 m apart)", ["--worlds", "bench/models/b-far.toml"])] + SCENES,
            "intended_use": "The paper's main world, flown by the best pilot of the study under the kept aid.",
            "limits": COMMON_LIMITS,
        }


def city_spec(c_run, c_sel):
    return {
            "name": "city", "run": c_run, "method": "ppo", "recipe": "strong-novelty-ppo",
            "summary": "City specialist: PPO (memoryless, absolute state) in the paper's section-4.4 streets, buildings and trees.",
            "trained_on": "the City (120 m, box buildings along streets, trees), the paper's defaults",
            "training": "reppo study --recipe strong-novelty (docs/results/novelty-study), 1,500,000 env steps",
            "selection": f"PPO, the highest IQM in the City in the study under strong-novelty; {c_sel}",
            "evaluations": [("the City", ["--scenario", "city"])] + SCENES,
            "intended_use": "Urban-like worlds of streets and blocks.",
            "limits": COMMON_LIMITS,
        }


def wilson95(k, n):
    if n == 0:
        return [0.0, 1.0]
    z = 1.959963984540054
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    # Exact at the ends (c - h rounds to 1e-18, not 0, for k = 0).
    return [0.0 if k == 0 else max(0.0, c - h), 1.0 if k == n else min(1.0, c + h)]


def card_md(card):
    rows = "\n".join(
        f"| {e['world']} | `reppo eval --model {card['name']} {' '.join(e['args'])} --seed {e['seed']} --episodes {e['episodes']}` "
        f"| {e['success_rate']:.2f} [{e['success_wilson95'][0]:.2f}, {e['success_wilson95'][1]:.2f}] | {e['collision_rate']:.2f} | {e['spl']:.2f} |"
        for e in card["evaluations"])
    limits = "\n".join(f"- {x}" for x in card["limits"])
    return f"""# Model card: `{card['name']}`

{card['summary']}

- **Method**: {card['method']} (recipe `{card['recipe']}`)
- **Trained on**: {card['trained_on']}
- **Training**: {card['training']}
- **Chosen**: {card['selection']}
- **Files**: `model.safetensors` (the checkpoint: `reppo eval --model {card['name']}`, `reppo.Policy.pretrained("{card['name']}")`), `model.onnx` (the actor), `config.toml` (the full training config), `card.json` (this card, read by the test).

## Held-out scores (mean action, 100 episodes, success with Wilson 95% interval)

| where | command | success | collision | SPL |
|---|---|---|---|---|
{rows}

`crates/cli/tests/model_cards.rs` reflies every row exactly and 200 fresh episodes (seed {card['evaluations'][0]['seed'] + 1}) of the first, whose Wilson interval must meet the first row's.

## Intended use

{card['intended_use']}

## Known limits

{limits}
"""

def guided_spec(work):
    """The guided generalist of bench/generalist/guided.py, when its shipping rule ships
    one: the run of the seed the rule names, from the run folders under ``work``."""
    from bench.generalist import guided, guided_report

    guided_report.report()
    decision = load_json(os.path.join(guided.OUT, "guided.json"))["ship"]
    if not decision:
        raise SystemExit("bench.generalist.guided: its runs are not all evaluated")
    if not decision["ship"]:
        raise SystemExit(f"bench.generalist.guided's rule does not ship it: {decision['text']}")
    d = guided.DESIGN
    arm = decision["arm"]
    run = os.path.join(_needed(work, "--guided-work"), guided.run_name(decision["seed"], arm=arm))
    residual = arm in ("follow", "residual", "bounded")
    # The card's first row flies the training mixture with the arm's guide (a committed file).
    mix = os.path.join("bench", "generalist", f"guided-{arm}.toml")
    write_text(repo_path(mix), guided.mixture_text(None, arm))
    how = (" whose action is a correction to the guide's follower (guide.follow: the env adds the follower's "
           "action to it)" if residual else "")
    spread = {"residual": " with its spread started at and held above exp(-2.0) (ppo.init_log_std = ppo.min_log_std = -2.0)",
              "bounded": " with its correction bounded (guide.residual_scale = 0.5: each action number clipped to [-1, 1] and halved before the follower's is added) and its spread started at and held above exp(-1.31)"}.get(arm, "")
    return {
        "name": "guided", "run": run, "method": d["method"], "recipe": d["recipe"],
        "summary": f"One pilot for many worlds over a classical plan: {d['method'].upper()} with the guide observation ([guide]: the frontier explorer's next waypoint from the UAV's own map){how}, trained on nine worlds at once (bench/generalist/generalist.toml) under `{d['recipe']}`{spread}.",
        "trained_on": f"{mix} (bench/generalist/generalist.toml with [guide]: cell 0.5 m, margin 0.35 m" + (", follow" if residual else "") + (", residual_scale 0.5" if arm == "bounded" else "") + "): b, b-far, b-arena-80, b-dense, the City and the maze, forest, clutter and blocks generators, a fresh layout every episode, equal weights; state scale 20 m",
        "training": f"python -m bench.generalist.guided run --stage main --arm {arm}, {d['budget']:,} env steps",
        "selection": "bench.generalist.guided's shipping rule: " + decision["text"].replace("**", ""),
        "evaluations": [("its training worlds, fresh layouts", ["--worlds", mix])] + GENERALIST_EVALUATIONS[1:],
        "intended_use": "Flying a user's planar scene or a procedural world zero-shot: a learned pilot that follows the classical explorer's plan; docs/results/generalist-guided/GUIDED.md has its full evaluation.",
        "limits": ["It needs the guide in its observation: the env computes it (Rust, Python); a deployment of model.onnx must compute the same five numbers (docs/ENVIRONMENT.md, section 15) from its own map."]
        + (["model.onnx outputs the correction only: a deployment adds the guide's follower action (reppo_sim::explore::Guide::follower_action) before clipping, as the env does with guide.follow"
            + (", after clipping the correction to [-1, 1] and halving it (guide.residual_scale = 0.5)." if arm == "bounded" else ".")] if residual else [])
        + (["The guide's follower alone (no learning) flies the example scenes at 0.94-0.99 and `frontier` at 0.99-1.00 (GUIDED.md): in a dense forest (0.35 here) fly `frontier`."] if residual else [])
        + ["Planar worlds only (the guide plans on a planar map)."] + COMMON_LIMITS,
    }


def build(binary, spec):
    name = spec["name"]
    d = repo_path("models", name)
    os.makedirs(d, exist_ok=True)
    shutil.copyfile(os.path.join(spec["run"], "checkpoints", "latest.safetensors"), os.path.join(d, "model.safetensors"))
    shutil.copyfile(os.path.join(spec["run"], "config.toml"), os.path.join(d, "config.toml"))
    onnx = os.path.join(d, "model.onnx")
    if os.path.exists(onnx):
        os.remove(onnx)
    _at_root(binary, "export", "--run", spec["run"], "--onnx", onnx)
    evals = []
    for world, args in spec["evaluations"]:
        tmp = os.path.join(d, "eval.tmp.json")
        _at_root(binary, "eval", "--model", name, *args, "--seed", str(CARD_SEED), "--episodes", str(CARD_EPISODES), "--out", tmp)
        e = load_json(tmp)
        os.remove(tmp)
        wins = sum(1 for r in e["results"] if r["outcome"] == "success")
        evals.append({"world": world, "args": args, "seed": CARD_SEED, "episodes": e["episodes"],
                      "success_rate": e["success_rate"], "success_wilson95": wilson95(wins, e["episodes"]),
                      "collision_rate": e["collision_rate"], "spl": e["spl"]})
    card = {k: spec[k] for k in ("name", "summary", "method", "recipe", "trained_on", "training", "selection",
                                 "intended_use", "limits")}
    card["evaluations"] = evals
    with open(os.path.join(d, "card.json"), "w") as f:
        json.dump(card, f, indent=1, sort_keys=True)
        f.write("\n")
    with open(os.path.join(d, "card.md"), "w") as f:
        f.write(card_md(card))
    return f"{name}: " + ", ".join(f"{e['world']} {e['success_rate']:.2f}" for e in evals)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m bench.models.make_models", description=__doc__.split("\n\n")[0])
    p.add_argument("--bin", required=True)
    p.add_argument("--only")
    p.add_argument("--work", required=True, help="folder for the run folders trained here (outside the repository)")
    p.add_argument("--generalist-work", help="bench.generalist's --work of design version 1: model generalist")
    p.add_argument("--generalist-work-v2", help="bench.generalist's --work of design version 2: model generalist")
    p.add_argument("--generalist-out", default=repo_path("docs", "results", "generalist"),
                   help="the generalist's per-run files (default: the committed ones)")
    p.add_argument("--generalist-v3-work", help="bench.generalist.v3's --work: model generalist from version 3, "
                   "when its shipping rule ships one (refused otherwise)")
    p.add_argument("--guided-work", help="bench.generalist.guided's --work: model guided, when its shipping rule "
                   "ships it (refused otherwise; only with --only guided)")
    a = p.parse_args(argv)
    a.work = os.path.abspath(a.work)
    want = set(a.only.split(",")) if a.only else None
    for s in specs(a.bin, a.work, want, a):
        print(build(a.bin, s), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
