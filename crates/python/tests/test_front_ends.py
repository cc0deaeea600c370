"""One rulebook for every front end: the same request gives the same training config
(byte for byte) and the same error from ``reppo train --print-config`` and from
``reppo.train_config`` (the resolver ``reppo.train`` runs), over a table of requests that
includes conflicting and invalid ones."""

import os
import subprocess
from pathlib import Path

import pytest

import reppo

BIN = os.environ.get("REPPO_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "..", "target", "release", "reppo"))
ROOT = Path(__file__).resolve().parents[3]
FOREST = ROOT / "examples" / "scenes" / "forest.toml"


def cli(args):
    if not os.path.exists(BIN):
        pytest.skip(f"no reppo binary at {BIN} (set REPPO_BIN)")
    return subprocess.run([BIN, "train", "--print-config", *args], capture_output=True, text=True, cwd=ROOT)


def flags(request):
    """The ``reppo train`` flags of a request given as ``reppo.train_config`` keywords."""
    out = []
    for key, value in request.items():
        out += [f"--{key.replace('_', '-')}", str(value)]
    return out


def files(tmp):
    """Config files of the table: one with its own world and learner settings, one that
    names a scene file relative to its folder, one with an unknown field."""
    (tmp / "scenes").mkdir()
    (tmp / "scenes" / "forest.toml").write_text(FOREST.read_text())
    (tmp / "own.toml").write_text(
        "total_steps = 8192\n[ppo]\ngamma = 0.97\n[sim]\nscenario = \"a\"\n[sim.sensor]\nrays = 9\n"
    )
    (tmp / "scene.toml").write_text("[sim]\nscenario = \"scene\"\n[sim.scene]\nfile = \"scenes/forest.toml\"\n")
    (tmp / "typo.toml").write_text("[ppo]\ngama = 0.9\n")
    (tmp / "nan.toml").write_text("total_steps = 0\n")
    return tmp


# (request as reppo.train_config keywords, None for a config, or the text both errors hold)
def table(tmp):
    return [
        ({}, None),
        ({"scenario": "city"}, None),
        ({"scenario": "CITY", "method": "ppo", "rewards": "as", "steps": 4096, "seed": 3}, None),
        ({"scene": FOREST}, None),
        ({"scenario": "Scene", "scene": FOREST}, None),
        ({"scenario": "b", "scene": FOREST}, "a scene sets the scenario to `scene`; give one of the two"),
        ({"scenario": "city", "scene": tmp / "missing.toml"}, "a scene sets the scenario to `scene`"),
        ({"scene": tmp / "missing.toml"}, "missing.toml"),
        ({"config": tmp / "own.toml"}, None),
        ({"config": tmp / "own.toml", "scenario": "b", "threads": 1, "eval_seed": 5, "eval_episodes": 7}, None),
        ({"config": tmp / "own.toml", "recipe": "sb3"}, None),
        ({"config": tmp / "scene.toml"}, None),
        ({"config": tmp / "own.toml", "scene": FOREST}, None),
        ({"recipe": "strong", "method": "re-ppo", "scenario": "b"}, None),
        ({"recipe": "recipes/strong-ppo.toml", "method": "ppo"}, None),
        ({"recipe": "strong", "precision": "bf16"}, None),
        ({"precision": "F32"}, None),
        ({"recipe": "strong", "init_from": "runs/a-b-run"}, None),
        ({"init_from": " "}, "must name a run folder or a checkpoint file"),
        ({"precision": "f16"}, "expected `f32` or `bf16`"),
        ({"scenario": "nowhere"}, "expected one of a, b, city, scene, b3d, city3d"),
        ({"method": "nope"}, "nope"),
        ({"rewards": "XYZ"}, "expected letters of A (avoidance)"),
        ({"steps": 0}, "must be in 1..=10000000000"),
        ({"recipe": "nope"}, "nope"),
        ({"config": tmp / "typo.toml"}, "unknown field `gama`"),
        ({"config": tmp / "nan.toml"}, "total_steps"),
        ({"config": tmp / "missing.toml"}, "cannot read config file"),
    ]


def test_the_cli_and_python_resolve_every_request_alike(tmp_path):
    tmp = files(tmp_path)
    for request, error in table(tmp):
        o = cli(flags(request))
        py_config = py_error = None
        try:
            cwd = os.getcwd()
            os.chdir(ROOT)  # the CLI resolves relative recipe paths from the same folder
            py_config, _ = reppo.train_config(**request)
        except (ValueError, TypeError, OSError) as e:
            py_error = str(e)
        finally:
            os.chdir(cwd)
        if error is None:
            assert o.returncode == 0, (request, o.stderr)
            assert py_error is None, (request, py_error)
            assert o.stdout == py_config, request
        else:
            assert o.returncode != 0 and py_error is not None, (request, o.stdout, py_config)
            assert error in o.stderr, (request, o.stderr)
            assert error in py_error, (request, py_error)


def test_a_request_naming_nothing_is_the_default_scenario_everywhere():
    assert reppo._reppo.DEFAULT_SCENARIO == "b"
    assert 'scenario = "b"' in reppo.train_config()[0]
    assert reppo.UavEnv().scenario == reppo._reppo.DEFAULT_SCENARIO
    o = cli([])
    assert o.returncode == 0 and 'scenario = "b"' in o.stdout


def test_the_env_resolves_its_world_by_the_front_ends_rule(tmp_path):
    """Issue 41 item 6: `reppo.UavEnv` makes its world with the CLI's function
    (`reppo_run::world`: the scenario parsed once and checked against the scene before the
    scene's file is read), so every request gives the env the `[sim]` of the training
    config `reppo train` resolves, and the same errors (from `reppo.Run.evaluate` too)."""
    import json

    from reppo import _reppo

    requests = [
        ({}, None),
        ({"scenario": "city"}, None),
        ({"scenario": "CiTy"}, None),
        ({"scenario": "b3d"}, None),
        ({"scenario": "Maze"}, None),
        ({"scene": FOREST}, None),
        ({"scenario": "Scene", "scene": FOREST}, None),
        ({"scenario": "b", "scene": FOREST}, "a scene sets the scenario to `scene`; give one of the two"),
        ({"scenario": "city", "scene": tmp_path / "missing.toml"}, "a scene sets the scenario to `scene`"),
        ({"scene": tmp_path / "missing.toml"}, "missing.toml"),
        ({"scenario": "nowhere"}, "expected one of a, b, city, scene, b3d, city3d"),
    ]
    ck = tmp_path / "init.safetensors"
    _reppo.write_init_checkpoint(ck, "ppo")
    for request, error in requests:
        if error is None:
            env = reppo.UavEnv(**request)
            toml_text, _ = reppo.train_config(**request)
            sim = json.loads(_reppo.train_config_json(toml_text))["sim"]
            assert env.config == sim, request
            continue
        for make in (
            lambda: reppo.UavEnv(**request),
            lambda: reppo.UavVectorEnv(2, **request),
            lambda: reppo.train_config(**request),
            lambda: _reppo.evaluate_checkpoint(
                ck, 1, 1, False, request.get("scenario"), None if "scene" not in request else str(request["scene"])
            ),
        ):
            with pytest.raises((ValueError, OSError)) as e:
                make()
            assert error in str(e.value), (request, str(e.value))
            # The message names the keyword (or the file it could not read).
            assert "`scenario`" in str(e.value) or "missing.toml" in str(e.value), (request, str(e.value))
