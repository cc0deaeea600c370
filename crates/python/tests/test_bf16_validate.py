"""bench/bf16/validate.py: the bf16-against-f32 validation runs its design, records what
arithmetic each run used, skips what is done, and decides only on a complete design."""

import json
import os

import pytest

from bench.bf16 import validate

ROOT = os.path.join(os.path.dirname(__file__), "..", "..", "..")
BIN = os.environ.get("REPPO_BIN", os.path.join(ROOT, "target", "release", "reppo"))


def test_the_design_pairs_every_seed_and_world_in_both_precisions():
    names = {validate.name(*r) for r in validate.runs()}
    assert len(names) == 2 * 2 * 10
    assert "f32-a-s1" in names and "bf16-b-s10" in names


def test_tiny_runs_record_their_arithmetic_and_a_partial_design_is_not_decided(tmp_path):
    if not os.path.exists(BIN):
        pytest.skip("the reppo binary is not built")
    out = tmp_path / "o"
    args = ["run", "--bin", BIN, "--work", str(tmp_path / "w"), "--out", str(out), "--only", "f32-a-s1,bf16-a-s1", "--steps", "2048", "--episodes", "2", "--commit", "abc"]
    assert validate.main(args) == 0
    f, b = (json.load(open(out / f"{p}-a-s1.json")) for p in ("f32", "bf16"))
    assert f["eval"]["episodes"] == 2 and f["eval_seed"] == 1001 and f["commit"] == "abc"
    assert f["arithmetic"] == "f32" and "precision" not in f["config"]
    assert b["arithmetic"].startswith("Precision: `bf16` requested") and 'precision = "bf16"' in b["config"]
    before = (out / "bf16-a-s1.json").read_bytes()
    assert validate.main(args) == 0
    assert (out / "bf16-a-s1.json").read_bytes() == before
    md, js = tmp_path / "B.md", tmp_path / "B.json"
    assert validate.main(["report", "--out", str(out), "--md", str(md), "--json", str(js)]) == 0
    assert "not decided (runs missing)" in md.read_text()
    assert json.loads(js.read_text())["recommended"] is None


def test_the_rule_is_applied_to_a_complete_design(tmp_path):
    pytest.importorskip("reppo")

    def rec(p, w, s, score):
        return {"precision": p, "world": w, "seed": s, "design_version": 1, "commit": "x", "eval_seed": 1000 + s,
                "arithmetic": "f32", "eval": {"success_rate": score}, "seconds_this_invocation": 1.0, "config": ""}

    close = [rec(p, w, s, 0.9 + 0.001 * s) for p in ("f32", "bf16") for w in ("a", "b") for s in range(1, 11)]
    assert validate.summary(close)["recommended"] is True
    far = [rec(p, w, s, 0.9 if p == "f32" or w == "a" else 0.7) for p in ("f32", "bf16") for w in ("a", "b") for s in range(1, 11)]
    s = validate.summary(far)
    assert s["recommended"] is False and s["worlds"]["a"]["within_rule"] and not s["worlds"]["b"]["within_rule"]
