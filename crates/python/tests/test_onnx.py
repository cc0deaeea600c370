"""ONNX export checked with the real consumer: onnxruntime runs the exported actor and
agrees with the Rust policy to 1e-5 over 1,000 random observations and GRU states, and
an episode flown by onnxruntime makes the same decisions as one flown by Rust."""

import numpy as np
import pytest

ort = pytest.importorskip("onnxruntime")
onnx = pytest.importorskip("onnx")

import reppo  # noqa: E402


def _session(tmp_path, method):
    ck = tmp_path / f"{method}.safetensors"
    reppo.write_init_checkpoint(ck, method=method, seed=5)
    out = tmp_path / f"{method}.onnx"
    reppo.export_onnx(ck, out)
    model = onnx.load(str(out))
    onnx.checker.check_model(model, full_check=True)
    meta = {p.key: p.value for p in model.metadata_props}
    assert meta["method"] == method and meta["obs_mode"] in ("relative", "absolute")
    assert model.opset_import[0].version == 17
    return ort.InferenceSession(str(out), providers=["CPUExecutionProvider"]), reppo.Policy(ck)


@pytest.mark.parametrize("method", ["re-ppo", "omi-ppo", "ppo", "re-ppo-attn"])
def test_onnxruntime_matches_the_rust_policy(tmp_path, method):
    sess, pol = _session(tmp_path, method)
    names = [i.name for i in sess.get_inputs()]
    rng = np.random.default_rng(0)
    n = 1000
    obs = rng.uniform(-1, 1, (n, pol.obs_dim)).astype(np.float32)
    feed = {"obs": obs}
    if pol.hidden_size:
        assert names == ["obs", "h"]
        h = rng.uniform(-1, 1, (n, pol.hidden_size)).astype(np.float32)
        feed["h"] = h
    else:
        assert names == ["obs"]
        h = None
    outs = dict(zip([o.name for o in sess.get_outputs()], sess.run(None, feed)))
    mean, _, h2 = pol.act(obs, h)
    np.testing.assert_allclose(outs["mean"], mean, atol=1e-5, rtol=0)
    np.testing.assert_allclose(outs["log_std"], pol.log_std, atol=1e-7)
    if pol.hidden_size:
        np.testing.assert_allclose(outs["h_out"], h2, atol=1e-5, rtol=0)


@pytest.mark.parametrize("method", ["re-ppo", "ppo"])
def test_an_episode_flown_by_onnxruntime_makes_the_same_decisions(tmp_path, method):
    sess, pol = _session(tmp_path, method)
    runs = []
    for engine in ("rust", "onnx"):
        env = reppo.UavEnv("b", obs_mode=pol.obs_mode)
        obs, _ = env.reset(seed=3)
        h = np.zeros((1, pol.hidden_size), np.float32)
        actions = []
        while True:
            if engine == "rust":
                a, _, h = pol.act(obs[None], h if pol.hidden_size else None)
            else:
                feed = {"obs": obs[None]}
                if pol.hidden_size:
                    feed["h"] = h
                out = dict(zip([o.name for o in sess.get_outputs()], sess.run(None, feed)))
                a = out["mean"]
                if pol.hidden_size:
                    h = out["h_out"]
            actions.append(a[0])
            obs, r, term, trunc, info = env.step(a[0])
            if term or trunc:
                break
        runs.append((np.array(actions), info["outcome"], info["steps"]))
    (a1, o1, n1), (a2, o2, n2) = runs
    assert (o1, n1) == (o2, n2)
    np.testing.assert_allclose(a1, a2, atol=1e-5)


def test_a_separate_critic_exports_the_actor_with_the_actors_state_only(tmp_path):
    ck = tmp_path / "sep.safetensors"
    reppo.write_init_checkpoint(ck, method="re-ppo", seed=5, separate_critic=True)
    out = tmp_path / "sep.onnx"
    reppo.export_onnx(ck, out)
    onnx.checker.check_model(onnx.load(str(out)), full_check=True)
    sess = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"])
    pol = reppo.Policy(ck)
    assert pol.hidden_size == 256  # the actor's GRU, then the critic's
    rng = np.random.default_rng(1)
    obs = rng.uniform(-1, 1, (50, pol.obs_dim)).astype(np.float32)
    h = rng.uniform(-1, 1, (50, 256)).astype(np.float32)
    outs = dict(zip([o.name for o in sess.get_outputs()], sess.run(None, {"obs": obs, "h": h[:, :128]})))
    mean, _, h2 = pol.act(obs, h)
    np.testing.assert_allclose(outs["mean"], mean, atol=1e-5, rtol=0)
    np.testing.assert_allclose(outs["h_out"], h2[:, :128], atol=1e-5, rtol=0)


def test_a_run_folder_exports_its_latest_checkpoint(tmp_path):
    ck = tmp_path / "run" / "checkpoints" / "latest.safetensors"
    ck.parent.mkdir(parents=True)
    reppo.write_init_checkpoint(ck, method="ppo", seed=2)
    reppo.export_onnx(tmp_path / "run", tmp_path / "from_run.onnx")
    reppo.export_onnx(ck, tmp_path / "from_file.onnx")
    assert (tmp_path / "from_run.onnx").read_bytes() == (tmp_path / "from_file.onnx").read_bytes()


def test_a_missing_checkpoint_names_the_file(tmp_path):
    with pytest.raises(OSError, match="nothing.safetensors"):
        reppo.export_onnx(tmp_path / "nothing.safetensors", tmp_path / "x.onnx")


def test_omi_with_its_own_map_mlp_exports_and_matches_the_rust_policy(tmp_path, map_body_run):
    # OMI's `map` option: the map window (the observation's tail) through its own MLP.
    run = map_body_run
    out = tmp_path / "map-body.onnx"
    reppo.export_onnx(run, out)
    onnx.checker.check_model(onnx.load(str(out)), full_check=True)
    sess = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"])
    pol = reppo.Policy(run / "checkpoints" / "latest.safetensors")
    assert pol.obs_dim == 60 + 4 + 4 * 25
    rng = np.random.default_rng(2)
    obs = rng.uniform(-1, 1, (200, pol.obs_dim)).astype(np.float32)
    h = rng.uniform(-1, 1, (200, pol.hidden_size)).astype(np.float32)
    outs = dict(zip([o.name for o in sess.get_outputs()], sess.run(None, {"obs": obs, "h": h})))
    mean, _, h2 = pol.act(obs, h)
    np.testing.assert_allclose(outs["mean"], mean, atol=1e-5, rtol=0)
    np.testing.assert_allclose(outs["h_out"], h2, atol=1e-5, rtol=0)
