"""A pi0-shaped reference VLA, small enough for CPU, with the structure of
openpi's pi0 and pi0.5 (as LeRobot's modeling_pi0.py builds them):

  images    -> a ViT: patches, transformer layers -> image tokens
  prefix    = [image tokens, instruction tokens (+ state tokens, pi0.5)]
              through a decoder with RoPE, full attention over the valid
              prefix; it returns per-layer K and V of the padded,
              fixed-length prefix and its output embeddings
  suffix    = [state token (pi0)] + noisy action tokens with a timestep
              embedding, through an action expert whose layer i attends to
              the prefix's layer-i K/V and to its own tokens
  velocity  = the expert's action tokens projected to the padded width

`variant` switches where the state goes: "pi0" puts a state token in the
expert's suffix (the prefix, and so its key, does not see the pose);
"pi05" writes the state into the prefix as 256-bin tokens and conditions
the expert on time through adaptive RMS norms. `time_convention` is
"noise_at_1" (openpi: t runs 1 -> 0) or "noise_at_0" (GR00T: 0 -> 1).
Actions and state are padded to 32 inside; the robot sees 6.

Weights are random (seeded): the model is a structural reference, not a
trained policy. Uses no scaled_dot_product_attention (torch 1.13).
"""
import dataclasses
import math
from typing import Dict, List, Tuple

import torch
from torch import nn

Tensor = torch.Tensor


@dataclasses.dataclass
class Config:
    variant: str = "pi0"                 # "pi0" or "pi05"
    time_convention: str = "noise_at_1"
    image_size: int = 32
    patch: int = 8
    cameras: Tuple[str, ...] = ("observation.images.base",)
    vocab_size: int = 64                 # the tokenizer's
    prompt_length: int = 16              # pi0: 48, pi0.5: 200
    width: int = 128                     # the VLM's
    depth: int = 4
    heads: int = 4
    head_dim: int = 32
    mlp: int = 512
    vit_depth: int = 2
    expert_width: int = 64               # the action expert's
    expert_mlp: int = 256
    state_dim: int = 6                   # the robot's
    max_state_dim: int = 32
    action_dim: int = 6
    max_action_dim: int = 32
    horizon: int = 10                    # pi0: 50
    num_steps: int = 10
    state_bins: int = 256

    @property
    def image_tokens(self) -> int:
        return len(self.cameras) * (self.image_size // self.patch) ** 2

    @property
    def prefix_length(self) -> int:
        extra = self.state_dim if self.variant == "pi05" else 0
        return self.image_tokens + self.prompt_length + extra


class RMSNorm(nn.Module):
    def __init__(self, dim: int, cond_dim: int = 0):
        super().__init__()
        self.weight = nn.Parameter(torch.zeros(dim))
        # adaRMS (pi0.5's expert): the scale comes from the time embedding.
        self.ada = nn.Linear(cond_dim, dim) if cond_dim else None

    def forward(self, x: Tensor, cond: Tensor = None) -> Tensor:
        x = x * torch.rsqrt(x.pow(2).mean(-1, keepdim=True) + 1e-6)
        scale = 1 + self.weight
        if self.ada is not None:
            scale = scale + self.ada(cond)[:, None, :]
        return x * scale


def rope(x: Tensor, pos: Tensor) -> Tensor:
    """Rotary embedding of x [B, heads, T, dim] at positions pos [B, T]."""
    half = x.shape[-1] // 2
    freq = torch.exp(torch.arange(half, dtype=torch.float32, device=x.device)
                     * (-math.log(10000.0) / half))
    angle = pos[:, None, :, None].float() * freq
    sin, cos = angle.sin(), angle.cos()
    x1, x2 = x[..., :half], x[..., half:]
    return torch.cat([x1 * cos - x2 * sin, x2 * cos + x1 * sin], dim=-1)


def attend(q: Tensor, k: Tensor, v: Tensor, allowed: Tensor,
           head_dim: int) -> Tensor:
    """Softmax attention, q [B, h, Tq, d], k/v [B, h, Tk, d], allowed
    bool [B, Tq, Tk]; no fused kernel (torch 1.13)."""
    scores = q @ k.transpose(-1, -2) / math.sqrt(head_dim)
    scores = scores.masked_fill(~allowed[:, None], -1e9)
    return scores.softmax(-1) @ v


class Block(nn.Module):
    """A pre-norm transformer layer whose attention is split into
    projections so the expert can attend to another stack's K/V."""

    def __init__(self, width: int, heads: int, head_dim: int, mlp: int,
                 cond_dim: int = 0):
        super().__init__()
        self.heads, self.head_dim = heads, head_dim
        inner = heads * head_dim
        self.norm1 = RMSNorm(width, cond_dim)
        self.q = nn.Linear(width, inner, bias=False)
        self.k = nn.Linear(width, inner, bias=False)
        self.v = nn.Linear(width, inner, bias=False)
        self.o = nn.Linear(inner, width, bias=False)
        self.norm2 = RMSNorm(width, cond_dim)
        self.gate = nn.Linear(width, mlp, bias=False)
        self.up = nn.Linear(width, mlp, bias=False)
        self.down = nn.Linear(mlp, width, bias=False)

    def split(self, x: Tensor) -> Tensor:
        b, t, _ = x.shape
        return x.view(b, t, self.heads, self.head_dim).transpose(1, 2)

    def qkv(self, x: Tensor, pos: Tensor, cond: Tensor = None
            ) -> Tuple[Tensor, Tensor, Tensor]:
        h = self.norm1(x, cond)
        return (rope(self.split(self.q(h)), pos),
                rope(self.split(self.k(h)), pos), self.split(self.v(h)))

    def finish(self, x: Tensor, attended: Tensor, cond: Tensor = None
               ) -> Tensor:
        b, _, t, _ = attended.shape
        x = x + self.o(attended.transpose(1, 2).reshape(b, t, -1))
        h = self.norm2(x, cond)
        return x + self.down(nn.functional.gelu(self.gate(h)) * self.up(h))


def time_embedding(t: Tensor, dim: int) -> Tensor:
    """pi0's sinusoidal embedding of t in [0, 1] (periods 4e-3 .. 4)."""
    frac = torch.linspace(0.0, 1.0, dim // 2, device=t.device)
    period = 4e-3 * (4.0 / 4e-3) ** frac
    angle = t[:, None] * (2 * math.pi / period)[None]
    return torch.cat([angle.sin(), angle.cos()], dim=-1)


class ReferenceVLA(nn.Module):
    def __init__(self, cfg: Config):
        super().__init__()
        self.cfg = cfg
        w, ew = cfg.width, cfg.expert_width
        self.patch_embed = nn.Linear(cfg.patch * cfg.patch * 3, w)
        self.patch_pos = nn.Parameter(
            0.02 * torch.randn(cfg.image_tokens, w))
        self.vit = nn.ModuleList(
            [Block(w, cfg.heads, cfg.head_dim, cfg.mlp)
             for _ in range(cfg.vit_depth)])
        self.token_embed = nn.Embedding(cfg.vocab_size, w)
        self.state_token_embed = nn.Embedding(cfg.state_bins, w)
        self.decoder = nn.ModuleList(
            [Block(w, cfg.heads, cfg.head_dim, cfg.mlp)
             for _ in range(cfg.depth)])
        self.final_norm = RMSNorm(w)
        cond_dim = ew if cfg.variant == "pi05" else 0
        self.expert = nn.ModuleList(
            [Block(ew, cfg.heads, cfg.head_dim, cfg.expert_mlp, cond_dim)
             for _ in range(cfg.depth)])
        self.expert_norm = RMSNorm(ew, cond_dim)
        self.state_proj = nn.Linear(cfg.max_state_dim, ew)
        self.action_in = nn.Linear(cfg.max_action_dim, ew)
        self.action_time_mlp_in = nn.Linear(2 * ew, ew)
        self.action_time_mlp_out = nn.Linear(ew, ew)
        self.time_mlp_in = nn.Linear(ew, ew)
        self.time_mlp_out = nn.Linear(ew, ew)
        self.action_out = nn.Linear(ew, cfg.max_action_dim)

    # ---- prefix ---------------------------------------------------------
    def pad_state(self, state: Tensor) -> Tensor:
        pad = self.cfg.max_state_dim - state.shape[-1]
        return nn.functional.pad(state, (0, pad))

    def embed_images(self, images: List[Tensor]) -> Tensor:
        p = self.cfg.patch
        tokens = []
        for img in images:  # uint8 [B, H, W, 3]
            x = img.float() / 127.5 - 1.0
            b, hh, ww, c = x.shape
            x = x.view(b, hh // p, p, ww // p, p, c).permute(0, 1, 3, 2, 4, 5)
            tokens.append(self.patch_embed(x.reshape(b, -1, p * p * c)))
        x = torch.cat(tokens, dim=1) + self.patch_pos
        pos = torch.arange(x.shape[1], device=x.device)[None].expand(
            x.shape[0], -1)
        full = torch.ones(x.shape[0], x.shape[1], x.shape[1], dtype=torch.bool,
                          device=x.device)
        for block in self.vit:
            q, k, v = block.qkv(x, pos)
            x = block.finish(x, attend(q, k, v, full, block.head_dim))
        return x

    def state_bins(self, state: Tensor) -> Tensor:
        """pi0.5: the state, clipped to [-1, 1], in 256 bins."""
        s = state.clamp(-1.0, 1.0)
        return ((s + 1.0) * 0.5 * (self.cfg.state_bins - 1)).round().long()

    def embed_prefix(self, images: List[Tensor], tokens: Tensor,
                     token_mask: Tensor, state: Tensor
                     ) -> Tuple[Tensor, Tensor]:
        """Prefix embeddings [B, P, W] and pad mask [B, P]."""
        img = self.embed_images(images)
        txt = self.token_embed(tokens) * math.sqrt(self.cfg.width)
        parts = [img, txt]
        masks = [torch.ones(img.shape[:2], dtype=torch.bool, device=img.device),
                 token_mask]
        if self.cfg.variant == "pi05":
            parts.append(self.state_token_embed(self.state_bins(state)))
            masks.append(torch.ones(state.shape, dtype=torch.bool,
                                    device=state.device))
        return torch.cat(parts, dim=1), torch.cat(masks, dim=1)

    def prefix_forward(self, embs: Tensor, pad_mask: Tensor
                       ) -> Tuple[Tensor, List[Tuple[Tensor, Tensor]]]:
        """One forward with use_cache: outputs [B, P, W] and per-layer
        (K, V) [B, heads, P, head_dim], K after RoPE."""
        pos = pad_mask.long().cumsum(1) - 1
        allowed = pad_mask[:, None, :] & pad_mask[:, :, None]
        x, cache = embs, []
        for block in self.decoder:
            q, k, v = block.qkv(x, pos)
            cache.append((k, v))
            x = block.finish(x, attend(q, k, v, allowed, block.head_dim))
        return self.final_norm(x), cache

    # ---- action expert ---------------------------------------------------
    def embed_suffix(self, state: Tensor, x_t: Tensor, t: Tensor
                     ) -> Tuple[Tensor, Tensor]:
        """Suffix tokens [B, S, EW] and the time condition (pi0.5)."""
        ew = self.cfg.expert_width
        act = self.action_in(x_t)
        temb = time_embedding(t, ew)
        if self.cfg.variant == "pi05":
            cond = self.time_mlp_out(
                nn.functional.silu(self.time_mlp_in(temb)))
            return act, nn.functional.silu(cond)
        h = torch.cat([act, temb[:, None].expand_as(act)], dim=-1)
        act = self.action_time_mlp_out(
            nn.functional.silu(self.action_time_mlp_in(h)))
        st = self.state_proj(self.pad_state(state))[:, None]
        return torch.cat([st, act], dim=1), None

    def denoise_step(self, state: Tensor, prefix_pad_mask: Tensor,
                     past_key_values: List[Tuple[Tensor, Tensor]],
                     x_t: Tensor, t: Tensor) -> Tensor:
        """pi0's denoise_step: the velocity at (x_t, t), [B, H, 32]."""
        x, cond = self.embed_suffix(state, x_t, t)
        b, s = x.shape[:2]
        h = self.cfg.horizon
        offset = prefix_pad_mask.long().sum(1, keepdim=True)
        steps = torch.arange(s, device=x.device)
        pos = offset + steps[None]
        # Suffix blocks: [state] then [actions]; a token sees the valid
        # prefix, its own block and the blocks before it.
        block_id = steps - (s - h)
        block_id = (block_id >= 0).long()
        sees_suffix = block_id[None, :, None] >= block_id[None, None, :]
        allowed = torch.cat(
            [prefix_pad_mask[:, None, :].expand(b, s, -1),
             sees_suffix.expand(b, -1, -1)], dim=2)
        for block, (pk, pv) in zip(self.expert, past_key_values):
            q, k, v = block.qkv(x, pos, cond)
            k = torch.cat([pk, k], dim=2)
            v = torch.cat([pv, v], dim=2)
            x = block.finish(x, attend(q, k, v, allowed, block.head_dim), cond)
        x = self.expert_norm(x, cond)
        return self.action_out(x[:, -h:])

    # ---- eager sampling (what the export is checked against) -------------
    def sample_actions(self, images: List[Tensor], tokens: Tensor,
                       token_mask: Tensor, state: Tensor, noise: Tensor
                       ) -> Tensor:
        """Euler over num_steps from noise [B, H, 32]; returns the robot's
        actions [B, H, 6]."""
        cfg = self.cfg
        embs, pad_mask = self.embed_prefix(images, tokens, token_mask, state)
        _, cache = self.prefix_forward(embs, pad_mask)
        n = cfg.num_steps
        forward = cfg.time_convention == "noise_at_0"
        dt = torch.tensor((1.0 if forward else -1.0) / n, device=noise.device)
        t = torch.tensor(0.0 if forward else 1.0, device=noise.device)
        x = noise
        for _ in range(n):
            v = self.denoise_step(state, pad_mask, cache, x,
                                  t.expand(x.shape[0]))
            x = x + dt * v
            t = t + dt
        return x[..., :cfg.action_dim]
