"""The re-ppo actor-critic in PyTorch, with module names matching reppo-nn's tensor table.

Shared by golden.py and bench_torch.py.
"""
import torch
import torch.nn as nn


def mlp(sizes, act, last_act=True):
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if last_act or i < len(sizes) - 2:
            layers.append(act())
    return nn.Sequential(*layers)


class ActorCritic(nn.Module):
    """OMI body: perception MLP on the rays, state MLP on the state, concat -> GRU; or the
    MLP body on the whole observation. Actor/critic heads with Tanh; state-independent log_std.
    """

    def __init__(self, cfg):
        super().__init__()
        self.cfg = cfg
        body = cfg["body"]
        self.omi = body["kind"] == "omi"
        if self.omi:
            self.perception = mlp([cfg["ray_dim"]] + body["perception"], nn.ReLU)
            self.state = mlp([cfg["state_dim"]] + body["state"], nn.ReLU)
            self.gru = nn.GRU(body["perception"][-1] + body["state"][-1], body["gru"])
            feat = body["gru"]
        else:
            self.mlp = mlp([cfg["ray_dim"] + cfg["state_dim"]] + body["hidden"], nn.ReLU)
            feat = body["hidden"][-1]
        self.actor = mlp([feat] + cfg["actor"] + [cfg["action_dim"]], nn.Tanh, last_act=False)
        self.critic = mlp([feat] + cfg["critic"] + [1], nn.Tanh, last_act=False)
        self.log_std = nn.Parameter(torch.full((cfg["action_dim"],), float(cfg["init_log_std"])))

    def forward_seq(self, obs, h0, starts):
        """obs [T, B, obs_dim], h0 [B, H], starts [T, B] -> means [T, B, A], values [T, B], h_T."""
        if not self.omi:
            f = self.mlp(obs)
            return self.actor(f), self.critic(f).squeeze(-1), None
        r = self.cfg["ray_dim"]
        feat = torch.cat([self.perception(obs[..., :r]), self.state(obs[..., r:])], dim=-1)
        h = h0.unsqueeze(0)
        outs = []
        for t in range(obs.shape[0]):
            h = h * (1.0 - starts[t]).view(1, -1, 1)  # the state entering a start step is zero
            out, h = self.gru(feat[t : t + 1], h)
            outs.append(out)
        hs = torch.cat(outs, dim=0)
        return self.actor(hs), self.critic(hs).squeeze(-1), h[0]
