"""Ray: the sweep's tasks (same results as the CLI, a killed worker resumes) and the Tune
Trainable (trials that save and restore). Skipped where ray is not installed."""

import hashlib
import json
import os
import signal
import subprocess
import threading
import time

import pytest

ray = pytest.importorskip("ray")
from ray import tune  # noqa: E402

import reppo  # noqa: E402
import reppo.sweep  # noqa: E402
from reppo import _reppo  # noqa: E402
from reppo.ray import Trainable, resolve  # noqa: E402

BIN = os.environ.get("REPPO_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "..", "target", "release", "reppo"))
TINY = ["--scale", "0.005", "--eval-episodes", "3", "--seeds", "1", "--num-steps", "32"]


def sha(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_the_sweep_gives_the_cli_results_for_the_same_grid(local_ray, tmp_path):
    if not os.path.exists(BIN):
        pytest.skip(f"no reppo binary at {BIN} (set REPPO_BIN)")
    o = subprocess.run([BIN, "reproduce", *TINY, "--jobs", "2", "--out", str(tmp_path / "cli")],
                       capture_output=True, text=True)
    assert o.returncode == 0, o.stderr
    assert reppo.sweep.main(["reproduce", *TINY, "--out", str(tmp_path / "ray")]) == 0
    cli, swept = tmp_path / "cli", tmp_path / "ray"
    a, b = (json.loads((d / "results.json").read_text()) for d in (cli, swept))
    # Every number is the same; only the provenance (command, wall and compute time) differs.
    for r in (a, b):
        assert set(r.pop("info")) >= {"command", "wall_seconds"}
    assert a == b
    assert (cli / "reproduce.toml").read_bytes() == (swept / "reproduce.toml").read_bytes()
    for f in ["REPORT.md", "figure7.png", "figure12.png"]:
        assert (swept / f).exists(), f
    assert "python -m reppo.sweep reproduce" in (swept / "REPORT.md").read_text()
    # Every run's weights are the CLI's.
    names = [n for n, _ in _reppo.grid_prepare("reproduce", json.dumps({"scale": 0.005, "eval_episodes": 3, "seeds": 1, "num_steps": 32}), str(swept))]
    for n in names:
        ck = f"runs/{n}/checkpoints/latest.safetensors"
        assert sha(cli / ck) == sha(swept / ck), n
    # A rerun skips every finished run; other settings in the same folder are refused.
    assert reppo.sweep.main(["reproduce", *TINY, "--out", str(swept)]) == 0
    assert reppo.sweep.main(["reproduce", "--scale", "0.01", "--out", str(swept)]) == 2


def lock_holder(run_dir):
    """The pid of the process holding the run folder's lock file open."""
    lock = os.path.realpath(os.path.join(run_dir, ".reppo.lock"))
    for pid in os.listdir("/proc"):
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                if os.path.realpath(f"/proc/{pid}/fd/{fd}") == lock:
                    return int(pid)
        except OSError:
            continue
    return None


def test_a_task_whose_worker_is_killed_is_retried_and_resumes_to_the_same_weights(local_ray, tmp_path):
    opts = json.dumps({"scale": 0.1, "seeds": 1, "eval_episodes": 2, "num_steps": 16})
    name = "re-ppo-b-ASN-s1"
    ref = tmp_path / "ref"
    _reppo.grid_prepare("reproduce", opts, str(ref))
    _reppo.grid_run("reproduce", opts, str(ref), name, 1)

    out = tmp_path / "swept"
    runs = [r for r in _reppo.grid_prepare("reproduce", opts, str(out)) if r[0] == name]
    errors = []
    t = threading.Thread(
        target=lambda: errors.extend([None]) if reppo.sweep.run_grid(
            ray, "reproduce", opts, str(out), runs, threads=1, max_retries=2, jobs=None, log=lambda _: None
        ) else None
    )
    t.start()
    run_dir = out / "runs" / name
    killed = None
    deadline = time.time() + 120
    while killed is None and time.time() < deadline:
        metrics = run_dir / "metrics.csv"
        # Past update 10: the checkpoint of update 10 is on disk, the run is mid-way.
        if metrics.exists() and len(metrics.read_text().splitlines()) > 13:
            pid = lock_holder(run_dir)
            if pid is not None:
                os.kill(pid, signal.SIGKILL)
                killed = pid
        time.sleep(0.01)
    t.join(timeout=300)
    assert killed is not None, "the run finished before it could be killed"
    assert not t.is_alive() and errors == [], "the sweep finished without an error"
    assert (run_dir / "DONE").exists()
    assert sha(run_dir / "checkpoints/latest.safetensors") == sha(ref / "runs" / name / "checkpoints/latest.safetensors")
    assert (run_dir / "eval.json").read_bytes() == (ref / "runs" / name / "eval.json").read_bytes()


TRIAL = {"scenario": "a", "steps": 2048, "eval_episodes": 2, "config": {"ppo": {"num_steps": 16}}, "updates_per_step": 2}


def test_a_trainable_saved_and_restored_ends_with_the_same_weights(local_ray, tmp_path):
    a = Trainable(config=dict(TRIAL, seed=4))
    for _ in range(2):
        a.train()
    saved = a.save(str(tmp_path / "ck"))
    b = Trainable(config=dict(TRIAL, seed=4))
    b.restore(saved)
    results = {}
    for name, t in (("a", a), ("b", b)):
        while True:
            r = t.train()
            if r["done"]:
                break
        results[name] = r
        results[name + "_ck"] = sha(os.path.join(t._dir, "checkpoints", "latest.safetensors"))
    assert results["a_ck"] == results["b_ck"]
    assert results["a"]["eval/success_rate"] == results["b"]["eval/success_rate"]
    assert results["b"]["global_step"] == 2048
    # PBT's exploit: another trial's checkpoint under a mutated learning rate continues
    # that run (same step) with the new rate; a mutated seed or world is refused.
    c = Trainable(config=dict(TRIAL, seed=4, config={"ppo": {"num_steps": 16, "learning_rate": 1e-3}}))
    c.restore(saved)
    assert c._trainer.global_step == 2 * 2 * 256
    assert c.train()["charts/learning_rate"] == 1e-3
    d = Trainable(config=dict(TRIAL, seed=5))
    with pytest.raises(ValueError, match="`seed`"):
        d.restore(saved)
    for t in (a, b, c, d):
        t.stop()


def test_a_tune_run_of_two_trials_checkpoints_and_reports(local_ray, tmp_path):
    tuner = tune.Tuner(
        Trainable,
        param_space=dict(TRIAL, seed=tune.grid_search([1, 2])),
        tune_config=tune.TuneConfig(metric="recent_success", mode="max"),
        run_config=tune.RunConfig(
            name="t", storage_path=str(tmp_path), verbose=0,
            checkpoint_config=tune.CheckpointConfig(checkpoint_frequency=1, checkpoint_at_end=True),
        ),
    )
    grid = tuner.fit()
    assert len(grid) == 2 and not grid.errors
    for r in grid:
        assert r.metrics["global_step"] == 2048 and "eval/success_rate" in r.metrics
        assert r.checkpoint is not None
        with r.checkpoint.as_directory() as d:
            assert reppo.Run(os.path.join(d, "run")).finished
    assert grid.get_best_result().config["seed"] in (1, 2)


def test_population_based_training_runs_its_exploit_steps(local_ray, tmp_path):
    from ray.tune.schedulers import PopulationBasedTraining

    pbt = PopulationBasedTraining(
        time_attr="training_iteration",
        perturbation_interval=2,
        hyperparam_mutations={"config": {"ppo": {"learning_rate": [1e-4, 3e-4, 1e-3]}}},
        quantile_fraction=0.5,
        synch=True,
    )
    space = dict(TRIAL, steps=2048, seed=3, updates_per_step=2)
    space["config"] = {"ppo": {"num_steps": 16, "learning_rate": tune.grid_search([1e-4, 1e-3])}}
    grid = tune.Tuner(
        Trainable,
        param_space=space,
        tune_config=tune.TuneConfig(metric="recent_return", mode="max", scheduler=pbt),
        run_config=tune.RunConfig(name="pbt", storage_path=str(tmp_path), verbose=0),
    ).fit()
    assert len(grid) == 2 and not grid.errors
    assert all(r.metrics["global_step"] == 2048 for r in grid)


def test_bad_trial_keys_raise_naming_them():
    with pytest.raises(TypeError, match="bogus"):
        resolve({"bogus": 1})
    with pytest.raises(ValueError, match="learning_rat"):
        resolve({"config": {"ppo": {"learning_rat": 1.0}}})
    with pytest.raises(ValueError, match="updates_per_step"):
        resolve({"updates_per_step": 0})


def test_the_sweeps_recipe_study_options_make_the_clis_grid(tmp_path):
    # Issue 21.4: the study under a recipe runs wider on a cluster with the same flags.
    a = reppo.sweep._parser().parse_args(
        ["study", "--out", str(tmp_path), "--recipe", "strong", "--rungs", "b-far,city", "--seeds", "1"]
    )
    opts = reppo.sweep._options(a)
    assert opts == {"recipe": "strong", "rungs": ["b-far", "city"], "seeds": 1}
    runs = _reppo.grid_prepare("study", json.dumps(opts), str(tmp_path))
    names = sorted(n for n, _ in runs)
    assert len(names) == 8, names
    assert "city/re-ppo-city-ASN-s1" in names and "b-far/ppo-b-ASN-s1" in names
