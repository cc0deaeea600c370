"""Writes crates/nn/tests/data/torch_golden.json: a small re-ppo model's weights, a sequence
batch with episode starts, the outputs, the gradients of a fixed scalar loss and the
parameters after 3 Adam steps, all in float64. Run by hand (`pip install torch numpy`); the
Rust test `crates/nn/tests/torch_golden.rs` only reads the JSON.

    python -m bench.pytorch.golden [NAME ...]   # only these goldens (default: every one)
"""
import json
import os

import torch

from bench.common import repo_path

from .model import ActorCritic

torch.set_default_dtype(torch.float64)
torch.manual_seed(1234)

BASE = {
    "ray_dim": 5,
    "state_dim": 3,
    "action_dim": 2,
    "actor": [4, 4],
    "critic": [4, 3],
    "init_log_std": 0.0,
}
#: One golden file per body configuration; tests/torch_golden.rs requires one for every
#: built-in body kind.
BODIES = {
    "omi": {"kind": "omi", "perception": [6, 4], "state": [5, 3], "gru": 5},
    "omi-attention": {
        "kind": "omi",
        "perception": [6, 4],
        "state": [5, 4],
        "gru": 5,
        "fusion": "attention",
        "attention_width": 3,
    },
    "mlp": {"kind": "mlp", "hidden": [6, 5]},
    # OMI's `map` option: the last 4 of 7 state entries are a map window with its own MLP.
    "omi-map": {"kind": "omi", "perception": [6, 4], "state": [5, 3], "gru": 5, "map": [5, 2]},
}
#: Configuration fields a golden sets beyond BASE.
EXTRA = {"omi-map": {"state_dim": 3 + 4, "map_dim": 4}}
T, B, LR, STEPS = 4, 3, 0.01, 3


def flat(x):
    return [float(v) for v in x.detach().reshape(-1).tolist()]


def golden(name, body):
    torch.manual_seed(1234)
    CFG = dict(BASE, body=body, **EXTRA.get(name, {}))
    net = ActorCritic(CFG)
    with torch.no_grad():
        for p in net.parameters():  # everything non-trivial, biases included
            p.copy_(torch.randn_like(p) * 0.5)
    obs_dim = CFG["ray_dim"] + CFG["state_dim"]
    H = CFG["body"].get("gru", 0)
    obs = torch.randn(T, B, obs_dim)
    h0 = torch.randn(B, H) * 0.5
    starts = torch.zeros(T, B)
    starts[1, 2] = 1.0
    starts[2, 0] = 1.0
    c1 = torch.randn(T, B, CFG["action_dim"])
    c2 = torch.randn(T, B)
    c3 = torch.randn(CFG["action_dim"])

    def loss_fn():
        means, values, h_t = net.forward_seq(obs, h0, starts)
        return (c1 * means).sum() + (c2 * values).sum() + (c3 * net.log_std).sum(), means, values, h_t

    init_params = {k: flat(v) for k, v in net.state_dict().items()}
    loss, means, values, h_t = loss_fn()
    net.zero_grad()
    loss.backward()
    grads = {k: flat(p.grad) for k, p in net.named_parameters()}

    opt = torch.optim.Adam(net.parameters(), lr=LR)
    for _ in range(STEPS):
        opt.zero_grad()
        loss_fn()[0].backward()
        opt.step()
    adam_params = {k: flat(v) for k, v in net.state_dict().items()}

    out = {
        "torch_version": torch.__version__,
        "config": CFG,
        "t": T,
        "b": B,
        "obs": flat(obs),
        "h0": flat(h0),
        "starts": flat(starts),
        "c1": flat(c1),
        "c2": flat(c2),
        "c3": flat(c3),
        "params": init_params,
        "loss": float(loss.detach()),
        "means": flat(means),
        "values": flat(values),
        "final_hidden": flat(h_t) if h_t is not None else [],
        "grads": grads,
        "adam": {"lr": LR, "steps": STEPS, "params": adam_params},
    }
    path = repo_path("crates", "nn", "tests", "data", f"torch_golden_{name}.json")
    with open(path, "w") as f:
        json.dump(out, f)
        f.write("\n")
    print("wrote", os.path.normpath(path))


def main():
    import sys

    for name in sys.argv[1:] or BODIES:
        golden(name, BODIES[name])


if __name__ == "__main__":
    main()
