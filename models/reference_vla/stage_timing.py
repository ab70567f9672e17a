"""Per-stage timing of an exported model in Python, on any device: the
model's own cost without the server (encode, one velocity call, and the
calls a full-NFE Predict and hits at N_hit 1 and 0 make), p50 over
--repeats, for each batch size. With --pt2, the AOTInductor package of
the same model beside the TorchScript file (torch >= 2.6).

Usage:
  python3 stage_timing.py --model=reference_vla.pt [--pt2=reference_vla.pt2]
      [--device=cuda:0] [--batches=1,8,32] [--repeats=20] [--threads=2]
"""
import argparse
import os
import statistics
import sys
import time

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "client", "python"))

from actioncache import export  # noqa: E402

DTYPES = {"uint8": torch.uint8, "float32": torch.float32,
          "int64": torch.int64, "bool": torch.bool}


def observation(spec, batch: int, device: str, prompt_length: int) -> dict:
    g = torch.Generator().manual_seed(batch)
    obs = {}
    for name, dtype, shape in spec:
        size = [batch] + list(shape)
        if dtype == "uint8":
            t = torch.randint(0, 256, size, dtype=torch.uint8, generator=g)
        elif dtype == "int64":
            t = torch.randint(1, 33, size, generator=g)
        elif dtype == "bool":
            t = torch.arange(size[-1])[None].expand(size) < size[-1] // 2
        else:
            t = torch.rand(size, generator=g) - 0.5
        obs[name] = t.to(device)
    if prompt_length:
        obs["instruction_tokens"] = torch.randint(
            1, 33, (batch, prompt_length), generator=g).to(device)
        obs["instruction_mask"] = (torch.arange(prompt_length)[None]
                                   < prompt_length // 2).expand(
            batch, -1).to(device)
    return obs


def p50_ms(fn, repeats: int, device: str) -> float:
    sync = torch.cuda.synchronize if device.startswith("cuda") else (
        lambda: None)
    for _ in range(3):
        fn()
    sync()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        sync()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def stages(encode, velocity, obs, shape, n, repeats, device):
    """(encode, one velocity, full NFE, hit N_hit = 1, hit N_hit = 0) ms."""
    with torch.no_grad():
        cond = encode(obs)
        x = torch.randn(shape, device=device)
        tau = torch.full((shape[0],), 0.5, device=device)
        enc = p50_ms(lambda: encode(obs), repeats, device)
        vel = p50_ms(lambda: velocity(x, tau, cond), repeats, device)

        def run(steps):
            c = encode(obs)
            y = x
            for _ in range(steps):
                y = y + 0.1 * velocity(y, tau, c)
            return y

        full = p50_ms(lambda: run(n), repeats, device)
        hit1 = p50_ms(lambda: run(1), repeats, device)
    return enc, vel, full, hit1, enc


def torchscript_stages(module):
    def velocity(x, t, c):
        return module.velocity(x, t, c)
    return (lambda o: module.encode(o, "")), velocity


def package_stages(path, meta):
    from torch._inductor.package import load_package
    enc = load_package(path, "encode")
    vel = load_package(path, "velocity")
    names = export.encode_input_names(meta)

    def encode(o):
        return list(enc(*[o[n] for n in names]))

    def velocity(x, t, c):
        v = vel(x, t, *c)
        return v[0] if isinstance(v, (list, tuple)) else v
    return encode, velocity


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", required=True)
    ap.add_argument("--pt2", default="")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--batches", default="1,8,32")
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    # The legacy graph executor, as policy_server runs TorchScript by
    # default (--jit_profiling=false).
    torch._C._jit_set_profiling_executor(False)
    torch._C._jit_set_profiling_mode(False)
    torch.set_num_threads(args.threads)
    module = torch.jit.load(args.model, map_location=args.device)
    prompt = module.prompt_length if hasattr(module, "prompt_length") else 0
    spec = list(module.observation_spec)
    meta = export.ContractMetadata(
        model_name=module.model_name, action_horizon=module.action_horizon,
        action_dim=module.action_dim, num_steps=module.num_steps,
        time_convention=module.time_convention, observation_spec=spec,
        tokenizer="t" if prompt else "", prompt_length=prompt)
    name = (torch.cuda.get_device_name(0) if args.device.startswith("cuda")
            else "CPU")
    print(f"{module.model_name} on {args.device} ({name}), torch "
          f"{torch.__version__}: p50 ms over {args.repeats}\n")
    print("| file | B | encode | one velocity | full NFE | hit N_hit = 1 | "
          "hit N_hit = 0 |\n|---|---:|---:|---:|---:|---:|---:|")
    kinds = [("TorchScript", torchscript_stages(module))]
    if args.pt2:
        kinds.append(("AOTInductor", package_stages(args.pt2, meta)))
    for b in [int(x) for x in args.batches.split(",")]:
        obs = observation(spec, b, args.device, prompt)
        shape = (b, module.action_horizon, module.action_dim)
        for kind, (encode, velocity) in kinds:
            r = stages(encode, velocity, obs, shape, module.num_steps,
                       args.repeats, args.device)
            print(f"| {kind} | {b} | " + " | ".join(f"{v:.2f}" for v in r)
                  + " |")


if __name__ == "__main__":
    main()
