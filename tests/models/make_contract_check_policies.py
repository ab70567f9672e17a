"""Writes two small TorchScript policies that break the model contract's
load-time checks, so tests can see the server refuse them:

  state_key_liar.pt  declares state_in_key, but its key_source is made
                     from the camera only
  kv_without_mask.pt returns a KV cache ("kv.0.k", "kv.0.v") with no
                     "prefix_pad_mask" beside it

and two whose answers go through an action map:

  scaled_actions.pt  output_action_dim 2 of A = 3, action_scale [2, -1],
                     action_offset [0.5, 10], velocity 0 (so x_N = noise)
  bad_action_map.pt  action_scale of 3 values for a robot width of 2

All read state float32 [4] and camera uint8 [8, 8, 3]; H = 4, A = 3.

Usage: python3 make_contract_check_policies.py OUT_DIR
"""
import os
import sys
from typing import Dict, List

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "client", "python"))

from actioncache.contract import (ModelContract,  # noqa: E402
                                  set_contract_attributes)

Tensor = torch.Tensor


class CheckPolicy(torch.nn.Module):
    state_in_key: bool
    with_mask: bool

    def __init__(self, name: str, with_mask: bool):
        super().__init__()
        set_contract_attributes(self, ModelContract(
            model_name=name, action_horizon=4, action_dim=3, num_steps=4,
            time_convention="noise_at_1",
            observation_spec=[("state", "float32", [4]),
                              ("camera", "uint8", [8, 8, 3])]))
        self.state_in_key = True
        self.with_mask = with_mask

    @torch.jit.export
    def encode(self, obs: Dict[str, Tensor],
               instruction: str) -> Dict[str, Tensor]:
        pixels = obs["camera"].float().flatten(1) / 255.0
        b = pixels.shape[0]
        kv = pixels.view(b, 1, 64, 3)
        out = {"key_source": pixels, "kv.0.k": kv, "kv.0.v": kv,
               "state": obs["state"]}
        if self.with_mask:
            out["prefix_pad_mask"] = torch.ones(b, 64, dtype=torch.bool)
        return out

    @torch.jit.export
    def velocity(self, x: Tensor, tau: Tensor,
                 cond: Dict[str, Tensor]) -> Tensor:
        return -x + cond["state"][:, None, :3]

    def forward(self, x: Tensor) -> Tensor:
        return x


class ScaledPolicy(CheckPolicy):
    output_action_dim: int
    action_scale: List[float]
    action_offset: List[float]

    def __init__(self, name: str, scale: List[float]):
        super().__init__(name, True)
        self.state_in_key = False
        self.output_action_dim = 2
        self.action_scale = scale
        self.action_offset = [0.5, 10.0]

    @torch.jit.export
    def velocity(self, x: Tensor, tau: Tensor,
                 cond: Dict[str, Tensor]) -> Tensor:
        return 0.0 * x


def main(out_dir: str) -> None:
    os.makedirs(out_dir, exist_ok=True)
    torch.jit.save(torch.jit.script(CheckPolicy("state-key-liar", True)),
                   os.path.join(out_dir, "state_key_liar.pt"))
    torch.jit.save(torch.jit.script(CheckPolicy("kv-without-mask", False)),
                   os.path.join(out_dir, "kv_without_mask.pt"))
    torch.jit.save(torch.jit.script(ScaledPolicy("scaled", [2.0, -1.0])),
                   os.path.join(out_dir, "scaled_actions.pt"))
    torch.jit.save(torch.jit.script(ScaledPolicy("bad-map", [1.0, 1.0, 1.0])),
                   os.path.join(out_dir, "bad_action_map.pt"))


if __name__ == "__main__":
    main(sys.argv[1])
