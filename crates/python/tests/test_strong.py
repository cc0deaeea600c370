"""bench/strong: STRONG.md assembled from a (tiny) study under the recipe and an aid's
ablation arm held against it; a part not run yet is said to be missing."""

import json
import os
import subprocess

import pytest

from bench.strong import collect, space, strong

ROOT = os.path.join(os.path.dirname(__file__), "..", "..", "..")
BIN = os.environ.get("REPPO_BIN", os.path.join(ROOT, "target", "release", "reppo"))

TINY = ["--scale", "0.001", "--eval-episodes", "2", "--seeds", "1", "--jobs", "2"]


def reppo(*args):
    r = subprocess.run([BIN, *args], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    if not os.path.exists(BIN):
        pytest.skip("the reppo binary is not built")
    d = tmp_path_factory.mktemp("strong")
    study, aid = str(d / "study"), str(d / "aid")
    reppo("study", "--recipe", "strong", "--rungs", "b-far", *TINY, "--out", study)
    recipe = os.path.join(ROOT, "recipes", "aids", "strong-novelty.toml")
    reppo("study", "--recipe", recipe, "--methods", "re-ppo", "--rungs", "b-far", *TINY, "--out", aid, "--control", study)
    return d, study, aid


def test_the_report_has_every_part_and_the_json_every_run(studies):
    d, study, aid = studies
    committed = str(d / "committed")
    c = collect.collect(study, committed, commit="abc123")
    assert c["runs"] == 4
    assert os.path.exists(os.path.join(committed, "runs", "b-far", "re-ppo-b-ASN-s1", "eval.json"))
    assert not os.path.exists(os.path.join(committed, "runs", "b-far", "re-ppo-b-ASN-s1", "checkpoints"))
    # A rerun of the collection finds the same bytes.
    assert collect.collect(study, committed)["new"] == 0
    # A chunk in a folder of its own: its runs, not its report; each binary's commit kept.
    only = str(d / "only")
    assert collect.collect(study, only, commit="abc123", runs_only=True)["runs"] == 4
    assert not os.path.exists(os.path.join(only, "STUDY.md"))
    assert os.path.exists(os.path.join(only, "runs", "b-far", "re-ppo-b-ASN-s1", "eval.json"))
    collect.collect(study, only, commit="def456", runs_only=True)
    collect.collect(study, only, commit="abc123", runs_only=True)
    assert open(os.path.join(only, "COMMIT")).read().split() == ["abc123", "def456"]
    md, js = str(d / "STRONG.md"), str(d / "STRONG.json")
    args = ["--study", committed, "--aid", f"novelty={aid}", "--novelty-study", only, "--anneal", only, "--md", md, "--json", js, "--notes", "none"]
    assert strong.main(args) == 0
    text = open(md).read()
    for part in ["## Goals", "## Against SB3 at equal budget", "## The recipe search", "## The paper's question under the recipe", "### novelty", "`abc123`", "## The paper's question under the kept aid"]:
        assert part in text, part
    assert "is **not kept**" in text or "is **kept**" in text
    out = json.load(open(js))
    assert len(out["study"]["runs"]) == 4
    assert out["aids"]["novelty"]["cells"]["b-far"]["re-ppo"]["verdict"] in ("holds", "reversed", "undecided")
    assert [r["seed"] for r in out["aids"]["novelty"]["runs"]] == [1]
    # One seed per cell: every cell is listed as missing seeds, and no claim is decided.
    nov = out["novelty_study"]
    assert "RE-PPO on `b-far`" in nov["missing"] and len(nov["missing"]) == 28
    assert nov["cells"]["b-far"]["re-ppo"]["seeds"] == [1]
    assert all(not v["holds"] and not v["reversed"] for v in nov["verdict"].values())
    # The annealed bonus's section (here the chunk against itself): one seed, no decision.
    assert "## The novelty bonus annealed" in text and "no decision" in text
    assert out["novelty_anneal"]["kept"] == {}


def test_parts_not_run_yet_are_said_to_be_missing(tmp_path):
    md, js = str(tmp_path / "S.md"), str(tmp_path / "S.json")
    none = str(tmp_path / "none")
    assert strong.main(["--study", none, "--space", none, "--novelty-study", none, "--anneal", none, "--md", md, "--json", js, "--notes", "none"]) == 0
    text = open(md).read()
    assert "not run yet" in text.lower() and "## Free altitude" in text
    assert "Not run yet (`reppo study --recipe strong-novelty`" in text
    assert "Not run yet (`reppo study --recipe recipes/aids/strong-novelty-anneal.toml" in text


def test_the_free_altitude_runs_follow_their_design_and_skip_what_is_done(tmp_path):
    if not os.path.exists(BIN):
        pytest.skip("the reppo binary is not built")
    names = {f"{a}-{w}-s{s}" for a, w, s in space.runs()}
    assert len(names) == 3 * (2 + 2 + 1 + 1 + 1)
    assert space.runs()[0][0].startswith("re-ppo")
    only = "re-ppo-asnp-b3d-s1,ppo-city3d-s2"
    args = ["run", "--bin", BIN, "--work", str(tmp_path / "w"), "--out", str(tmp_path / "o"), "--only", only, "--steps", "2048", "--episodes", "2", "--commit", "abc"]
    assert space.main(args) == 0
    rec = json.load(open(tmp_path / "o" / "re-ppo-asnp-b3d-s1.json"))
    assert rec["mean"]["episodes"] == 2 and rec["sampled"]["episodes"] == 2 and rec["eval_seed"] == 1001
    assert 'set = "ASNP"' in rec["config"] and "progress_gamma = 0.95" in rec["config"]
    assert rec["commit"] == "abc"
    md, js = str(tmp_path / "S.md"), str(tmp_path / "S.json")
    assert strong.main(["--study", str(tmp_path / "none"), "--space", str(tmp_path / "o"), "--md", md, "--json", js, "--notes", "none"]) == 0
    text = open(md).read()
    assert "| re-ppo-asnp | `b3d` | 1 |" in text and "`city3d` >= 0.5" in text
    assert "Not run yet (19 of the design's runs)" in text and "`re-ppo-b3d-s1`" in text
    before = (tmp_path / "o" / "ppo-city3d-s2.json").read_bytes()
    assert space.main(args) == 0
    assert (tmp_path / "o" / "ppo-city3d-s2.json").read_bytes() == before


def test_a_curriculum_arm_trains_its_stages_in_order_each_from_the_last(tmp_path):
    if not os.path.exists(BIN):
        pytest.skip("the reppo binary is not built")
    stages = space.DESIGN["arms"]["re-ppo-plane"]["stages"]
    assert sum(st["steps"] for st in stages) == 1_500_000, "the recipe's budget, split"
    args = ["run", "--bin", BIN, "--work", str(tmp_path / "w"), "--out", str(tmp_path / "o"), "--only", "re-ppo-plane-b3d-s2", "--steps", "6144", "--episodes", "2"]
    assert space.main(args) == 0
    rec = json.load(open(tmp_path / "o" / "re-ppo-plane-b3d-s2.json"))
    assert [st["mean"]["episodes"] for st in rec["stages"]] == [2, 2, 2]
    first, second, last = (st["config"] for st in rec["stages"])
    assert "init_from" not in first and "target_max_altitude = 3.0" in first
    assert f'init_from = "{tmp_path / "w" / "re-ppo-plane-b3d-s2-stage1"}"' in second
    assert "target_max_altitude = 6.0" in second
    assert f'init_from = "{tmp_path / "w" / "re-ppo-plane-b3d-s2-stage2"}"' in last
    assert "target_max_altitude = 12.0" in last and last == rec["config"]
    from bench.space.envelope import with_space

    with pytest.raises(ValueError, match="no_such"):
        with_space(first, {"no_such": 1.0})
