"""The reference VLA's two stages as the export wraps them: the same
wrappers a LeRobot PI0Policy or PI05Policy takes (docs/EXPORT.md)."""
from typing import Dict

import torch

from actioncache.export import PAD_MASK, flatten_kv, unflatten_kv
from pi0_reference import ReferenceVLA

Tensor = torch.Tensor


class PrefixStage(torch.nn.Module):
    """encode(): embed_prefix and one prefix forward with the cache.

    key_source is the prefix's output embeddings (padded positions zeroed),
    flattened: D = P * width. pi0's prefix never sees the state, so with
    state_in_key the state is appended, scaled so that its share of the
    key's norm is about `state_key_weight` times the prefix's."""

    def __init__(self, model: ReferenceVLA, state_in_key: bool,
                 state_key_weight: float = 1.0):
        super().__init__()
        self.model = model
        self.state_in_key = state_in_key
        cfg = model.cfg
        self.state_scale = state_key_weight * (
            cfg.prefix_length * cfg.width / cfg.state_dim) ** 0.5

    def forward(self, obs: Dict[str, Tensor]) -> Dict[str, Tensor]:
        m = self.model
        images = [obs[c] for c in m.cfg.cameras]
        state = obs["observation.state"]
        embs, pad_mask = m.embed_prefix(images, obs["instruction_tokens"],
                                        obs["instruction_mask"], state)
        out, cache = m.prefix_forward(embs, pad_mask)
        key = (out * pad_mask[..., None].float()).flatten(1)
        if self.state_in_key:
            key = torch.cat([key, self.state_scale * state], dim=1)
        cond = {"key_source": key, PAD_MASK: pad_mask, "state": state}
        cond.update(flatten_kv(cache))
        return cond


class StepStage(torch.nn.Module):
    """velocity(): one denoise_step over the flattened prefix cache."""

    def __init__(self, model: ReferenceVLA):
        super().__init__()
        self.model = model

    def forward(self, x: Tensor, tau: Tensor,
                cond: Dict[str, Tensor]) -> Tensor:
        kv = unflatten_kv(cond, self.model.cfg.depth)
        return self.model.denoise_step(cond["state"], cond[PAD_MASK], kv, x,
                                       tau)
