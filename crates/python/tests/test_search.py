"""The recipe search (reppo.search): every draw of the committed space is a valid run, the
validation episodes are not the test episodes, and a tiny search runs end to end on a
local Ray (trials, selection on validation, test runs, report), resuming without redoing
anything."""

import copy
import json
import random

import pytest

from reppo import _reppo
from reppo import search


def draws(method, n, seed=0):
    rng = random.Random(seed)
    for _ in range(n):
        sample = {}
        for k, v in search.SEARCH["space"].items():
            if isinstance(v, dict):
                lo, hi = v["loguniform"]
                sample[k] = lo * (hi / lo) ** rng.random()
            else:
                sample[k] = rng.choice(v)
        yield sample


@pytest.mark.parametrize("method", search.SEARCH["methods"])
def test_every_draw_of_the_space_is_a_valid_training_config(method):
    for sample in draws(method, 40):
        cfg = search.trial_config(method, sample)
        toml_text, _ = _reppo.resolve_train_config(cfg)  # validates, naming any bad field
        resolved = json.loads(_reppo.train_config_json(toml_text))
        ppo = resolved["ppo"]
        assert resolved["method"] == method
        assert resolved["total_steps"] == search.SEARCH["budget_steps"]
        assert resolved["seed"] == search.SEARCH["tuning_seed"]
        assert resolved["sim"]["spawn"]["min_distance"] == 25.0
        assert [ppo["num_envs"], ppo["num_steps"]] == list(sample["rollout"])
        assert ppo["gamma"] == sample["gamma"] and ppo["ent_coef"] == sample["ent_coef"]
        steps = ppo["seq_len"] * ppo["seqs_per_minibatch"]
        assert steps == sample["minibatch_steps"], (steps, sample)
        if method in search.RECURRENT:
            assert ppo["seq_len"] == sample["seq_len"]
            assert resolved["net"].get("separate_critic", False) == sample["separate_critic"]
        else:
            assert ppo["seq_len"] == 1


def test_the_validation_episodes_are_not_the_test_episodes():
    val = search.SEARCH["validation"]
    test = search.SEARCH["test"]
    v = set(_reppo.eval_episode_seeds(val["eval_seed"], val["episodes"]))
    for s in test["seeds"]:
        t = set(_reppo.eval_episode_seeds(test["eval_seed_offset"] + s, test["episodes"]))
        assert not v & t, s
    # the test episodes are the grids' held-out episodes of each seed (PARITY.md's too)
    for s in test["seeds"]:
        assert test["eval_seed_offset"] + s == _reppo.held_out_eval_seed(s)
    # nor the training seeds' own episodes: the tuning seed is not a test seed
    assert search.SEARCH["tuning_seed"] not in test["seeds"]


def test_an_unknown_method_is_refused_naming_it():
    with pytest.raises(ValueError, match="omi-ppo"):
        search.trial_config("omi-ppo", next(draws("ppo", 1)))


def tiny_design():
    d = copy.deepcopy(search.SEARCH)
    d.update(budget_steps=4096, trials_per_method=2)
    d["asha"] = {"grace_steps": 2048, "reduction_factor": 2}
    d["validation"] = {"eval_seed": 7101, "episodes": 3, "action": "mean"}
    d["test"] = {"seeds": [1], "eval_seed_offset": 1000, "episodes": 3}
    # small rollouts so that a trial makes more than one update
    d["space"] = dict(d["space"], rollout=[[8, 128], [4, 256]], minibatch_steps=[256])
    return d


def test_a_tiny_search_runs_selects_tests_reports_and_resumes(tmp_path):
    ray = pytest.importorskip("ray")
    design = tiny_design()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert search.run("ppo", tmp_path, search=design) == 0
        rows = search.trials_of(tmp_path / "results", "ppo")
        assert len(rows) == 2, rows
        for r in rows:
            assert set(r["sample"]) == set(design["space"]), r
        done = [r for r in rows if r["ran_to_end"]]
        assert done, rows
        best = search.select(rows)
        assert best["validation_success"] == max(r["validation_success"] for r in done)
        # A rerun continues the finished experiment: no trial is run again.
        before = {p.name: p.read_bytes() for p in (tmp_path / "results").iterdir()}
        assert search.run("ppo", tmp_path, search=design) == 0
        after = {p.name: p.read_bytes() for p in (tmp_path / "results").iterdir()}
        assert after == before
    finally:
        ray.shutdown()
    assert search.test("ppo", tmp_path, search=design) == 0
    t = json.loads((tmp_path / "results" / "test-ppo-s1.json").read_text())
    assert t["trial_id"] == best["trial_id"] and t["eval_seed"] == 1001
    assert len(t["mean_outcomes"]) == 3 and len(t["sampled_outcomes"]) == 3
    assert t["mean"]["success_rate"] == t["mean_outcomes"].count("success") / 3
    # The test run trained the selected draw, on the test seed.
    cfg = json.loads(_reppo.run_summary(str(tmp_path / "test-runs" / "ppo-s1")))["config"]
    assert cfg["seed"] == 1 and cfg["ppo"]["gamma"] == best["sample"]["gamma"]
    # A second test call skips the finished run.
    mtime = (tmp_path / "results" / "test-ppo-s1.json").stat().st_mtime_ns
    assert search.test("ppo", tmp_path, search=design) == 0
    assert (tmp_path / "results" / "test-ppo-s1.json").stat().st_mtime_ns == mtime
    md = tmp_path / "SEARCH.md"
    search.write_report(tmp_path, md)
    text = md.read_text()
    assert "(selected)" in text and "Test (1 seeds" in text
    # The selection as a recipe file: `--recipe FILE` trains exactly the selected settings.
    recipe = tmp_path / "strong.toml"
    recipe.write_text(search.recipe_text("ppo", tmp_path, design))
    toml_text, _ = _reppo.resolve_train_config(None, scenario="b", recipe=str(recipe))
    got = json.loads(_reppo.train_config_json(toml_text))
    want = json.loads(_reppo.train_config_json(_reppo.resolve_train_config(
        search.trial_config("ppo", best["sample"], design))[0]))
    for k in ("method", "net", "ppo", "total_steps"):
        assert got[k] == want[k], k
    everything = json.loads(md.with_suffix(".json").read_text())
    assert len(everything["methods"]["ppo"]["trials"]) == 2
    assert everything["methods"]["ppo"]["test"][0]["seed"] == 1


def test_test_before_any_trial_says_what_to_run(tmp_path, capsys):
    assert search.test("ppo", tmp_path) == 2
    assert "run the search first" in capsys.readouterr().err
