"""bench/finetune/finetune.py: the fine-tuning design pairs its arms, trains a
fine-tuned run from its own seed's source, and its report says what is missing."""

import json
import os

import pytest

from bench.finetune import finetune

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))

BIN = os.environ.get("REPPO_BIN", os.path.join(ROOT, "target", "release", "reppo"))


def test_the_design_pairs_every_arm_on_the_same_seeds_scenes_and_budgets():
    d = finetune.DESIGN
    names = [finetune.name(*t) for t in finetune.jobs()]
    assert len(names) == len(set(names))
    n = len(d["seeds"])
    assert len(names) == n + len(d["scenes"]) * n + len(d["budgets"]) * len(d["scenes"]) * len(d["arms"]) * n
    first_user = min(i for i, t in enumerate(finetune.jobs()) if t[0] == "finetune")
    assert all(t[0] == "source" for t in finetune.jobs()[: n]) and first_user > n


def test_a_fine_tuned_run_starts_from_its_seed_s_source_and_the_report_names_the_rest(tmp_path):
    if not os.path.exists(BIN):
        pytest.skip("the reppo binary is not built")
    args = ["run", "--bin", BIN, "--work", str(tmp_path / "w"), "--out", str(tmp_path / "o"),
            "--only", "finetune-maze-300k-s2,scratch-maze-300k-s2", "--steps", "2048", "--episodes", "2", "--commit", "abc"]
    assert finetune.main(args) == 0
    src = json.load(open(tmp_path / "o" / "source-b-s2.json"))
    assert set(src["zero_shot"]) == set(finetune.DESIGN["scenes"]) and src["zero_shot"]["maze"]["episodes"] == 2
    tuned = json.load(open(tmp_path / "o" / "finetune-maze-300k-s2.json"))
    scratch = json.load(open(tmp_path / "o" / "scratch-maze-300k-s2.json"))
    assert f'init_from = "{tmp_path / "w" / "source-b-s2"}"' in tuned["config"]
    assert "init_from" not in scratch["config"] and tuned["commit"] == "abc"
    assert tuned["mean"]["episodes"] == 2 and tuned["sampled"]["episodes"] == 2 and tuned["eval_seed"] == 1002
    md = str(tmp_path / "F.md")
    assert finetune.main(["report", "--out", str(tmp_path / "o"), "--md", md]) == 0
    text = open(md).read()
    assert "Not run yet (60 of 63 results)" in text and "| maze | 300k |" in text
    before = (tmp_path / "o" / "finetune-maze-300k-s2.json").read_bytes()
    assert finetune.main(args) == 0
    assert (tmp_path / "o" / "finetune-maze-300k-s2.json").read_bytes() == before
