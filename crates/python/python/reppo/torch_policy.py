"""`reppo train` checkpoints as PyTorch modules (optional: needs ``torch``).

Checkpoint tensors are named exactly as this module's ``state_dict``, so loading is
``model.load_state_dict(tensors)``; the network shape comes from the checkpoint's
``net_config`` metadata. With the paper's network (method ``re-ppo``):

==============================  ============  ==========================================
safetensors name                shape         PyTorch module
==============================  ============  ==========================================
``perception.0.weight/.bias``   [128, 60]     ``perception = Sequential(Linear, ReLU,``
``perception.2.weight/.bias``   [64, 128]     ``Linear, ReLU)`` on ``obs[..., :60]``
``state.0.weight/.bias``        [128, 4]      ``state = Sequential(Linear, ReLU,``
``state.2.weight/.bias``        [64, 128]     ``Linear, ReLU)`` on ``obs[..., 60:]``
``gru.weight_ih_l0``            [384, 128]    ``gru = GRU(64 + 64, 128)`` on
``gru.weight_hh_l0``            [384, 128]    ``cat([perception, state], -1)``
``gru.bias_ih_l0/.bias_hh_l0``  [384]         (gate blocks r, z, n as PyTorch)
``actor.{0,2,4}.weight/.bias``  [64,128] ..   ``actor = Sequential(Linear, Tanh, Linear,``
                                [2, 64]       ``Tanh, Linear)``: the action mean
``critic.{0,2,4}.weight/.bias`` .. [1, 64]    same shape, one output: the value
``log_std``                     [2]           ``Parameter``: the Gaussian's log std
==============================  ============  ==========================================

``re-ppo-attn`` (OMI with ``"fusion": "attention"``) adds ``fusion.proj.weight/.bias``
([64, 64] / [64]) and ``fusion.score.weight`` ([1, 64]): the perception and state
features are stacked as two tokens, weighted by ``softmax(score(tanh(proj(tokens))))``
and concatenated again before the GRU.

Methods without OMI (``ppo``, ``drpar-ppo``) have ``mlp.{0,2}.weight/.bias``
(``Sequential(Linear, ReLU, Linear, ReLU)`` on the whole observation) instead of
perception/state/gru, and no hidden state. A network with ``separate_critic`` also has
the critic's own copy of the body under ``critic_body.`` (e.g.
``critic_body.gru.weight_ih_l0``); its state follows the actor's in ``h``. Training
checkpoints also hold
``adam.m.*``, ``adam.v.*`` and ``trainer.hidden``, which are ignored here.

The observation must use the method's mode (``relative`` for re-ppo and drpar-ppo,
``absolute`` for omi-ppo and ppo): pass ``obs_mode=policy.obs_mode`` to the env.

Example::

    model = load_torch_policy("runs/x/checkpoints/latest.safetensors")
    h = model.initial_hidden(1)
    mean, value, h = model.step(torch.as_tensor(obs)[None], h)
"""

from __future__ import annotations

import json
import os
import struct
from typing import Optional, Union

import numpy as np
import torch
import torch.nn as nn

__all__ = ["ActorCritic", "Body", "load_torch_policy", "read_safetensors"]


def read_safetensors(path: Union[str, "os.PathLike[str]"]) -> tuple[dict, dict]:
    """Reads a safetensors file without the ``safetensors`` package:
    ``(tensors as numpy arrays, metadata)``."""
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8 : 8 + n])
    meta = header.pop("__metadata__", {}) or {}
    base = 8 + n
    dtypes = {"F32": np.float32, "F64": np.float64, "I64": np.int64, "I32": np.int32}
    tensors = {}
    for name, t in header.items():
        lo, hi = t["data_offsets"]
        arr = np.frombuffer(data[base + lo : base + hi], dtype=dtypes[t["dtype"]])
        tensors[name] = arr.reshape(t["shape"]).copy()
    return tensors, meta


def _mlp(sizes: list, act: type, last_act: bool = True) -> nn.Sequential:
    layers: list = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if last_act or i < len(sizes) - 2:
            layers.append(act())
    return nn.Sequential(*layers)


class AttentionFusion(nn.Module):
    """Additive attention over feature tokens of one width (``reppo_nn::attention``):
    ``a = softmax(score(tanh(proj(tokens))))``, output ``a * tokens``, concatenated."""

    def __init__(self, width: int, attn: int) -> None:
        super().__init__()
        self.proj = nn.Linear(width, attn)
        self.score = nn.Linear(attn, 1, bias=False)

    def forward(self, *features: torch.Tensor) -> torch.Tensor:
        tokens = torch.stack(features, dim=-2)
        a = torch.softmax(self.score(torch.tanh(self.proj(tokens))).squeeze(-1), dim=-1)
        return (a.unsqueeze(-1) * tokens).flatten(-2)


class Body(nn.Module):
    """A reppo network body (``omi`` or ``mlp``) from a ``net_config``: what turns an
    observation into the features the heads read."""

    def __init__(self, cfg: dict) -> None:
        super().__init__()
        body = cfg["body"]
        self.omi = body["kind"] == "omi"
        self.ray_dim = int(cfg["ray_dim"])
        if self.omi:
            # OMI's `map` option: the map window (the state's last `map_dim` entries)
            # through its own MLP, its features after the state's.
            self.map_dim = int(cfg.get("map_dim", 0)) if body.get("map") else 0
            self.perception = _mlp([cfg["ray_dim"]] + body["perception"], nn.ReLU)
            self.state = _mlp([cfg["state_dim"] - self.map_dim] + body["state"], nn.ReLU)
            if self.map_dim:
                self.map = _mlp([self.map_dim] + body["map"], nn.ReLU)
            self.fused = body.get("fusion", "concat") == "attention"
            if self.fused:
                self.fusion = AttentionFusion(body["state"][-1], int(body.get("attention_width", 64)))
            map_out = body["map"][-1] if self.map_dim else 0
            self.gru = nn.GRU(body["perception"][-1] + body["state"][-1] + map_out, body["gru"])
            self.out_dim = int(body["gru"])
            self.hidden_size = int(body["gru"])
        else:
            self.mlp = _mlp([cfg["ray_dim"] + cfg["state_dim"]] + body["hidden"], nn.ReLU)
            # No hidden layer: the heads read the observation (separate networks).
            self.out_dim = body["hidden"][-1] if body["hidden"] else cfg["ray_dim"] + cfg["state_dim"]
            self.hidden_size = 0

    def _gru_input(self, obs: torch.Tensor) -> torch.Tensor:
        """The GRU input: perception and state features, concatenated (or fused)."""
        r = self.ray_dim
        if self.map_dim:
            m = obs.shape[-1] - self.map_dim
            parts = [self.perception(obs[..., :r]), self.state(obs[..., r:m]), self.map(obs[..., m:])]
            return torch.cat(parts, dim=-1)
        p, s = self.perception(obs[..., :r]), self.state(obs[..., r:])
        return self.fusion(p, s) if self.fused else torch.cat([p, s], dim=-1)

    def step(self, obs: torch.Tensor, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``obs [n, obs_dim]``, ``h [n, hidden]`` -> ``(features [n, out_dim], h')``."""
        if not self.omi:
            return self.mlp(obs), h
        out, h2 = self.gru(self._gru_input(obs)[None], h[None])
        return out[0], h2[0]

    def seq(
        self, obs: torch.Tensor, h0: torch.Tensor, starts: torch.Tensor
    ) -> tuple[torch.Tensor, Optional[torch.Tensor]]:
        """``obs [T, B, obs_dim]``, ``h0 [B, hidden]``, ``starts [T, B]`` ->
        ``(features [T, B, out_dim], h_T)`` (``None`` without a GRU)."""
        if not self.omi:
            return self.mlp(obs), None
        feat = self._gru_input(obs)
        h = h0.unsqueeze(0)
        outs = []
        for t in range(obs.shape[0]):
            h = h * (1.0 - starts[t]).view(1, -1, 1)
            out, h = self.gru(feat[t : t + 1], h)
            outs.append(out)
        return torch.cat(outs, dim=0), h[0]


class ActorCritic(nn.Module):
    """The reppo actor-critic (module names = checkpoint tensor names).

    ``cfg`` is the checkpoint's ``net_config``: ``ray_dim``, ``state_dim``,
    ``action_dim``, ``body`` (``{"kind": "omi", "perception", "state", "gru"}`` or
    ``{"kind": "mlp", "hidden"}``), ``actor``, ``critic``, ``init_log_std``, and
    ``separate_critic`` (the critic's own copy of the body, ``critic_body.*``, whose
    GRU state follows the actor's in ``h``).
    """

    def __init__(self, cfg: dict) -> None:
        super().__init__()
        self.cfg = cfg
        body = Body(cfg)
        # The actor's body's modules sit at the top level (``gru.weight_ih_l0``), as the
        # checkpoint names them; `_body` keeps them together without a name of its own.
        for name, module in body.named_children():
            self.add_module(name, module)
        object.__setattr__(self, "_body", body)
        self.critic_body = Body(cfg) if cfg.get("separate_critic") else None
        self.actor_hidden_size = body.hidden_size
        self.hidden_size = body.hidden_size + (self.critic_body.hidden_size if self.critic_body else 0)
        self.actor = _mlp([body.out_dim] + cfg["actor"] + [cfg["action_dim"]], nn.Tanh, last_act=False)
        critic_in = self.critic_body.out_dim if self.critic_body else body.out_dim
        self.critic = _mlp([critic_in] + cfg["critic"] + [1], nn.Tanh, last_act=False)
        self.log_std = nn.Parameter(
            torch.full((cfg["action_dim"],), float(cfg.get("init_log_std", 0.0)))
        )

    def initial_hidden(self, n: int) -> torch.Tensor:
        """Zero recurrent state for ``n`` envs (``[n, 0]`` without a GRU)."""
        return torch.zeros(n, self.hidden_size)

    def step(
        self, obs: torch.Tensor, h: Optional[torch.Tensor] = None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """One step: ``obs [n, obs_dim]``, ``h [n, hidden]`` -> ``(mean [n, A], value [n],
        h')``; as ``reppo.Policy.act``."""
        if h is None:
            h = self.initial_hidden(obs.shape[0])
        ha = self.actor_hidden_size
        fa, h_a = self._body.step(obs, h[:, :ha])
        if self.critic_body is None:
            return self.actor(fa), self.critic(fa).squeeze(-1), h_a
        fc, h_c = self.critic_body.step(obs, h[:, ha:])
        return self.actor(fa), self.critic(fc).squeeze(-1), torch.cat([h_a, h_c], dim=-1)

    def forward_seq(
        self, obs: torch.Tensor, h0: torch.Tensor, starts: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, Optional[torch.Tensor]]:
        """``obs [T, B, obs_dim]``, ``h0 [B, H]``, ``starts [T, B]`` (1 where an episode
        starts, zeroing the state) -> ``(means [T, B, A], values [T, B], h_T)``."""
        ha = self.actor_hidden_size
        fa, h_a = self._body.seq(obs, h0[:, :ha], starts)
        if self.critic_body is None:
            return self.actor(fa), self.critic(fa).squeeze(-1), h_a
        fc, h_c = self.critic_body.seq(obs, h0[:, ha:], starts)
        h_t = None if h_a is None else torch.cat([h_a, h_c], dim=-1)
        return self.actor(fa), self.critic(fc).squeeze(-1), h_t


def load_torch_policy(path: Union[str, "os.PathLike[str]"]) -> ActorCritic:
    """Builds an :class:`ActorCritic` from a checkpoint's ``net_config`` and loads its
    weights (strict: every network tensor must be present with its shape)."""
    tensors, meta = read_safetensors(path)
    if meta.get("format") != "reppo-checkpoint/1":
        raise ValueError(f"{path}: not a reppo checkpoint (format {meta.get('format')!r})")
    model = ActorCritic(json.loads(meta["net_config"]))
    names = set(model.state_dict())
    state = {k: torch.from_numpy(v) for k, v in tensors.items() if k in names}
    model.load_state_dict(state, strict=True)
    model.method = meta.get("method")  # type: ignore[attr-defined]
    return model.eval()
