"""Writes a TorchScript policy authored in Python, to prove that a model
saved with torch.jit.save loads and serves unchanged.

The model is analytic so tests can check its numbers exactly:
  key_source = [state (4), camera pixels / 255 (first 60)]   -> D = 64
  cond       = {"key_source", "bias": sum(state) + len(instruction)}
  velocity   = -x + bias + tau                      (broadcast over H, A)

Usage: python3 make_python_policy.py OUT.pt
"""
import os
import sys
from typing import Dict

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "client", "python"))

from actioncache.contract import (ModelContract,  # noqa: E402
                                  set_contract_attributes)


class PythonPolicy(torch.nn.Module):
    def __init__(self):
        super().__init__()
        set_contract_attributes(self, ModelContract(
            model_name="python-test-policy", action_horizon=4, action_dim=2,
            num_steps=10, time_convention="noise_at_1",
            observation_spec=[("state", "float32", [4]),
                              ("camera", "uint8", [8, 8, 3])]))

    @torch.jit.export
    def encode(self, obs: Dict[str, torch.Tensor],
               instruction: str) -> Dict[str, torch.Tensor]:
        state = obs["state"]
        pixels = obs["camera"].reshape(state.shape[0], -1).float() / 255.0
        key_source = torch.cat([state, pixels[:, :60]], dim=1)
        bias = state.sum(dim=1) + float(len(instruction))
        return {"key_source": key_source, "bias": bias}

    @torch.jit.export
    def velocity(self, x: torch.Tensor, tau: torch.Tensor,
                 cond: Dict[str, torch.Tensor]) -> torch.Tensor:
        return -x + cond["bias"].view(-1, 1, 1) + tau.view(-1, 1, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x


if __name__ == "__main__":
    torch.jit.save(torch.jit.script(PythonPolicy()), sys.argv[1])
