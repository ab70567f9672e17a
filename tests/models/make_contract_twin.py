"""Writes the C++ test policy's twin (make_cpp_policy.cc) in Python: the
same contract, set by the Python helper (actioncache/contract.py) instead
of the C++ one, and the same analytic methods, so tests can check that
both helpers write the same attributes and that the server reads them
alike:
  key_source = state * 2                               (D = 3)
  velocity   = 2 * (state[0] - x) * (1 - tau)

Usage: python3 make_contract_twin.py OUT.pt
"""
import os
import sys
from typing import Dict

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "client", "python"))

from actioncache.contract import (ModelContract,  # noqa: E402
                                  set_contract_attributes)

# make_cpp_policy.cc's contract.
CPP_POLICY_CONTRACT = ModelContract(
    model_name="cpp-test-policy", action_horizon=3, action_dim=1,
    num_steps=4, time_convention="noise_at_0",
    observation_spec=[("state", "float32", [3])])


class ContractTwin(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.scale = torch.nn.Parameter(torch.full([1], 2.0),
                                        requires_grad=False)
        set_contract_attributes(self, CPP_POLICY_CONTRACT)

    @torch.jit.export
    def encode(self, obs: Dict[str, torch.Tensor],
               instruction: str) -> Dict[str, torch.Tensor]:
        state = obs["state"]
        return {"key_source": state * self.scale, "target": state[:, 0]}

    @torch.jit.export
    def velocity(self, x: torch.Tensor, tau: torch.Tensor,
                 cond: Dict[str, torch.Tensor]) -> torch.Tensor:
        t = cond["target"].view(-1, 1, 1)
        return self.scale * (t - x) * (1.0 - tau.view(-1, 1, 1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x


if __name__ == "__main__":
    torch.jit.save(torch.jit.script(ContractTwin()), sys.argv[1])
