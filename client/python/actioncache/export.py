"""Export a flow-matching VLA to the policy_server model contract.

A real VLA (pi0, pi0.5, SmolVLA, GR00T) is not scripted whole. Its two
stages are wrapped and traced one by one:

  prefix stage  forward(obs: Dict[str, Tensor]) -> Dict[str, Tensor]
                the VLM prefix forward, run once per Predict. Returns
                "key_source" [B, D] (what the cache key is made from), the
                prefix KV cache flattened with flatten_kv() into
                "kv.<layer>.k" / "kv.<layer>.v" [B, heads, L, head_dim],
                "prefix_pad_mask" bool [B, L], and any other condition
                tensors (all batched on dim 0).
  step stage    forward(x [B, H, A], tau [B], cond: Dict[str, Tensor])
                -> velocity [B, H, A]: one denoising step of the action
                expert over that cache. A is the padded action width the
                model integrates at (pi0: 32).

export_policy() traces both and saves a TorchScript file whose encode()
and velocity() call them, with the metadata attributes the server reads.
The server batches every condition tensor, the KV cache included, by
dim 0 across robots, and runs the Euler loop itself (euler_sample() is
the same loop in Python, for checks).

    prefix, step = MyPrefixStage(policy), MyStepStage(policy)
    meta = ContractMetadata(model_name="my-pi0", action_horizon=50,
                            action_dim=32, output_action_dim=6,
                            num_steps=10, time_convention="noise_at_1",
                            observation_spec=[...], tokenizer="tok.model",
                            prompt_length=48, state_in_key=True)
    module = export_policy(prefix, step, example_obs, meta, "policy.pt")
    err = max_export_error(eager_sample, module, obs, meta)
"""
import dataclasses
import math
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import torch

from actioncache.contract import ModelContract, set_contract_attributes

Tensor = torch.Tensor
KV_PREFIX = "kv."
PAD_MASK = "prefix_pad_mask"


@dataclasses.dataclass
class ContractMetadata(ModelContract):
    """The model contract's attributes (README, "Model contract"): the
    required ones (ModelContract), then the optional ones."""
    output_action_dim: int = 0          # the robot's width; 0: action_dim
    tokenizer: str = ""                 # SentencePiece file beside the model
    prompt_length: int = 0              # L of instruction_tokens
    pad_token_id: int = 0
    add_bos: bool = True
    state_in_key: bool = False          # the server checks it at load
    # Answers carry offset + scale * x per robot column (the policy's action
    # unnormalization); empty: the model's own space.
    action_scale: List[float] = dataclasses.field(default_factory=list)
    action_offset: List[float] = dataclasses.field(default_factory=list)
    # Token models: the text the server tokenizes (prompt_template.h), e.g.
    # pi0.5's "Task: {instruction}, State: {state};\nAction: " with the
    # state input normalized (offset + scale * x), clipped and binned.
    prompt_template: str = "{instruction}"
    prompt_state_input: str = ""
    prompt_state_bins: int = 256
    prompt_state_scale: List[float] = dataclasses.field(default_factory=list)
    prompt_state_offset: List[float] = dataclasses.field(default_factory=list)


def flatten_kv(past_key_values: Sequence[Tuple[Tensor, Tensor]]
               ) -> Dict[str, Tensor]:
    """Per-layer (K, V) pairs, e.g. a transformers DynamicCache's
    `to_legacy_cache()`, as the contract's condition tensors."""
    out = {}
    for i, (k, v) in enumerate(past_key_values):
        out[f"{KV_PREFIX}{i}.k"] = k
        out[f"{KV_PREFIX}{i}.v"] = v
    return out


def unflatten_kv(cond: Dict[str, Tensor], num_layers: int
                 ) -> List[Tuple[Tensor, Tensor]]:
    """The inverse of flatten_kv, inside a step stage."""
    return [(cond[f"{KV_PREFIX}{i}.k"], cond[f"{KV_PREFIX}{i}.v"])
            for i in range(num_layers)]


class _Contract(torch.nn.Module):
    """encode() and velocity() over the traced stages, with the metadata."""
    output_action_dim: int
    state_in_key: bool
    action_scale: List[float]
    action_offset: List[float]

    def __init__(self, prefix: torch.nn.Module, step: torch.nn.Module,
                 meta: ContractMetadata):
        super().__init__()
        self.prefix = prefix
        self.step = step
        set_contract_attributes(self, meta)
        self.output_action_dim = meta.output_action_dim or meta.action_dim
        self.state_in_key = meta.state_in_key
        self.action_scale = [float(v) for v in meta.action_scale]
        self.action_offset = [float(v) for v in meta.action_offset]

    @torch.jit.export
    def encode(self, obs: Dict[str, Tensor],
               instruction: str) -> Dict[str, Tensor]:
        return self.prefix(obs)

    @torch.jit.export
    def velocity(self, x: Tensor, tau: Tensor,
                 cond: Dict[str, Tensor]) -> Tensor:
        return self.step(x, tau, cond)

    def forward(self, x: Tensor) -> Tensor:
        return x


class _TokenContract(_Contract):
    tokenizer: str
    prompt_length: int
    pad_token_id: int
    add_bos: bool
    prompt_template: str
    prompt_state_input: str
    prompt_state_bins: int
    prompt_state_scale: List[float]
    prompt_state_offset: List[float]

    def __init__(self, prefix, step, meta: ContractMetadata):
        super().__init__(prefix, step, meta)
        self.tokenizer = meta.tokenizer
        self.prompt_length = meta.prompt_length
        self.pad_token_id = meta.pad_token_id
        self.add_bos = meta.add_bos
        self.prompt_template = meta.prompt_template
        self.prompt_state_input = meta.prompt_state_input
        self.prompt_state_bins = meta.prompt_state_bins
        self.prompt_state_scale = [float(v) for v in meta.prompt_state_scale]
        self.prompt_state_offset = [float(v) for v in meta.prompt_state_offset]


def check_condition_names(cond: Dict[str, Tensor]) -> None:
    """Raises ValueError unless `cond` follows the KV convention: per-layer
    "kv.<i>.k"/"kv.<i>.v" [B, heads, L, head_dim] for i = 0..n-1, with
    "prefix_pad_mask" bool [B, L] beside them (the step needs it to mask
    padded prompt positions and to place its own tokens after them)."""
    if "key_source" not in cond or cond["key_source"].dim() != 2:
        raise ValueError("the prefix stage must return key_source [B, D]")
    kv = sorted(n for n in cond if n.startswith(KV_PREFIX))
    if not kv:
        return
    if PAD_MASK not in cond or cond[PAD_MASK].dtype != torch.bool:
        raise ValueError(f"a KV cache needs '{PAD_MASK}' (bool [B, L])")
    length = cond[PAD_MASK].shape[1]
    layers = len(kv) // 2
    expected = sorted(flatten_kv([(None, None)] * layers).keys())
    if kv != expected:
        raise ValueError(f"KV tensors must be {expected}, got {kv}")
    for n in kv:
        if cond[n].dim() != 4 or cond[n].shape[2] != length:
            raise ValueError(f"'{n}' must be [B, heads, L = {length}, dim]")


def export_policy(prefix: torch.nn.Module, step: torch.nn.Module,
                  example_obs: Dict[str, Tensor], meta: ContractMetadata,
                  path: Optional[str] = None) -> torch.jit.ScriptModule:
    """Traces the two stages on `example_obs` (batch >= 2, so no size is
    traced as a constant; token models include instruction_tokens and
    instruction_mask as the server will pass them) and saves the contract
    module to `path`. Returns the scripted module."""
    prefix, step = prefix.eval(), step.eval()
    with torch.no_grad():
        cond = prefix(example_obs)
        check_condition_names(cond)
        batch = cond["key_source"].shape[0]
        x = torch.randn(batch, meta.action_horizon, meta.action_dim)
        tau = torch.full((batch,), 0.5)
        traced_prefix = torch.jit.trace(prefix, (example_obs,), strict=False)
        traced_step = torch.jit.trace(step, (x, tau, cond), strict=False)
    cls = _TokenContract if meta.tokenizer else _Contract
    module = torch.jit.script(cls(traced_prefix, traced_step, meta))
    if path:
        module.save(path)
    return module


def format_prompt(meta: ContractMetadata, instruction: str,
                  state: Sequence[float] = ()) -> str:
    """The text the server tokenizes for this instruction and state."""
    bins = []
    for i, x in enumerate(state):
        if meta.prompt_state_scale:
            x = meta.prompt_state_offset[i] + meta.prompt_state_scale[i] * x
        x = min(1.0, max(-1.0, float(x)))
        b = math.floor((x + 1.0) / 2.0 * meta.prompt_state_bins)
        bins.append(min(meta.prompt_state_bins - 1, max(0, b)))
    head, tail = meta.prompt_template.split("{instruction}", 1)
    text = " ".join(map(str, bins))
    return (head.replace("{state}", text, 1) + instruction
            + tail.replace("{state}", text, 1))


def encode_input_names(meta: ContractMetadata) -> List[str]:
    """encode()'s inputs in a package: the observations in spec order, then
    the token inputs of a model with a tokenizer."""
    names = [spec[0] for spec in meta.observation_spec]
    if meta.tokenizer:
        names += ["instruction_tokens", "instruction_mask"]
    return names


def package_metadata(meta: ContractMetadata, encode_outputs: Sequence[str]
                     ) -> Dict[str, str]:
    """The contract as AOTInductor package metadata (strings only), as the
    server's ParsePackageContract reads it (aoti_backend.h)."""
    spec = ";".join(f"{n}:{d}:{'x'.join(str(x) for x in shape)}"
                    for n, d, shape in meta.observation_spec)
    md = {"model_name": meta.model_name,
          "action_horizon": str(meta.action_horizon),
          "action_dim": str(meta.action_dim),
          "output_action_dim": str(meta.output_action_dim or meta.action_dim),
          "num_steps": str(meta.num_steps),
          "time_convention": meta.time_convention,
          "state_in_key": "true" if meta.state_in_key else "false",
          "observation_spec": spec,
          "encode_inputs": ",".join(encode_input_names(meta)),
          "encode_outputs": ",".join(encode_outputs)}
    if meta.action_scale:
        md["action_scale"] = ",".join(repr(float(v)) for v in meta.action_scale)
        md["action_offset"] = ",".join(repr(float(v))
                                       for v in meta.action_offset)
    if meta.tokenizer:
        md.update(tokenizer=meta.tokenizer,
                  prompt_length=str(meta.prompt_length),
                  pad_token_id=str(meta.pad_token_id),
                  add_bos="true" if meta.add_bos else "false",
                  prompt_template=meta.prompt_template,
                  prompt_state_input=meta.prompt_state_input,
                  prompt_state_bins=str(meta.prompt_state_bins),
                  prompt_state_scale=",".join(
                      repr(float(v)) for v in meta.prompt_state_scale),
                  prompt_state_offset=",".join(
                      repr(float(v)) for v in meta.prompt_state_offset))
    return md


class _FlatPrefix(torch.nn.Module):
    def __init__(self, prefix, inputs: List[str], outputs: List[str]):
        super().__init__()
        self.prefix, self.inputs, self.outputs = prefix, inputs, outputs

    def forward(self, *tensors):
        cond = self.prefix(dict(zip(self.inputs, tensors)))
        return tuple(cond[n] for n in self.outputs)


class _FlatStep(torch.nn.Module):
    def __init__(self, step, names: List[str]):
        super().__init__()
        self.step, self.names = step, names

    def forward(self, x, tau, *cond):
        return self.step(x, tau, dict(zip(self.names, cond)))


def export_aoti_package(prefix: torch.nn.Module, step: torch.nn.Module,
                        example_obs: Dict[str, Tensor], meta: ContractMetadata,
                        path: str, max_batch: int = 64) -> str:
    """The same two stages as an AOTInductor package (torch >= 2.6):
    torch.export with a dynamic batch dimension, then one compiled model
    each, "encode" and "velocity", in one .pt2 with the contract in its
    metadata. Compiles for the device the stages' weights are on."""
    version = tuple(int(p) for p in torch.__version__.split(".")[:2])
    if version < (2, 6):
        raise RuntimeError(f"AOTInductor packages need torch >= 2.6, "
                           f"this is {torch.__version__}")
    from torch._inductor.package import package_aoti
    prefix, step = prefix.eval(), step.eval()
    inputs = encode_input_names(meta)
    with torch.no_grad():
        cond = prefix(example_obs)
    check_condition_names(cond)
    outputs = list(cond.keys())
    md = package_metadata(meta, outputs)
    batch = torch.export.Dim("batch", min=1, max=max_batch)
    args = tuple(example_obs[n] for n in inputs)
    b = args[0].shape[0]
    device = cond["key_source"].device
    x = torch.randn(b, meta.action_horizon, meta.action_dim, device=device)
    tau = torch.full((b,), 0.5, device=device)
    step_args = (x, tau) + tuple(cond[n] for n in outputs)
    options = {"aot_inductor.package": True, "aot_inductor.metadata": md}
    files = {}
    for name, module, example in (
            ("encode", _FlatPrefix(prefix, inputs, outputs), args),
            ("velocity", _FlatStep(step, outputs), step_args)):
        dyn = tuple({0: batch} for _ in example)
        with torch.no_grad():
            ep = torch.export.export(module, example, dynamic_shapes=dyn)
            files[name] = torch._inductor.aot_compile(ep.module(), example,
                                                      options=options)
    return package_aoti(path, files)


def gaussian_noise(seed: int, n: int) -> Tensor:
    """The server's A^0 for a Predict with noise_seed = seed, float for
    float: SplitMix64(seed) and Box-Muller on pairs of 53-bit uniforms."""
    mask = (1 << 64) - 1
    state = seed & mask

    def next_u64() -> int:
        nonlocal state
        state = (state + 0x9E3779B97F4A7C15) & mask
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        return z ^ (z >> 31)

    out = []
    for i in range(0, n, 2):
        u1 = ((next_u64() >> 11) + 1) * 2.0 ** -53
        u2 = (next_u64() >> 11) * 2.0 ** -53
        r = math.sqrt(-2.0 * math.log(u1))
        out.append(r * math.cos(2 * math.pi * u2))
        if i + 1 < n:
            out.append(r * math.sin(2 * math.pi * u2))
    return torch.tensor(out, dtype=torch.float64).float()


def grid_time(convention: str, num_steps: int, k: int) -> float:
    """t_k of the server's N-step grid."""
    t = k / num_steps
    return 1.0 - t if convention == "noise_at_1" else t


def euler_sample(velocity: Callable[[Tensor, Tensor], Tensor], x: Tensor,
                 convention: str, num_steps: int, start_step: int = 0
                 ) -> Tensor:
    """The server's Euler loop: x_{k+1} = x_k + (t_{k+1} - t_k) V(x_k, t_k)
    for k = start_step .. N-1, in float32 as the server runs it."""
    for k in range(start_step, num_steps):
        t0 = grid_time(convention, num_steps, k)
        t1 = grid_time(convention, num_steps, k + 1)
        tau = torch.full((x.shape[0],), t0, dtype=torch.float32)
        x = x + torch.tensor(t1 - t0, dtype=torch.float32) * velocity(x, tau)
    return x


def robot_actions(x: Tensor, width: int, scale: Sequence[float],
                  offset: Sequence[float]) -> Tensor:
    """The server's answer from a chunk at the padded width: the robot's
    columns, through the action map where there is one."""
    x = x[..., :width]
    if len(scale):
        x = torch.tensor(offset, device=x.device) + \
            torch.tensor(scale, device=x.device) * x
    return x


def served_actions(module, obs: Dict[str, Tensor], noise: Tensor,
                   num_steps: int = 0) -> Tensor:
    """What policy_server answers for `obs` with this noise at full NFE:
    encode, the Euler loop at the padded width, then the robot's width."""
    with torch.no_grad():
        cond = module.encode(obs, "")
        steps = num_steps or module.num_steps
        x = euler_sample(lambda x, t: module.velocity(x, t, cond), noise,
                         module.time_convention, steps)
    return robot_actions(x, module.output_action_dim, module.action_scale,
                         module.action_offset)


def served_actions_aoti(path: str, obs: Dict[str, Tensor], noise: Tensor,
                        meta: ContractMetadata) -> Tensor:
    """served_actions for an export_aoti_package file (torch >= 2.6)."""
    from torch._inductor.package import load_package
    encode = load_package(path, "encode")
    velocity = load_package(path, "velocity")
    def head(x: Tensor, t: Tensor) -> Tensor:
        v = velocity(x, t, *cond)
        return v[0] if isinstance(v, (list, tuple)) else v

    with torch.no_grad():
        cond = list(encode(*[obs[n] for n in encode_input_names(meta)]))
        x = euler_sample(head, noise, meta.time_convention, meta.num_steps)
    return robot_actions(x, meta.output_action_dim or meta.action_dim,
                         meta.action_scale, meta.action_offset)


def max_export_error(eager_sample: Callable[[Dict[str, Tensor], Tensor],
                                            Tensor],
                     module, obs: Dict[str, Tensor], noise: Tensor) -> float:
    """Largest |eager - served| action difference for the same noise
    ([B, H, A] at the padded width), where eager_sample(obs, noise) is the
    policy's own sampler returning the robot's width."""
    with torch.no_grad():
        eager = eager_sample(obs, noise)
    return (eager - served_actions(module, obs, noise)).abs().max().item()
