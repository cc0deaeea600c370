"""`reppo.train` and `reppo.Run`: the CLI's trainer from Python."""

import hashlib
import os
import signal
import subprocess
import threading

import pytest

import reppo

BIN = os.environ.get("REPPO_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "..", "target", "release", "reppo"))
# 16 updates of 16 envs x 16 steps: many updates, seconds of training.
SMALL = {"ppo": {"num_steps": 16}}


def sha(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def cli(*args):
    if not os.path.exists(BIN):
        pytest.skip(f"no reppo binary at {BIN} (set REPPO_BIN)")
    o = subprocess.run([BIN, *args], capture_output=True, text=True)
    assert o.returncode == 0, o.stderr
    return o


def test_a_4096_step_run_gives_the_cli_checkpoint_and_the_callback_sees_every_update(tmp_path):
    seen = []
    run = reppo.train(
        scenario="b", method="re-ppo", steps=4096, seed=7, threads=1, out=tmp_path / "py",
        eval_episodes=4, callback=lambda m: seen.append(m), progress=False,
    )
    cli("train", "--scenario", "b", "--method", "re-ppo", "--steps", "4096", "--seed", "7",
        "--eval-episodes", "4", "--threads", "2", "--quiet", "--out", str(tmp_path / "cli"))
    for f in ["checkpoints/latest.safetensors", "config.toml", "episodes.csv", "eval.json"]:
        assert sha(tmp_path / "py" / f) == sha(tmp_path / "cli" / f), f
    assert [m["update"] for m in seen] == [1, 2]
    assert [m["global_step"] for m in seen] == [r["global_step"] for r in run.metrics]
    assert {"losses/policy_loss", "charts/SPS", "recent_success", "recent_return"} <= set(seen[0])
    assert run.finished and run.global_step == 4096 and run.path == tmp_path / "py"
    assert run.eval["episodes"] == 4
    again = run.evaluate(episodes=4)
    assert again["success_rate"] == run.eval["success_rate"], "evaluate() repeats eval.json"
    assert run.evaluate(episodes=4, stochastic=True)["stochastic"] is True
    assert run.policy().method == "re-ppo"
    assert reppo.Run(tmp_path / "cli").config == run.config


def test_a_callback_returning_false_stops_with_a_checkpoint_and_resume_finishes_identically(tmp_path):
    full = reppo.train(scenario="a", steps=4096, seed=2, config=SMALL, out=tmp_path / "full",
                       eval_episodes=0, progress=False)
    stopped = reppo.train(scenario="a", steps=4096, seed=2, config=SMALL, out=tmp_path / "part",
                          eval_episodes=0, progress=False, callback=lambda m: m["update"] < 5)
    assert not stopped.finished and stopped.global_step == 5 * 16 * 16
    # A stop from Python ends like one from the command line: reppo train --resume continues.
    seen = []
    done = reppo.Run.resume(tmp_path / "part", callback=lambda m: seen.append(m["update"]), progress=False)
    assert done.finished and seen == list(range(6, 17))
    assert sha(done.checkpoint) == sha(full.checkpoint)


def test_ctrl_c_stops_after_an_update_with_a_checkpoint_and_resumes_identically(tmp_path):
    # Python's own Ctrl-C handler: Ray Tune leaves its own installed after Tuner.fit()
    # (ray/tune/tune.py, _setup_signal_catching), and test_ray.py runs first.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    full = reppo.train(scenario="a", steps=4096, seed=5, config=SMALL, out=tmp_path / "full",
                       eval_episodes=0, progress=False)

    def interrupt_soon(m):
        if m["update"] == 3:
            # Delivered while the next update runs in Rust with the GIL released.
            threading.Timer(0.01, os.kill, (os.getpid(), signal.SIGINT)).start()

    try:
        with pytest.raises(KeyboardInterrupt):
            reppo.train(scenario="a", steps=4096, seed=5, config=SMALL, out=tmp_path / "part",
                        eval_episodes=0, progress=False, callback=interrupt_soon)
    finally:
        signal.signal(signal.SIGINT, previous)
    part = reppo.Run(tmp_path / "part")
    assert 3 * 256 <= part.global_step < 4096
    # The checkpoint was written at the update the interrupt followed: nothing is lost.
    cli("eval", "--run", str(tmp_path / "part"), "--episodes", "1", "--out", str(tmp_path / "e.json"))
    done = reppo.Run.resume(tmp_path / "part", progress=False)
    assert sha(done.checkpoint) == sha(full.checkpoint)


@pytest.mark.parametrize(
    "kwargs, exc, needle",
    [
        ({"config": {"ppo": {"learning_rat": 1e-3}}}, ValueError, "learning_rat"),
        ({"config": {"bogus": 1}}, ValueError, "bogus"),
        ({"config": {"ppo": {"learning_rate": "fast"}}}, ValueError, "learning_rate"),
        ({"config": {"ppo": {"learning_rate": -1.0}}}, ValueError, "ppo.learning_rate"),
        ({"steps": 0}, ValueError, "`steps`"),
        ({"scenario": "z"}, ValueError, "`scenario`"),
        ({"method": "sac"}, ValueError, "`method`"),
        ({"rewards": "XYZ"}, ValueError, "`rewards`"),
        ({"config": 3}, TypeError, "config"),
        ({"config": "/no/such/file.toml"}, FileNotFoundError, "/no/such/file.toml"),
    ],
)
def test_bad_keys_and_values_raise_naming_them(tmp_path, kwargs, exc, needle):
    with pytest.raises(exc) as e:
        reppo.train(out=tmp_path / "r", progress=False, **kwargs)
    assert needle in str(e.value)
    assert not (tmp_path / "r").exists(), "nothing is written"


def test_a_config_file_is_read_and_errors_name_it(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("total_steps = 2048\n[ppo]\nnum_steps = 16\nnum_envs = 8\n")
    run = reppo.train(config=f, seed=1, out=tmp_path / "r", eval_episodes=0, progress=False)
    assert run.config["ppo"]["num_envs"] == 8 and run.planned_steps == 2048
    f.write_text("[ppo]\nnum_envz = 8\n")
    with pytest.raises(ValueError) as e:
        reppo.train(config=f, out=tmp_path / "r2", progress=False)
    assert str(f) in str(e.value) and "num_envz" in str(e.value)


def test_an_existing_run_folder_is_never_overwritten(tmp_path):
    reppo.train(scenario="a", steps=256, config=SMALL, out=tmp_path / "r", eval_episodes=0, progress=False)
    before = sha(tmp_path / "r" / "checkpoints" / "latest.safetensors")
    with pytest.raises(FileExistsError, match=r"reppo\.Run\.resume"):
        reppo.train(scenario="a", steps=256, config=SMALL, out=tmp_path / "r", progress=False)
    assert sha(tmp_path / "r" / "checkpoints" / "latest.safetensors") == before
    with pytest.raises(OSError):
        reppo.Run(tmp_path / "nothing")


@pytest.mark.parametrize("recipe", ["sb3", "strong"])
def test_a_recipe_run_from_python_is_the_cli_recipe_run(tmp_path, recipe):
    """Issue 21: `reppo.train(recipe=...)` is `reppo train --recipe ...`: the same config
    and the same checkpoint bytes (the parity recipe, and the searched one for RE-PPO)."""
    run = reppo.train(
        scenario="b", recipe=recipe, steps=4096, seed=3, threads=1, out=tmp_path / "py",
        eval_episodes=2, progress=False,
    )
    if recipe == "sb3":
        assert run.config["ppo"]["gamma"] == 0.99 and run.config["net"]["body"]["hidden"] == []
    else:
        assert run.config["method"] == "re-ppo" and run.config["net"]["separate_critic"] is True
    cli("train", "--scenario", "b", "--recipe", recipe, "--steps", "4096", "--seed", "3",
        "--eval-episodes", "2", "--quiet", "--out", str(tmp_path / "cli"))
    for f in ["checkpoints/latest.safetensors", "config.toml", "eval.json"]:
        assert sha(tmp_path / "py" / f) == sha(tmp_path / "cli" / f), f
    with pytest.raises(ValueError, match="recipe"):
        reppo.train(scenario="b", recipe="strongest", out=tmp_path / "bad", progress=False)


def test_eval_episode_seeds_are_the_evaluations_episodes(tmp_path):
    """`_reppo.eval_episode_seeds` gives exactly the episodes `eval.json` flies, so another
    learner can be scored on the same held-out episodes."""
    from reppo import _reppo

    run = reppo.train(scenario="a", method="ppo", steps=1024, seed=2, threads=1,
                      out=tmp_path / "r", eval_episodes=5, config=SMALL, progress=False)
    seeds = [int(r["seed"]) for r in run.eval["results"]]
    assert seeds == _reppo.eval_episode_seeds(int(run.config["eval_seed"]), 5)
    assert all(s >= 2**63 for s in seeds)
