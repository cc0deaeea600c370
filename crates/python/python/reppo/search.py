"""``python -m reppo.search run|test|report|recipe``: the recipe search of issue 21 on Ray Tune.

The search is defined in :data:`SEARCH` (the space, the trial budget, the tuning world
and seed, the validation and test episodes, the selection rule), committed before any of
its results. Each trial is one :class:`reppo.ray.Trainable` run whose settings are drawn
from the space by Tune's seeded random search; ASHA stops the weaker half of the trials at
each rung (by the success of their last training episodes, the only signal a trial has
before it ends), and every trial that runs to the end is flown on the *validation*
episodes with its mean action. Selection uses those validation scores only; the selected
settings are then trained again on fresh seeds and flown on the *test* episodes (the
same held-out episodes as docs/results/PARITY.md), which nothing was tuned on::

    python -m reppo.search run --method ppo --out /shared/search          # one method's trials
    python -m reppo.search test --method ppo --out /shared/search         # the selection, on test seeds
    python -m reppo.search report --out /shared/search --md SEARCH.md     # tables from the files

``--address auto`` runs the trials on a Ray cluster (docs/CLUSTER.md); ``OUT`` must then
be one path every node reaches. Every step is resumable: ``run`` continues an interrupted
Tune experiment (``OUT/tune/<method>``), ``test`` skips finished runs. Per-trial and
per-run scores are written as JSON files under ``OUT/results/`` as each finishes.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Optional, Sequence

from . import _reppo

#: The committed search (issue 21, item 1), fixed on 2026-12-17 before any of its
#: results were seen. The learner settings start from the SB3 parity recipe
#: (recipes/sb3.toml, docs/results/PARITY.md); what the space does not name stays there.
SEARCH: dict[str, Any] = {
    "version": 1,
    "methods": ["ppo", "re-ppo"],
    # the tuning rung: Scenario B with the target at least 25 m away (the study's
    # `b-far`), where the paper's settings reach 0.04 and the parity recipe 0.95
    "world": {"name": "b-far", "sim": {"spawn": {"min_distance": 25.0}}},
    "budget_steps": 1_500_000,
    # the same trial budget for every searched method
    "trials_per_method": 16,
    "search_seed": 21,
    "tuning_seed": 101,
    # ASHA: rungs at 375k, 750k and 1.5M steps, half the trials kept at each
    "asha": {"grace_steps": 375_000, "reduction_factor": 2},
    # validation: 100 episodes of eval seed 7000 + the tuning seed, mean action
    "validation": {"eval_seed": 7101, "episodes": 100, "action": "mean"},
    # test: the selection trained on seeds 1-3, each flown on the 100 episodes of eval
    # seed 1000 + seed (PARITY.md's), mean and sampled actions
    "test": {"seeds": [1, 2, 3], "eval_seed_offset": 1000, "episodes": 100},
    "selection": "the trial with the highest validation success (mean action) among those "
    "that ran to the end; ties go to the lower trial index",
    "space": {
        "gamma": [0.95, 0.98, 0.99, 0.995],
        "gae_lambda": [0.9, 0.95, 0.98],
        "learning_rate": {"loguniform": [1e-4, 1e-3]},
        "anneal_lr": [False, True],
        "ent_coef": [0.0, 0.001, 0.003, 0.01],
        "rollout": [[8, 256], [16, 128], [16, 256], [32, 64]],
        "minibatch_steps": [256, 512, 1024],
        "update_epochs": [4, 10],
        "clip_coef": [0.1, 0.2],
        "max_grad_norm": [0.5, 1.0],
        "init_log_std": [-0.5, 0.0],
        # recurrent methods only: the truncation of the GRU's backpropagation, and
        # whether the critic has its own copy of the body
        "seq_len": [8, 16, 32],
        "separate_critic": [False, True],
    },
    # asked for by the issue but not in this learner yet, so not searched in version 1
    "not_searched": ["observation normalisation", "return normalisation",
                     "entropy schedule", "GRU burn-in"],
}

#: The networks searched: SB3's MlpPolicy sizes for the heads; PPO reads the absolute
#: state (the paper's PPO), RE-PPO its OMI body and the start-relative state.
_OMI = {"kind": "omi", "perception": [128, 64], "state": [128, 64], "gru": 128}
NETS = {
    "ppo": {"obs_mode": "absolute", "body": {"kind": "mlp", "hidden": []},
            "actor": [64, 64], "critic": [64, 64]},
    "re-ppo": {"obs_mode": "relative", "body": _OMI, "actor": [64, 64], "critic": [64, 64]},
}
RECURRENT = {"re-ppo"}


def _check_method(method: str) -> None:
    if method not in SEARCH["methods"]:
        raise ValueError(f"unknown --method {method!r}: the search has {', '.join(SEARCH['methods'])}")


def base_config(search: dict = SEARCH) -> dict:
    """The SB3 parity recipe on the tuning world, as a config dict."""
    import tomllib

    toml_text, _ = _reppo.resolve_train_config(
        None, scenario="b", recipe="sb3", steps=search["budget_steps"],
        seed=search["tuning_seed"], threads=1,
    )
    cfg = tomllib.loads(toml_text)
    for section, values in search["world"]["sim"].items():
        cfg["sim"].setdefault(section, {}).update(values)
    return cfg


def trial_config(method: str, sample: dict, search: dict = SEARCH) -> dict:
    """The full training config of one draw from the space (a pure function)."""
    _check_method(method)
    cfg = base_config(search)
    cfg["method"] = method
    net = json.loads(json.dumps(NETS[method]))
    ppo = cfg["ppo"]
    for k in ("gamma", "gae_lambda", "learning_rate", "anneal_lr", "ent_coef", "update_epochs",
              "clip_coef", "max_grad_norm", "init_log_std"):
        ppo[k] = sample[k]
    ppo["num_envs"], ppo["num_steps"] = (int(x) for x in sample["rollout"])
    seq = int(sample["seq_len"]) if method in RECURRENT else 1
    ppo["seq_len"] = seq
    ppo["seqs_per_minibatch"] = max(1, int(sample["minibatch_steps"]) // seq)
    ppo["grad_shards"] = min(ppo.get("grad_shards", 1), ppo["seqs_per_minibatch"])
    if method in RECURRENT:
        net["separate_critic"] = bool(sample["separate_critic"])
    cfg["net"] = net
    return cfg


#: The keys of a trial's Tune config that are not draws from the space.
_FIXED = ("method", "design")


def param_space(method: str, search: dict = SEARCH) -> dict:
    """The space as Tune's search space (the draws of :func:`trial_config`), plus the
    method and the design (constants, so that a trial carries what it was run under)."""
    from ray import tune

    space: dict[str, Any] = {"method": method, "design": search}
    for k, v in search["space"].items():
        if isinstance(v, dict):
            lo, hi = v["loguniform"]
            space[k] = tune.loguniform(lo, hi)
        else:
            space[k] = tune.choice(v)
    return space


def _trainable():
    from .ray import Trainable

    class SearchTrainable(Trainable):
        """A trial: one draw of the space as a :class:`reppo.ray.Trainable` run."""

        def setup(self, config: dict) -> None:
            sample = {k: v for k, v in config.items() if k not in _FIXED}
            search = config["design"]
            cfg = trial_config(config["method"], sample, search)
            val = search["validation"]
            super().setup({"config": cfg, "eval_seed": val["eval_seed"],
                           "eval_episodes": val["episodes"], "threads": 1,
                           "updates_per_step": 8})

    return SearchTrainable


def _write_json(path: Path, value: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(value, indent=1, sort_keys=True, allow_nan=False) + "\n")
    os.replace(tmp, path)


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _trial_callback(results: Path, method: str, commit: str):
    from ray.tune import Callback

    class WriteTrial(Callback):
        """Writes each finished (or stopped) trial's draw and scores to its own file."""

        def on_trial_complete(self, iteration, trials, trial, **info):
            last = trial.last_result or {}
            index = int(trial.trial_id.split("_")[-1]) if "_" in trial.trial_id else None
            sample = {k: v for k, v in trial.config.items() if k not in _FIXED}
            ended = last.get("eval/success_rate") is not None
            _write_json(results / f"trial-{method}-{trial.trial_id}.json", {
                "method": method, "trial_id": trial.trial_id, "index": index,
                "sample": sample, "global_step": int(last.get("global_step", 0)),
                "ran_to_end": ended,
                "validation_success": _num(last.get("eval/success_rate")),
                "validation_spl": _num(last.get("eval/spl")),
                "recent_success": _num(last.get("recent_success")),
                "commit": commit, "search_version": SEARCH["version"],
            })

    return WriteTrial()


def _commit() -> str:
    return os.environ.get("REPPO_COMMIT", "unknown")


def run(method: str, out: Path, address: Optional[str] = None, num_cpus: Optional[int] = None,
        trials: Optional[int] = None, search: dict = SEARCH) -> int:
    """Runs (or continues) one method's trials."""
    import ray

    _check_method(method)
    own = not ray.is_initialized()
    if own:
        ray.init(address=address, num_cpus=None if address else num_cpus,
                 include_dashboard=False, log_to_driver=False)
    try:
        _fit(method, out, trials, search)
    finally:
        if own:
            ray.shutdown()
    return 0


def _fit(method: str, out: Path, trials: Optional[int], search: dict) -> None:
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search import BasicVariantGenerator

    storage = (out / "tune").resolve()
    name = method
    trainable = _trainable()
    callback = _trial_callback(out / "results", method, _commit())
    asha = search["asha"]
    path = storage / name
    if tune.Tuner.can_restore(str(path)):
        print(f"continuing the search in {path}", file=sys.stderr)
        tuner = tune.Tuner.restore(str(path), trainable=trainable, resume_unfinished=True,
                                   restart_errored=True, param_space=param_space(method, search))
    else:
        tuner = tune.Tuner(
            trainable,
            param_space=param_space(method, search),
            tune_config=tune.TuneConfig(
                num_samples=trials or search["trials_per_method"],
                search_alg=BasicVariantGenerator(random_state=search["search_seed"]),
                scheduler=ASHAScheduler(
                    time_attr="global_step", metric="recent_success", mode="max",
                    max_t=search["budget_steps"], grace_period=asha["grace_steps"],
                    reduction_factor=asha["reduction_factor"]),
            ),
            run_config=tune.RunConfig(name=name, storage_path=str(storage), callbacks=[callback],
                                      verbose=1),
        )
    tuner.fit()


def trials_of(results: Path, method: str) -> list[dict]:
    """The per-trial files of one method, in trial order."""
    rows = [json.loads(p.read_text()) for p in sorted(results.glob(f"trial-{method}-*.json"))]
    return sorted(rows, key=lambda r: (r["index"] is None, r["index"] or 0, r["trial_id"]))


def select(rows: list[dict]) -> Optional[dict]:
    """The committed selection rule over one method's trials."""
    done = [r for r in rows if r["ran_to_end"] and r["validation_success"] is not None]
    if not done:
        return None
    best = max(r["validation_success"] for r in done)
    return next(r for r in done if r["validation_success"] == best)


def _test_one(method: str, sample: dict, seed: int, out: Path, commit: str, trial_id: str,
              search: dict) -> Path:
    import reppo

    dst = out / "results" / f"test-{method}-s{seed}.json"
    if dst.exists():
        return dst
    cfg = trial_config(method, sample, search)
    cfg["seed"] = seed
    test = search["test"]
    eval_seed = test["eval_seed_offset"] + seed
    folder = out / "test-runs" / f"{method}-s{seed}"
    if folder.exists():
        import shutil

        shutil.rmtree(folder)  # an interrupted run restarts from scratch
    t0 = time.perf_counter()
    r = reppo.train(config=cfg, out=folder, eval_seed=eval_seed,
                    eval_episodes=test["episodes"], progress=False)
    train_s = time.perf_counter() - t0
    mean = r.eval
    sampled = r.evaluate(episodes=test["episodes"], seed=eval_seed, stochastic=True)
    keep = ("success_rate", "collision_rate", "timeout_rate", "spl", "mean_length")
    _write_json(dst, {
        "method": method, "seed": seed, "trial_id": trial_id, "sample": sample,
        "eval_seed": eval_seed, "train_seconds": train_s, "steps": r.global_step,
        "mean": {k: mean.get(k) for k in keep}, "sampled": {k: sampled.get(k) for k in keep},
        "mean_outcomes": [e["outcome"] for e in mean["results"]],
        "sampled_outcomes": [e["outcome"] for e in sampled["results"]],
        "commit": commit, "search_version": search["version"],
    })
    return dst


def test(method: str, out: Path, jobs: int = 1, search: dict = SEARCH) -> int:
    """Trains the selected settings on the test seeds and flies the test episodes."""
    _check_method(method)
    best = select(trials_of(out / "results", method))
    if best is None:
        print(f"no {method} trial has run to the end in {out}/results: run the search first",
              file=sys.stderr)
        return 2
    print(f"{method}: trial {best['trial_id']} (validation {best['validation_success']:.2f})",
          file=sys.stderr)
    commit = _commit()
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        for path in pool.map(lambda s: _test_one(method, best["sample"], s, out, commit,
                                                 best["trial_id"], search),
                             search["test"]["seeds"]):
            print(f"wrote {path}", file=sys.stderr)
    return 0


def _bootstrap(outcomes_per_seed: list[list[str]], n: int = 4000, rng_seed: int = 0):
    """Mean success over seeds with a two-level (seeds, then episodes) bootstrap 95%
    interval, as docs/results/PARITY.md and the study compute it."""
    import numpy as np

    runs = [np.array([o == "success" for o in outs], dtype=np.float64) for outs in outcomes_per_seed]
    if not runs:
        return None, None, None
    mean = float(np.mean([r.mean() for r in runs]))
    rng = np.random.default_rng(rng_seed)
    stats = np.empty(n)
    for i in range(n):
        picks = rng.integers(0, len(runs), len(runs))
        stats[i] = np.mean([runs[j][rng.integers(0, len(runs[j]), len(runs[j]))].mean()
                            for j in picks])
    return mean, float(np.percentile(stats, 2.5)), float(np.percentile(stats, 97.5))


def _cell(v) -> str:
    """A drawn value for a table: floats to 3 significant digits."""
    if isinstance(v, float) and not v.is_integer():
        return f"{v:.3g}"
    return json.dumps(v)


def _fmt(x, digits=2):
    return "-" if x is None else f"{x:.{digits}f}"


def write_report(out: Path, md: Path) -> None:
    """SEARCH.md (and SEARCH.json beside it, every trial and test run) from the files."""
    results = out / "results"
    space_keys = list(SEARCH["space"])
    lines = ["# The recipe search (issue 21, item 1)", "",
             f"Generated by `python -m reppo.search report --out {out} --md {md}` from the "
             "per-trial and per-run files; the search is defined in "
             "`crates/python/python/reppo/search.py` (`SEARCH`), committed before its results.", "",
             "## Design", "",
             f"- methods: {', '.join(SEARCH['methods'])}; {SEARCH['trials_per_method']} trials each, "
             f"{SEARCH['budget_steps']:,} steps per trial, tuning world `{SEARCH['world']['name']}`, "
             f"training seed {SEARCH['tuning_seed']}; Tune's random search seeded {SEARCH['search_seed']}",
             f"- ASHA: rungs from {SEARCH['asha']['grace_steps']:,} steps, reduction factor "
             f"{SEARCH['asha']['reduction_factor']}, on the success of the last 100 training episodes",
             f"- validation: {SEARCH['validation']['episodes']} episodes of eval seed "
             f"{SEARCH['validation']['eval_seed']}, mean action; selection: {SEARCH['selection']}",
             f"- test: the selection trained on seeds {SEARCH['test']['seeds']}, each flown on the "
             f"{SEARCH['test']['episodes']} episodes of eval seed {SEARCH['test']['eval_seed_offset']} "
             "+ seed (those of PARITY.md), mean and sampled action",
             "- space: " + "; ".join(f"`{k}` {json.dumps(v)}" for k, v in SEARCH["space"].items()),
             "- not searched (not in the learner yet): " + ", ".join(SEARCH["not_searched"]), ""]
    everything: dict[str, Any] = {"search": SEARCH, "methods": {}}
    for method in SEARCH["methods"]:
        rows = trials_of(results, method)
        best = select(rows)
        tests = [json.loads(p.read_text()) for p in sorted(results.glob(f"test-{method}-s*.json"))]
        everything["methods"][method] = {"trials": rows, "selected": best, "test": tests}
        lines += [f"## {method}", "",
                  f"{len(rows)} of {SEARCH['trials_per_method']} trials finished or stopped; "
                  f"{sum(r['ran_to_end'] for r in rows)} ran to the end.", ""]
        if rows:
            recurrent_only = ("seq_len", "separate_critic")
            head = [f"{k} (unused)" if method not in RECURRENT and k in recurrent_only else k
                    for k in space_keys]
            lines += ["| trial | steps | validation success | recent training success | "
                      + " | ".join(head) + " |",
                      "|---|---:|---:|---:|" + "---|" * len(space_keys)]
            for r in rows:
                mark = " **(selected)**" if best is not None and r["trial_id"] == best["trial_id"] else ""
                lines.append(f"| {r['trial_id']}{mark} | {r['global_step']:,} | "
                             f"{_fmt(r['validation_success'])} | {_fmt(r['recent_success'])} | "
                             + " | ".join(_cell(r["sample"].get(k)) for k in space_keys) + " |")
            lines.append("")
        if tests:
            m = _bootstrap([t["mean_outcomes"] for t in tests])
            s = _bootstrap([t["sampled_outcomes"] for t in tests])
            lines += [f"Test ({len(tests)} seeds, {SEARCH['test']['episodes']} held-out episodes each): "
                      f"mean action {_fmt(m[0])} [{_fmt(m[1])}, {_fmt(m[2])}], sampled "
                      f"{_fmt(s[0])} [{_fmt(s[1])}, {_fmt(s[2])}].", "",
                      "| seed | success (mean) | success (sampled) | SPL (mean) | train s | commit |",
                      "|---:|---:|---:|---:|---:|---|"]
            for t in tests:
                lines.append(f"| {t['seed']} | {_fmt(t['mean']['success_rate'])} | "
                             f"{_fmt(t['sampled']['success_rate'])} | {_fmt(t['mean']['spl'])} | "
                             f"{t['train_seconds']:.0f} | `{t['commit'][:10]}` |")
            lines.append("")
    # The hand-written reading, kept beside the report (written after the results).
    notes = md.with_name("search_notes.md")
    if notes.exists():
        lines += ["## Reading (hand-written, from the tables above)", "", notes.read_text().strip(), ""]
    md.parent.mkdir(parents=True, exist_ok=True)
    md.write_text("\n".join(lines) + "\n")
    _write_json(md.with_suffix(".json"), everything)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"not a recipe value: {v!r}")


def _toml_table(name: str, table: dict, lines: list[str]) -> None:
    lines += ["", f"[{name}]"]
    subs = []
    for k, v in table.items():
        if isinstance(v, dict):
            subs.append((k, v))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v in subs:
        _toml_table(f"{name}.{k}", v, lines)


def recipe_text(method: str, out: Path, search: dict = SEARCH) -> str:
    """The selected trial of `method` as a recipe file (method, net, ppo, total_steps)."""
    best = select(trials_of(out / "results", method))
    if best is None:
        raise SystemExit(f"no {method} trial has run to the end in {out}/results")
    cfg = json.loads(_reppo.train_config_json(_reppo.resolve_train_config(
        trial_config(method, best["sample"], search))[0]))
    tests = [json.loads(p.read_text()) for p in sorted((out / "results").glob(f"test-{method}-s*.json"))]
    lines = [f"# The recipe search's selection for {method} (python -m reppo.search, design version "
             f"{search['version']}): trial {best['trial_id']}, validation success "
             f"{best['validation_success']:.2f} (mean action, {search['validation']['episodes']} "
             f"episodes of eval seed {search['validation']['eval_seed']}) in {search['world']['name']}.",
             "# Test seeds (mean / sampled success): " + (", ".join(
                 f"s{t['seed']} {t['mean']['success_rate']:.2f} / {t['sampled']['success_rate']:.2f}"
                 for t in tests) or "not run") + ".",
             "# Generated by `python -m reppo.search recipe`; docs/results/SEARCH.md has the search.",
             f"method = {_toml_value(method)}",
             f"total_steps = {cfg['total_steps']}"]
    _toml_table("ppo", cfg["ppo"], lines)
    _toml_table("net", cfg["net"], lines)
    return "\n".join(lines) + "\n"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m reppo.search", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="one method's trials (resumable)")
    t = sub.add_parser("test", help="the selected settings on the test seeds (resumable)")
    for s in (r, t):
        s.add_argument("--method", required=True, choices=SEARCH["methods"])
        s.add_argument("--out", required=True, type=Path)
    r.add_argument("--address", help="a running Ray cluster (default: a local one)")
    r.add_argument("--num-cpus", type=int, help="CPUs of the local Ray (default: the cores)")
    r.add_argument("--trials", type=int, help=f"trials (default {SEARCH['trials_per_method']}; "
                   "fewer only to try the machinery)")
    t.add_argument("--jobs", type=int, default=1, help="test runs at once (default 1)")
    w = sub.add_parser("report", help="SEARCH.md and its JSON from the files")
    w.add_argument("--out", required=True, type=Path)
    w.add_argument("--md", required=True, type=Path)
    c = sub.add_parser("recipe", help="print the selection of a method as a recipe file")
    c.add_argument("--method", required=True, choices=SEARCH["methods"])
    c.add_argument("--out", required=True, type=Path)
    d = sub.add_parser("design", help="print the committed search definition")
    d.add_argument("--json", action="store_true")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    a = _parser().parse_args(argv)
    if a.cmd == "run":
        return run(a.method, a.out, a.address, a.num_cpus, a.trials)
    if a.cmd == "test":
        return test(a.method, a.out, a.jobs)
    if a.cmd == "recipe":
        sys.stdout.write(recipe_text(a.method, a.out))
        return 0
    if a.cmd == "report":
        write_report(a.out, a.md)
        print(f"wrote {a.md} and {a.md.with_suffix('.json')}", file=sys.stderr)
        return 0
    print(json.dumps(SEARCH, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
