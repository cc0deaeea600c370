"""The Rust policy and the PyTorch module built from the same checkpoint agree.

Skipped unless torch is importable (CI does not install it). Set
REPPO_TEST_CHECKPOINT to also check a trained checkpoint (e.g. from `reppo train`).
"""

import os

import numpy as np
import pytest

torch = pytest.importorskip("torch")

import reppo  # noqa: E402
from reppo.torch_policy import load_torch_policy  # noqa: E402


def _checkpoints(tmp_path):
    out = []
    for method in ("re-ppo", "omi-ppo", "ppo", "drpar-ppo", "re-ppo-attn"):
        p = tmp_path / f"{method}.safetensors"
        reppo.write_init_checkpoint(p, method=method, seed=11)
        out.append(p)
    # Free altitude: 186 numbers in, 3 actions out.
    for method in ("re-ppo", "ppo"):
        p = tmp_path / f"{method}-b3d.safetensors"
        reppo.write_init_checkpoint(p, method=method, seed=11, scenario="b3d")
        out.append(p)
    # The critic's own copy of the body (tensors `critic_body.*`, its state after the actor's).
    for method in ("re-ppo", "drpar-ppo"):
        p = tmp_path / f"{method}-separate-critic.safetensors"
        reppo.write_init_checkpoint(p, method=method, seed=11, separate_critic=True)
        out.append(p)
    # The map observation (`[map]`): its window read with the state, 4 + 4 * 25 numbers
    # after the rays (a short trained run's checkpoint: the init writer has no map).
    for method in ("re-ppo", "drpar-ppo"):
        run = tmp_path / f"{method}-map"
        reppo.train(
            config={"sim": {"map": {"window": 5, "cell": 2.0}},
                    "ppo": {"num_envs": 4, "num_steps": 32, "seqs_per_minibatch": 4, "update_epochs": 1}},
            scenario="b", method=method, steps=256, out=str(run), eval_episodes=1,
        )
        out.append(run / "checkpoints" / "latest.safetensors")
    if os.environ.get("REPPO_TEST_CHECKPOINT"):
        out.append(os.environ["REPPO_TEST_CHECKPOINT"])
    return out


def test_rust_and_torch_policies_agree(tmp_path, map_body_run):
    torch.set_default_dtype(torch.float32)
    # And OMI's `map` option: the window through its own MLP beside the other inputs.
    for path in _checkpoints(tmp_path) + [map_body_run / "checkpoints" / "latest.safetensors"]:
        rust = reppo.Policy(path)
        model = load_torch_policy(path)
        env = reppo.UavVectorEnv(6, **rust.env_kwargs())
        obs, _ = env.reset(seed=5)
        h_r = np.zeros((6, rust.hidden_size), np.float32)
        h_t = model.initial_hidden(6)
        rng = np.random.default_rng(0)
        worst = 0.0
        for t in range(40):
            mean_r, value_r, h_r = rust.act(obs, h_r)
            with torch.no_grad():
                mean_t, value_t, h_t = model.step(torch.from_numpy(obs), h_t)
            for a, b in ((mean_r, mean_t), (value_r, value_t), (h_r, h_t)):
                b = b.numpy()
                np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-5, err_msg=f"{path} t={t}")
                if a.size:
                    worst = max(worst, float(np.max(np.abs(a - b))))
            act = np.clip(mean_r + 0.5 * rng.standard_normal(mean_r.shape), -1, 1)
            obs, *_ = env.step(act)
        np.testing.assert_allclose(rust.log_std, model.log_std.detach().numpy())
        print(f"{path}: max |rust - torch| = {worst:.2e}")
