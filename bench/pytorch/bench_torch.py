"""PyTorch reference for reppo-nn's benchmark, single-threaded, float32.

W1: one PPO minibatch of 32 sequences x 16 steps of the re-ppo net (forward through the GRU
step by step with episode-start masking, backward through time, grad clipping, Adam step).
W2: one inference step for 16 environments (no autograd). Prints JSON {w1_ms, w2_us}.

    python -m bench.pytorch.bench_torch
"""
import json
import time

import torch

from .model import ActorCritic

torch.set_num_threads(1)
CFG = {
    "ray_dim": 60,
    "state_dim": 4,
    "action_dim": 2,
    "body": {"kind": "omi", "perception": [128, 64], "state": [128, 64], "gru": 128},
    "actor": [64, 64],
    "critic": [64, 64],
    "init_log_std": 0.0,
}
T, B, ENVS = 16, 32, 16


def median_time(f, iters, warm):
    for _ in range(warm):
        f()
    ts = []
    for _ in range(iters):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    ts.sort()
    return ts[len(ts) // 2]


def main():
    torch.manual_seed(0)
    net = ActorCritic(CFG)
    opt = torch.optim.Adam(net.parameters(), lr=1e-4)
    obs = torch.rand(T, B, 64) * 2 - 1
    h0 = torch.rand(B, 128) * 2 - 1
    starts = torch.zeros(T, B)
    starts[5, 3] = 1.0
    d_mean = torch.rand(T, B, 2) * 2 - 1
    d_value = torch.rand(T, B) * 2 - 1

    def w1():
        means, values, _ = net.forward_seq(obs, h0, starts)
        loss = (d_mean * means).sum() + (d_value * values).sum() + 0.1 * net.log_std.sum()
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(net.parameters(), 0.5)
        opt.step()

    r = CFG["ray_dim"]
    o = torch.rand(ENVS, 64) * 2 - 1
    h = torch.zeros(1, ENVS, 128)

    def w2():
        nonlocal h
        with torch.no_grad():
            f = torch.cat([net.perception(o[:, :r]), net.state(o[:, r:])], dim=-1)
            out, h = net.gru(f.unsqueeze(0), h)
            net.actor(out[0])
            net.critic(out[0])

    w1_s = median_time(w1, 100, 10)
    w2_s = median_time(w2, 3000, 100)
    print(json.dumps({"w1_ms": w1_s * 1e3, "w2_us": w2_s * 1e6, "torch": torch.__version__, "threads": 1}))


if __name__ == "__main__":
    main()
