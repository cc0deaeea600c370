"""The reppo actor-critic in PyTorch: the package's own twin (`reppo.torch_policy`),
loaded from its file so this folder's scripts run without the compiled package (the
module imports nothing of the package).

Shared by golden.py and bench_torch.py.
"""
import importlib.util

from bench.common import repo_path

_path = repo_path("crates", "python", "python", "reppo", "torch_policy.py")
_spec = importlib.util.spec_from_file_location("reppo_torch_policy", _path)
_mod = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_mod)

ActorCritic = _mod.ActorCritic
mlp = _mod._mlp
