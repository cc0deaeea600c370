"""bench/ (issue 41 item 7): one package whose scripts share `bench.common` (the runner of
the `reppo` binary, result files, COMMIT files) and take their statistics from the public
`reppo.stats`; none edits `sys.path`, imports the private `reppo._reppo` or names a
machine's folders; and every committed report regenerates from its per-run files."""

import ast
import importlib
import math
import os
import re
from pathlib import Path

import pytest

import reppo.stats
from bench import common, reports

ROOT = Path(__file__).resolve().parents[3]
BENCH = ROOT / "bench"
SCRIPTS = sorted(p for p in BENCH.rglob("*.py"))


def _defs(tree):
    return [n.name for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]


def test_bench_scripts_share_one_runner_and_reach_only_public_parts():
    assert SCRIPTS, "no bench scripts found"
    defined = {}
    for path in SCRIPTS:
        text = path.read_text()
        rel = path.relative_to(ROOT)
        tree = ast.parse(text)
        assert "sys.path" not in text, f"{rel} edits sys.path"
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                names = [a.name for a in node.names]
                assert "_reppo" not in names and not (node.module or "").endswith("_reppo"), f"{rel} imports reppo._reppo"
            if isinstance(node, ast.Import):
                assert not any(a.name.endswith("_reppo") for a in node.names), f"{rel} imports reppo._reppo"
        assert "_reppo." not in text, f"{rel} reaches into reppo._reppo"
        assert not re.search(r"""["'](/work|/home|/root|/tmp|/Users)/""", text), f"{rel} names a machine's folder"
        for name in _defs(tree):
            defined.setdefault(name, []).append(str(rel))
        # Every package folder has its __init__.py: the scripts run as modules.
        assert (path.parent / "__init__.py").exists(), f"{path.parent} is not a package"
    # What the scripts share is written once, in bench/common.py.
    for shared in ("reppo", "_reppo", "rates", "write_json", "_write_text", "train", "bootstrap", "load"):
        owners = [f for f in defined.get(shared, []) if f != "bench/common.py"]
        assert owners == [], f"{shared}() is defined again in {owners}"
    # Only the runner starts processes (the parity harness asks git for its commit).
    for path in SCRIPTS:
        if path.name not in ("common.py", "parity.py"):
            assert "subprocess" not in path.read_text(), f"{path.relative_to(ROOT)} runs processes itself"


@pytest.mark.parametrize("module", [
    "bench.common", "bench.reports", "bench.bf16.validate", "bench.finetune.finetune",
    "bench.generalist.generalist", "bench.generalist.report", "bench.models.make_models",
    "bench.parity.parity", "bench.parity.report", "bench.robustness.robustness",
    "bench.scaling.make_pillars", "bench.strong.collect", "bench.strong.space", "bench.strong.strong",
    "bench.frontier.frontier", "bench.memory.ablation", "bench.memory.round2", "bench.time.time_to_quality",
    "bench.memory.round3", "bench.space.envelope", "bench.frontier.check", "bench.generalist.v3",
    "bench.fast.search", "bench.fast.report", "bench.generalist.stability", "bench.generalist.v4",
    "bench.generalist.floor", "bench.generalist.guided", "bench.generalist.guided_report",
    "bench.memory.dense_fast", "bench.generalist.follower_same",
])
def test_every_bench_script_imports_as_a_module(module):
    importlib.import_module(module)


def test_regression_fly_places_flies_every_place_with_every_kind_of_action(tmp_path, monkeypatch):
    """The loop once reused the name of its `actions` argument, so every place after the
    first was flown with sampled actions only (the guided residual arm's first seeds lost
    their mean-action files)."""
    from bench.generalist import v3

    calls = []

    def fake_reppo(binary, *args, **kw):
        out = args[args.index("--out") + 1]
        calls.append((args[args.index("--scene") + 1], "--stochastic" in args))
        Path(out).write_text('{"episodes": 1, "success_rate": 1.0, "collision_rate": 0.0, "timeout_rate": 0.0, '
                             '"spl": 1.0, "mean_length": 1.0, "results": []}')
        return ""

    monkeypatch.setattr(v3, "reppo", fake_reppo)
    monkeypatch.setattr(v3.v1, "eval_record", lambda e: {"success_rate": e["success_rate"]})
    places = [("p1", ["--scene", "one"]), ("p2", ["--scene", "two"]), ("p3", ["--scene", "three"])]
    written = v3.fly_places("reppo", str(tmp_path / "run"), 1, places, ["mean", "sampled"], str(tmp_path / "dst"), {})
    assert sorted(calls) == sorted((p, s) for p in ["one", "two", "three"] for s in [False, True])
    assert sorted(os.path.basename(w) for w in written) == sorted(
        f"{p}-{k}.json" for p in ["p1", "p2", "p3"] for k in ["mean", "sampled"])
    # A second call flies nothing (each place-and-kind file is kept).
    calls.clear()
    assert v3.fly_places("reppo", str(tmp_path / "run"), 1, places, ["mean", "sampled"], str(tmp_path / "dst"), {}) == []
    assert calls == []


def test_the_follower_reference_zeroes_the_mean_head_and_nothing_else(tmp_path):
    import json
    import struct

    from bench.generalist import follower_same

    tensors = {"actor.2.bias": [1.0, 2.0], "actor.4.bias": [3.0, 4.0], "actor.4.weight": [5.0, 6.0, 7.0, 8.0],
               "log_std": [-2.0, -2.0]}
    header, blob = {"__metadata__": {"format": "x"}}, b""
    for name, values in tensors.items():
        raw = struct.pack(f"<{len(values)}f", *values)
        header[name] = {"dtype": "F32", "shape": [len(values)], "data_offsets": [len(blob), len(blob) + len(raw)]}
        blob += raw
    h = json.dumps(header).encode()
    src, dst = tmp_path / "in.safetensors", tmp_path / "out.safetensors"
    src.write_bytes(struct.pack("<Q", len(h)) + h + blob)
    follower_same.zero_mean_head(str(src), str(dst))
    out = dst.read_bytes()
    assert out[:8 + len(h)] == src.read_bytes()[:8 + len(h)]
    got = {name: list(struct.unpack(f"<{len(v)}f", out[8 + len(h) + header[name]["data_offsets"][0]:
                                                      8 + len(h) + header[name]["data_offsets"][1]]))
           for name, v in tensors.items()}
    assert got == {**tensors, "actor.4.bias": [0.0, 0.0], "actor.4.weight": [0.0] * 4}


def test_the_commit_files_keep_each_commit_once(tmp_path):
    common.add_commit(str(tmp_path), "abc123")
    (tmp_path / "COMMIT").write_text("abc123 (the first runs)\ndef456\n")
    common.add_commit(str(tmp_path), "abc123")
    common.add_commit(str(tmp_path), "0f0f0f ")
    assert common.commits(str(tmp_path / "COMMIT")) == ["abc123", "def456", "0f0f0f"]
    assert common.commit_note(str(tmp_path)).startswith("abc123 (the first runs)")
    assert common.commit_note(str(tmp_path / "none")) is None


def test_reppo_stats_is_the_rust_statistics():
    from reppo import _reppo

    x, y = [[0.9, 0.8, 1.0, 0.7]], [[0.5, 0.9, 0.6, 0.4]]
    assert reppo.stats.iqm_interval(x, 7) == _reppo.stats_iqm_interval(x, 7)
    assert reppo.stats.poi_interval(x, y, 7) == _reppo.stats_poi_interval(x, y, 7)
    assert reppo.stats.probability_of_improvement(x, y) == _reppo.stats_poi(x, y)
    assert reppo.stats.iqm([1, 2, 3, 4]) == 2.5
    # The reproduction report's two-level bootstrap (crates/lab/src/stats.rs).
    per_seed = [[1.0] * 8 + [0.0] * 2, [1.0] * 5 + [0.0] * 5, [1.0] * 9 + [0.0]]
    mean, lo, hi = reppo.stats.bootstrap(per_seed, 3)
    # The mean over seeds of each seed's mean: (0.8 + 0.5 + 0.9) / 3.
    assert mean == pytest.approx(2.2 / 3) and lo < mean < hi
    assert reppo.stats.bootstrap(per_seed, 3) == (mean, lo, hi)
    assert reppo.stats.bootstrap([[0.5] * 4] * 3, 1) == (0.5, 0.5, 0.5)
    assert all(math.isnan(v) for v in reppo.stats.bootstrap([[], []], 1))
    # The generalist's and robustness reports keep the bootstrap they were made with:
    # the same point, other draws than the Rust one's (so other intervals).
    frozen = common.frozen_bootstrap(per_seed, lambda g: sum(g) / len(g), 2000, 25)
    assert frozen[0] == pytest.approx(mean) and frozen[1:] != (lo, hi)


def test_every_committed_report_regenerates_from_its_per_run_files(tmp_path):
    """Byte for byte, but for the line of each markdown report that names the command that
    made it (``python -m bench...`` now; the committed reports may still name the
    scripts' paths until they are regenerated in place with ``python -m bench.reports``)."""
    try:
        import matplotlib  # noqa: F401  (PARITY's figure)
    except ImportError:
        names = [n for n in reports.REPORTS if n != "parity"]
    else:
        names = list(reports.REPORTS)
    for name in names:
        written = reports.regenerate(name, str(tmp_path))
        for rel, path in zip(reports.REPORTS[name], written):
            new, old = Path(path).read_bytes(), (ROOT / rel).read_bytes()
            if new == old:
                continue
            assert rel.endswith(".md"), f"{rel} does not regenerate byte for byte"
            a, b = new.decode().split("\n"), old.decode().split("\n")
            assert len(a) == len(b), f"{rel}: other lines"
            diff = [(x, y) for x, y in zip(a, b) if x != y]
            assert len(diff) == 1, f"{rel}: {len(diff)} lines differ"
            x, y = diff[0]
            assert "`python -m bench." in x and "`python bench/" in y, (rel, x, y)
            assert re.sub(r"`python -m bench\.[a-z0-9_.]+", "", x.replace("reppo.stats", "reppo._reppo")) == re.sub(
                r"`python bench/[a-z0-9_/]+\.py", "", y
            ), (rel, x, y)


@pytest.mark.skipif(not os.environ.get("REPPO_BIN"), reason="needs the reppo binary (REPPO_BIN)")
@pytest.mark.parametrize("arm", ["none", "gru", "gru+map", "gru+mapnet"])
def test_the_generalist_v3_configs_resolve_for_every_memory_arm(arm, tmp_path):
    """Whichever arm round three names, every training config of the v3 design (both
    weightings, each family left out) and every evaluation file resolve with the binary."""
    from bench.generalist import v3

    binary = os.environ["REPPO_BIN"]
    method = v3.arm_settings(arm)[0]
    for weighting, left_out in [("fixed", None), ("curriculum", None), ("fixed", "maze"), ("curriculum", "blocks")]:
        cfg = v3.config_text(binary, str(tmp_path), arm, weighting, 1, left_out)
        assert f'method = "{method}"' in cfg
        assert ("[sim.map]" in cfg or "[worlds.sim.map]" in cfg or "window = 9" in cfg) == v3.arm_settings(arm)[2]
        assert ("[worlds.curriculum]" in cfg) == (weighting == "curriculum"), cfg[-400:]
        assert (f'scenario = "{left_out}"' not in cfg) if left_out else ('scenario = "maze"' in cfg)
    for _, args in v3.places(str(tmp_path), arm):
        if args[0] == "--worlds":
            common.reppo(binary, "train", "--worlds", args[1], "--recipe", v3.arm_settings(arm)[1],
                         "--method", method, "--print-config")


def test_the_fast_search_starts_from_the_incumbent_and_draws_the_same_trials(tmp_path):
    """Trial 0 of the fast-recipe search is `strong-novelty` to the byte (the search's
    recipe writer loses nothing), and the draws are the design's seeded ones."""
    from bench.fast import search

    ds = search.draws()
    assert len(ds) == search.DESIGN["trials"] + 1 and ds == search.draws()
    path = tmp_path / "t0.toml"
    path.write_text(search.recipe_toml(ds[0]))
    mine, _ = reppo.train_config(scenario="b", recipe=str(path))
    theirs, _ = reppo.train_config(scenario="b", recipe="strong-novelty")
    assert mine == theirs
    for s in ds[1:]:
        assert all(s[k] in v for k, v in search.DESIGN["space"].items())
        path.write_text(search.recipe_toml(s))
        cfg, _ = reppo.train_config(scenario="b", recipe=str(path))
        assert f"gru = {s['gru']}" in cfg and f"update_epochs = {s['update_epochs']}" in cfg
