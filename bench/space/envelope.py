"""Free altitude's envelope (issue 44, item 2): which world makes the 3D task well posed, so
that waiting above the obstacles is not the best a pilot can do. Measured under the recipe,
with the 3D oracle (``astar-oracle``) on the same held-out episodes as the proof that every
envelope's episodes can be solved. Written, with its rules, before any of its runs.

    python -m bench.space.envelope design
    python -m bench.space.envelope run --bin BINARY --work DIR [--jobs 2] [--commit SHA]
    python -m bench.space.envelope report [--out docs/results/space-envelope]
    python -m bench.space.envelope frontier --bin BINARY --work DIR   # the frontier baseline

An envelope is a set of ``[sim.space]`` values over the default ``b3d`` of the study's
binary (pillars 3-20 m, ceiling 30 m, fans at -30/0/+30 degrees of 13 m rays, targets at
1-12 m, starts at 1.5-6 m; written out as ``BASE``, since the study made ``low`` the default): each changes one thing the diagnosis (docs/results/diagnosis/b3d.md) names,
``low`` all three at once. The step cost is not among them: above 0.001 per step an early
crash (-1) beats a 1000-step timeout, which would reward collisions, not search.

Stage 1 screens every envelope with the cheap learner (PPO under ``strong-novelty-ppo``,
about 90 s per 1.5M steps on one core), one seed, with the reward sets ASN and ASNP (the
potential-based progress term, its discount the learner's: the one aid that moved free
altitude so far, STRONG.md). Stage 2, chosen from stage 1's files by the rules below, gives
the survivors three seeds, the recurrent learner (RE-PPO under ``strong-novelty``) and the
City. ``run`` resumes (each run folder is ``reppo train --resume``d); ``report`` writes
ENVELOPE.md from the per-run files alone.
"""

from __future__ import annotations

import json
import os

from bench.common import add_commit, commit_note, design_run_report, load_json, rates, repo_path, reppo, run_parallel, train_run, write_json, write_text

#: The envelope every one below is laid over: the defaults of the study's binary (631033a),
#: written out so that a later binary (whose defaults are the study's choice) makes the
#: same configs.
BASE = {"ceiling": 30.0, "elevations_deg": [-30.0, 0.0, 30.0], "target_min_altitude": 1.0, "target_max_altitude": 12.0}

DESIGN = {
    "version": 2,
    # envelope -> [sim.space] values over the default b3d / city3d (every other field the default's).
    "envelopes": {
        "default": {},
        # A ceiling near the pillars' heights (3-20 m, so about half reach it): no empty sky
        # to wait in. 12.5 m keeps the default target band (1-12 m) valid, one change only.
        "ceiling": {"ceiling": 12.5},
        # The fans turned down (same ray count): from the flying band the ground is seen.
        "fan-down": {"elevations_deg": [-60.0, -30.0, 0.0]},
        # The target stands on the ground (its centre at 0.5-1.5 m for a 0.5 m ball).
        "ground": {"target_min_altitude": 0.5, "target_max_altitude": 1.5},
        # Targets in the starts' band (1.5-6 m).
        "band": {"target_min_altitude": 1.5, "target_max_altitude": 6.0},
        # All three: a ceiling at 8 m, the fans down, targets at 1-6 m.
        "low": {"ceiling": 8.0, "elevations_deg": [-60.0, -30.0, 0.0], "target_min_altitude": 1.0, "target_max_altitude": 6.0},
    },
    "learners": {
        "ppo": {"method": "ppo", "recipe": "strong-novelty-ppo"},
        "re-ppo": {"method": "re-ppo", "recipe": "strong-novelty"},
        # Version 2: the novelty bonus over 3D cells (ppo.novelty_cell_height, altitude
        # bands of 2 m: the cells are cubes of the recipe's 2 m side).
        "ppo-bands": {"method": "ppo", "recipe": "strong-novelty-ppo", "ppo": {"novelty_cell_height": 2.0}},
    },
    "rewards": ["ASN", "ASNP"],
    "budget": 1_500_000,
    "eval": {"episodes": 100, "seed": "1000 + the training seed", "actions": ["mean", "sampled"],
             "oracle": "astar-oracle on the same episodes of each envelope and world, with SPL"},
    "stage1": {"learner": "ppo", "world": "b3d", "seeds": [1], "arms": "every envelope x every reward set"},
    "stage2": {
        "seeds": [1, 2, 3],
        "ppo_b3d": "the two best stage-1 arms not clearly behind",
        "re_ppo_b3d": "the best stage-1 arm",
        "city3d": "the best stage-1 arm, both learners",
    },
    # Version 2 (2026-12-25, written after stage 2's PPO results and before any of its own
    # runs): does counting altitude bands, which the columns do not reward, help the pilot
    # search the target's altitude? In the old default envelope (where the pilot waits in
    # the sky) and in `low`; three seeds each, the columns' twins the stage-1/2 PPO runs
    # of the same seeds (plus `default` seeds 2-3 with columns, which stage 1 did not run).
    "stage3": {
        "runs": [("ppo-bands", "default", "ASN"), ("ppo-bands", "low", "ASN"), ("ppo", "default", "ASN")],
        "world": "b3d",
        "seeds": [1, 2, 3],
        "rule": "Bands help in an envelope when their success IQM over three seeds is above the columns' with non-overlapping 95% intervals; they hurt when below with non-overlapping intervals; otherwise no evidence either way. Nothing becomes a default by it.",
    },
    # Fixed before the runs.
    "rules": [
        "An arm's stage-1 score is its mean-action success on its 100 held-out episodes; ties are broken by the sampled-action success, then by the order envelopes and reward sets are listed.",
        "A stage-1 arm is clearly behind when its score is more than 0.15 below the best arm's and less than half of it.",
        "Stage 2 takes the two best arms not clearly behind to three seeds with PPO in b3d (seed 1 is stage 1's run), and the best one to three seeds with RE-PPO in b3d and with both learners in city3d.",
        "An envelope whose oracle solves fewer than 99 of its 100 episodes in a world is reported but cannot become a default.",
        "The best stage-2 arm's envelope becomes the default of b3d and city3d only if its b3d IQM over three seeds (the better learner) is at least 0.50 and at least 0.30 above the default envelope's stage-1 score; otherwise the defaults stay and the envelope is offered as a config (examples/worlds/).",
    ],
    "bootstrap_seed": 44,
}

RUN_FIELDS = ("success_rate", "collision_rate", "timeout_rate", "mean_steps")


def arm_name(envelope: str, rewards: str) -> str:
    return f"{envelope}-{rewards.lower()}"


def run_name(learner: str, envelope: str, rewards: str, world: str, seed: int) -> str:
    return f"{learner}-{arm_name(envelope, rewards)}-{world}-s{seed}"


def with_space(text: str, values: dict) -> str:
    """A printed config with the given keys of its ``[sim.space]`` table set (every key
    must be there; lists are written as TOML arrays of floats)."""
    out, section, left = [], None, dict(values)
    for ln in text.splitlines():
        if ln.startswith("["):
            section = ln.strip()
        key = ln.split(" = ", 1)[0]
        if section == "[sim.space]" and key in left:
            v = left.pop(key)
            ln = f"{key} = {json.dumps([float(x) for x in v]) if isinstance(v, list) else float(v)}"
        out.append(ln)
    if left:
        raise ValueError(f"[sim.space] has no {sorted(left)}")
    return "\n".join(out) + "\n"


def with_rewards(text: str, rewards: str) -> str:
    """A printed ASN config with the reward set ``rewards``; ASNP's shaping discount is set
    to the learner's (``ppo.gamma``), which keeps the shaping potential-based for it."""
    if rewards == "ASN":
        return text
    import tomllib

    gamma = tomllib.loads(text)["ppo"]["gamma"]
    out = []
    for ln in text.splitlines():
        if ln.startswith("progress_gamma = "):
            ln = f"progress_gamma = {gamma}"
        elif ln == 'set = "ASN"':
            ln = f'set = "{rewards}"'
        out.append(ln)
    return "\n".join(out) + "\n"


def config_text(binary: str, learner: str, envelope: str, rewards: str, world: str, seed: int) -> str:
    """The run's whole config: the learner's recipe over the world, the envelope's
    ``[sim.space]`` values, the reward set, the seed and its held-out evaluation seed."""
    lr = DESIGN["learners"][learner]
    text = reppo(binary, "train", "--recipe", lr["recipe"], "--method", lr["method"], "--scenario", world,
                 "--rewards", "ASN", "--seed", str(seed), "--steps", str(DESIGN["budget"]),
                 "--eval-seed", str(1000 + seed), "--eval-episodes", str(DESIGN["eval"]["episodes"]), "--print-config")
    for key, value in lr.get("ppo", {}).items():
        if "\n[ppo]\n" not in text:
            raise SystemExit("the printed config has no [ppo] table")
        text = text.replace("\n[ppo]\n", f"\n[ppo]\n{key} = {float(value)}\n", 1)
    return with_rewards(with_space(text, {**BASE, **DESIGN["envelopes"][envelope]}), rewards)


def sim_config(train_config: str) -> str:
    """The simulator part (``[sim]`` and ``[sim.*]``) of a printed training config, as a
    ``reppo eval --config`` file."""
    out, keep = [], False
    for ln in train_config.splitlines():
        if ln.startswith("["):
            name = ln.strip()[1:-1]
            keep = name == "sim" or name.startswith("sim.")
            if keep and name != "sim":
                out.append(f"[{name[4:]}]")
            continue
        if keep:
            out.append(ln)
    return "\n".join(out).strip() + "\n"


# --- the runs -----------------------------------------------------------------------------


def result_path(out: str, name: str) -> str:
    return os.path.join(out, "runs", f"{name}.json")


def oracle_path(out: str, envelope: str, world: str, seed: int) -> str:
    return os.path.join(out, "oracle", f"{envelope}-{world}-s{seed}.json")


def one_run(binary, work, out, learner, envelope, rewards, world, seed, commit):
    """Trains (or resumes) one run, flies its final model on the held-out episodes with
    sampled actions too, and writes its per-run file."""
    name = run_name(learner, envelope, rewards, world, seed)
    path = result_path(out, name)
    if os.path.exists(path):
        return f"{name}: done before"
    folder = os.path.join(work, name)

    def args():
        cfg = folder + ".toml"
        write_text(cfg, config_text(binary, learner, envelope, rewards, world, seed))
        return ["--config", cfg]

    train_run(binary, folder, args)
    sampled = os.path.join(folder, "eval_sampled.json")
    if not os.path.exists(sampled):
        reppo(binary, "eval", "--run", folder, "--episodes", str(DESIGN["eval"]["episodes"]), "--seed", str(1000 + seed),
              "--stochastic", "--out", sampled)
    mean, samp = load_json(os.path.join(folder, "eval.json")), load_json(sampled)
    timing = os.path.join(folder, "timing.json")
    rec = {
        "learner": learner, "envelope": envelope, "rewards": rewards, "world": world, "seed": seed,
        "design_version": DESIGN["version"], "commit": commit, "eval_seed": 1000 + seed,
        "mean": {**rates(mean, "spl"), "outcomes": "".join(r["outcome"][0] for r in mean["results"])},
        "sampled": rates(samp, "spl"),
        "timing": load_json(timing) if os.path.exists(timing) else None,
        "config": open(os.path.join(folder, "config.toml")).read(),
    }
    write_json(path, rec, newline=True)
    return f"{name}: success {mean['success_rate']:.2f} (mean) / {samp['success_rate']:.2f} (sampled)"


def frontier_path(out: str, envelope: str, world: str, seed: int) -> str:
    return os.path.join(out, "frontier", f"{envelope}-{world}-s{seed}.json")


#: A hand-written pilot's name -> (its ``reppo eval --policy``, its per-run file's path).
PILOT_FILES = {"oracle": ("astar-oracle", oracle_path), "frontier": ("frontier", frontier_path)}


def one_pilot(binary, work, out, who, envelope, world, seed):
    """A hand-written pilot (``who``: the 3D oracle, or the frontier explorer, a baseline
    added after stage 2's PPO runs and not part of any rule) on an envelope's held-out
    episodes (those of training seed ``seed``)."""
    policy, where = PILOT_FILES[who]
    path = where(out, envelope, world, seed)
    if os.path.exists(path):
        return f"{who} {envelope} {world} s{seed}: done before"
    cfg = os.path.join(work, f"world-{envelope}-{world}.toml")
    text = with_space(reppo(binary, "train", "--recipe", "strong-novelty-ppo", "--scenario", world, "--print-config"),
                      {**BASE, **DESIGN["envelopes"][envelope]})
    write_text(cfg, sim_config(text))
    tmp = os.path.join(work, f"{who}-{envelope}-{world}-s{seed}.json")
    reppo(binary, "eval", "--policy", policy, "--config", cfg, "--episodes", str(DESIGN["eval"]["episodes"]),
          "--seed", str(1000 + seed), "--out", tmp)
    e = load_json(tmp)
    write_json(path, {"envelope": envelope, "world": world, "eval_seed": 1000 + seed, **rates(e, "spl"),
                      "outcomes": "".join(r["outcome"][0] for r in e["results"])}, newline=True)
    return f"{who} {envelope} {world} s{seed}: success {e['success_rate']:.2f}"


def one_oracle(binary, work, out, envelope, world, seed):
    return one_pilot(binary, work, out, "oracle", envelope, world, seed)


def one_frontier(binary, work, out, envelope, world, seed):
    return one_pilot(binary, work, out, "frontier", envelope, world, seed)


def frontier_runs():
    """Every envelope in b3d, and in city3d the old envelope and the chosen one (`low`), the
    three seeds' episodes."""
    out = [(env, "b3d", s) for env in DESIGN["envelopes"] for s in DESIGN["stage2"]["seeds"]]
    return out + [(env, "city3d", s) for env in ("default", "low") for s in DESIGN["stage2"]["seeds"]]


def stage1_runs():
    s = DESIGN["stage1"]
    return [(s["learner"], env, rw, s["world"], seed) for seed in s["seeds"] for env in DESIGN["envelopes"] for rw in DESIGN["rewards"]]


def ranked_stage1(out: str):
    """Stage 1's arms, best first, by the rules (``None`` while a stage-1 run is missing)."""
    scores = []
    for i, (learner, env, rw, world, seed) in enumerate(stage1_runs()):
        p = result_path(out, run_name(learner, env, rw, world, seed))
        if not os.path.exists(p):
            return None
        r = load_json(p)
        scores.append((r["mean"]["success_rate"], r["sampled"]["success_rate"], -i, env, rw))
    scores.sort(reverse=True)
    best = scores[0][0]
    behind = lambda s: s < best - 0.15 and s < best / 2  # noqa: E731
    return [(env, rw, s, behind(s)) for s, _, _, env, rw in scores]


def stage2_runs(out: str):
    ranked = ranked_stage1(out)
    if ranked is None:
        return None
    alive = [(env, rw) for env, rw, _, behind in ranked if not behind]
    top2, top = alive[:2], alive[0]
    seeds = DESIGN["stage2"]["seeds"]
    todo = [("ppo", env, rw, "b3d", s) for env, rw in top2 for s in seeds]
    todo += [("re-ppo", *top, "b3d", s) for s in seeds]
    todo += [(lr, *top, "city3d", s) for lr in ("ppo", "re-ppo") for s in seeds]
    return todo


def run(args):
    os.makedirs(args.work, exist_ok=True)
    if args.commit:
        add_commit(args.out, args.commit)
    jobs = [lambda e=e: one_oracle(args.bin, args.work, args.out, e, "b3d", 1) for e in DESIGN["envelopes"]]
    jobs += [lambda t=t: one_run(args.bin, args.work, args.out, *t, args.commit) for t in stage1_runs()]
    run_parallel(jobs, args.jobs)
    todo = stage2_runs(args.out)
    print("stage 2:", ", ".join(run_name(*t) for t in todo), flush=True)
    top = todo[-1][1]
    jobs = [lambda s=s, w=w: one_oracle(args.bin, args.work, args.out, top, w, s) for w in ("b3d", "city3d") for s in DESIGN["stage2"]["seeds"]]
    jobs += [lambda: one_oracle(args.bin, args.work, args.out, "default", "city3d", 1)]
    # The cheap runs first (their results come within minutes), then the recurrent ones
    # in b3d before the City's.
    todo.sort(key=lambda t: (t[0] == "re-ppo", t[3] == "city3d"))
    jobs += [lambda t=t: one_run(args.bin, args.work, args.out, *t, args.commit) for t in todo]
    run_parallel(jobs, args.jobs)
    st = DESIGN["stage3"]
    jobs = [lambda t=(lr, env, rw, st["world"], seed): one_run(args.bin, args.work, args.out, *t, args.commit)
            for lr, env, rw in st["runs"] for seed in st["seeds"]]
    run_parallel(jobs, args.jobs)


def run_frontier(binary, work, out, jobs=2):
    """The frontier baseline's evaluations (``python -m bench.space.envelope frontier``)."""
    os.makedirs(work, exist_ok=True)
    run_parallel([lambda t=t: one_frontier(binary, work, out, *t) for t in frontier_runs()], jobs)


# --- the report ---------------------------------------------------------------------------


def _wilson(k: int, n: int, z: float = 1.959964):
    """The 95% Wilson score interval of ``k`` successes in ``n``."""
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * ((p * (1 - p) / n + z * z / (4 * n * n)) ** 0.5) / d
    return max(0.0, c - h), min(1.0, c + h)


def report(out: str):
    from reppo.stats import iqm_interval

    lines = [
        "# Free altitude's envelope: which world makes the 3D task well posed",
        "",
        "Made by `python -m bench.space.envelope report` from the per-run files in this folder;",
        "the design, with its rules, is `bench/space/envelope.py` (committed before its runs).",
        "Success on 100 held-out episodes per run (eval seed 1000 + the training seed), mean action",
        "unless said; `c`/`t` the collision and timeout rates; the oracle (`astar-oracle`, the 3D",
        "planner) flies the same episodes.",
        "",
    ]
    note = commit_note(out)
    if note:
        lines += ["Binaries: " + "; ".join(note.strip().splitlines()), ""]
    lines += ["## The envelopes", "", "| envelope | [sim.space] over the study's base (the then default, now `SpaceConfig::open()`) | oracle in b3d (seed 1001): success, SPL |", "|---|---|---|"]
    for env, vals in DESIGN["envelopes"].items():
        p = oracle_path(out, env, "b3d", 1)
        o = load_json(p) if os.path.exists(p) else None
        ocell = f"{o['success_rate']:.2f}, {o['spl']:.3f}" if o else "-"
        lines.append(f"| `{env}` | {', '.join(f'{k} = {v}' for k, v in vals.items()) or '(none)'} | {ocell} |")
    lines += ["", "## Stage 1: PPO under `strong-novelty-ppo`, b3d, seed 1, 1.5M steps", "",
              "| envelope | rewards | success (mean) [95% Wilson] | c | t | sampled | clearly behind |", "|---|---|---|---|---|---|---|"]
    ranked = ranked_stage1(out)
    flags = {(e, r): b for e, r, _, b in ranked} if ranked else {}
    for learner, env, rw, world, seed in stage1_runs():
        p = result_path(out, run_name(learner, env, rw, world, seed))
        if not os.path.exists(p):
            lines.append(f"| `{env}` | {rw} | (not run) | | | | |")
            continue
        r = load_json(p)
        m = r["mean"]
        lo, hi = _wilson(round(m["success_rate"] * 100), 100)
        lines.append(f"| `{env}` | {rw} | {m['success_rate']:.2f} [{lo:.2f}, {hi:.2f}] | {m['collision_rate']:.2f} | "
                     f"{m['timeout_rate']:.2f} | {r['sampled']['success_rate']:.2f} | {'yes' if flags.get((env, rw)) else 'no'} |")
    todo = stage2_runs(out)
    if todo:
        lines += ["", "## Stage 2: three seeds", "", "| learner | envelope | rewards | world | seeds | success IQM [95%] | per seed | SPL (mean) | oracle success |",
                  "|---|---|---|---|---|---|---|---|---|"]
        groups = {}
        for t in todo:
            groups.setdefault(t[:4], []).append(t)
        for (learner, env, rw, world), ts in groups.items():
            got = [load_json(p) for t in ts if os.path.exists(p := result_path(out, run_name(*t)))]
            if not got:
                lines.append(f"| {learner} | `{env}` | {rw} | {world} | 0 | (not run) | | | |")
                continue
            succ = [g["mean"]["success_rate"] for g in got]
            iqm, lo, hi = iqm_interval([succ], DESIGN["bootstrap_seed"]) if len(got) > 1 else (succ[0], succ[0], succ[0])
            spl = sum(g["mean"].get("spl") or 0.0 for g in got) / len(got)
            orc = [load_json(p)["success_rate"] for t in ts if os.path.exists(p := oracle_path(out, env, world, t[4]))]
            lines.append(f"| {learner} | `{env}` | {rw} | {world} | {len(got)} | {iqm:.2f} [{lo:.2f}, {hi:.2f}] | "
                         f"{' / '.join(f'{s:.2f}' for s in succ)} | {spl:.2f} | {' / '.join(f'{o:.2f}' for o in orc) or '-'} |")
    lines += _decision(out, todo)
    lines += _bands_table(out)
    lines += _frontier_table(out)
    notes = os.path.join(out, "notes.md")
    if os.path.exists(notes):
        lines += ["", "## Reading (written after the runs)", "", open(notes).read().rstrip("\n")]
    write_text(os.path.join(out, "ENVELOPE.md"), "\n".join(lines) + "\n")
    print(os.path.join(out, "ENVELOPE.md"))


def _decision(out, todo):
    """The last rule applied to the per-run files: which envelope becomes the default."""
    from reppo.stats import iqm_interval

    if not todo:
        return []
    best = None
    for learner in ("ppo", "re-ppo"):
        arms = [(t[1], t[2]) for t in todo if t[0] == learner and t[3] == "b3d"]
        for env, rw in dict.fromkeys(arms):  # in the design's order: ties go to the first
            got = [load_json(p)["mean"]["success_rate"] for s in DESIGN["stage2"]["seeds"]
                   if os.path.exists(p := result_path(out, run_name(learner, env, rw, "b3d", s)))]
            if len(got) == len(DESIGN["stage2"]["seeds"]):
                iqm = iqm_interval([got], DESIGN["bootstrap_seed"])[0]
                if best is None or iqm > best[0]:
                    best = (iqm, learner, env, rw)
    if best is None:
        return []
    iqm, learner, env, rw = best
    base = max(load_json(result_path(out, run_name("ppo", "default", r, "b3d", 1)))["mean"]["success_rate"] for r in DESIGN["rewards"])
    paths = [oracle_path(out, env, w, s) for w in ("b3d", "city3d") for s in DESIGN["stage2"]["seeds"]]
    if not all(os.path.exists(p) for p in paths):
        return ["", "## Decision (the last rule)", "",
                f"Not decided: the oracle has not flown every held-out episode set of `{env}` (b3d and city3d, seeds 1-3)."]
    oracle = [load_json(p)["success_rate"] for p in paths]
    solvable = all(o >= 0.99 for o in oracle)
    met = iqm >= 0.50 and iqm >= base + 0.30 and solvable
    return ["", "## Decision (the last rule)", "",
            f"The best stage-2 arm in b3d with all three seeds: {learner} in `{env}` ({rw}), IQM {iqm:.2f}; the default "
            f"envelope's best stage-1 score {base:.2f}; its oracle solves {min(oracle):.2f} or more of every world's episodes "
            f"({len(oracle)} evaluations). " + (f"By the rule `{env}` becomes the default envelope of b3d and city3d." if met
                                               else "By the rule the defaults stay.")]


def _bands_table(out):
    """Version 2's question: novelty over altitude bands against columns, by its rule."""
    from reppo.stats import iqm_interval

    st = DESIGN["stage3"]
    rows = []
    for env in ("default", "low"):
        got = {}
        for lr in ("ppo", "ppo-bands"):
            rs = [load_json(p)["mean"]["success_rate"] for s in st["seeds"]
                  if os.path.exists(p := result_path(out, run_name(lr, env, "ASN", st["world"], s)))]
            got[lr] = rs if len(rs) == len(st["seeds"]) else None
        if not all(got.values()):
            rows.append(f"| `{env}` | (not every run done) | | |")
            continue
        ci = {lr: iqm_interval([v], DESIGN["bootstrap_seed"]) for lr, v in got.items()}
        (c, clo, chi), (b, blo, bhi) = ci["ppo"], ci["ppo-bands"]
        verdict = "help" if blo > chi else "hurt" if bhi < clo else "no evidence either way"
        cell = lambda lr: f"{ci[lr][0]:.2f} [{ci[lr][1]:.2f}, {ci[lr][2]:.2f}] ({' / '.join(format(x, '.2f') for x in got[lr])})"  # noqa: E731
        rows.append(f"| `{env}` | {cell('ppo')} | {cell('ppo-bands')} | {verdict} |")
    return ["", "## Version 2: the novelty bonus over altitude bands (PPO, ASN, b3d, three seeds)", "",
            "`ppo-bands` is `strong-novelty-ppo` with `ppo.novelty_cell_height = 2` (cells of 2 x 2 x 2 m counted from the",
            "start); its twins are the same runs with columns. Rule: " + st["rule"], "",
            "| envelope | columns: IQM [95%] (per seed) | bands: IQM [95%] (per seed) | bands |", "|---|---|---|---|", *rows]


def _frontier_table(out):
    got = [(t, load_json(p)) for t in frontier_runs() if os.path.exists(p := frontier_path(out, *t))]
    if not got:
        return []
    lines = ["", "## The frontier explorer on the same episodes (a baseline, added after the PPO runs)", "",
             "`frontier` at free altitude (`crates/pilots/src/frontier/space.rs`, written during the study and not",
             "part of its rules): a layered map at a cruise altitude, the target along any fan's ray. Its cruise",
             "rule (the band's top when the fans look only down) was changed after its first flight in `low` on",
             "seed 1001's episodes (0.72 before); seeds 1002-1003's episodes had not been flown by it.", "",
             "| envelope | world | success per eval seed (1001 / 1002 / 1003) | SPL | collisions |", "|---|---|---|---|---|"]
    groups = {}
    for (env, w, s), r in got:
        groups.setdefault((env, w), []).append(r)
    for (env, w), rs in groups.items():
        per = " / ".join(format(r["success_rate"], ".2f") for r in rs)
        lines.append(f"| `{env}` | {w} | {per} | "
                     f"{sum(r['spl'] for r in rs) / len(rs):.2f} | {sum(r['collision_rate'] for r in rs) / len(rs):.2f} |")
    return lines


def main():
    import sys

    if sys.argv[1:2] == ["frontier"]:
        import argparse
        import tempfile

        ap = argparse.ArgumentParser(prog="python -m bench.space.envelope frontier")
        ap.add_argument("cmd")
        ap.add_argument("--bin", required=True)
        ap.add_argument("--work", default=os.path.join(tempfile.gettempdir(), "reppo-envelope"))
        ap.add_argument("--out", default=repo_path("docs", "results", "space-envelope"))
        ap.add_argument("--jobs", type=int, default=2)
        a = ap.parse_args()
        run_frontier(a.bin, a.work, a.out, a.jobs)
        return
    design_run_report(__doc__, DESIGN, run, report, "reppo-envelope", repo_path("docs", "results", "space-envelope"))


if __name__ == "__main__":
    main()
