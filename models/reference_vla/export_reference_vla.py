"""Builds the pi0-shaped reference VLA (random, seeded weights), trains its
SentencePiece tokenizer with spm_train, exports it to the policy_server
model contract and checks the export against eager PyTorch.

Writes into OUT_DIR:
  NAME.pt            the model file (TorchScript, per-stage traces)
  NAME.spm.model     its tokenizer, beside it
  NAME_package_metadata.tsv  the contract an AOTInductor package of the
                     model carries (key, tab, value), what --aoti writes
  NAME_check.tsv     one line per check observation, for the server tests:
                     instruction, image seed, state (6, comma-separated),
                     noise seed, then the eager actions (H x 6) for the
                     server's noise of that seed
and prints the model's size and the largest eager-vs-served difference.

Usage:
  python3 export_reference_vla.py OUT_DIR [--variant=pi0|pi05]
      [--time_convention=noise_at_1|noise_at_0] [--name=reference_vla]
      [--no_state_in_key] [--seed=0] [--aoti] [--device=cpu]
      [--tokens_as_input]

--aoti also writes NAME.pt2, an AOTInductor package of the same stages
(torch >= 2.6, with a C++ compiler; CUDA when --device=cuda). --device
runs the model there (the TorchScript file then loads on that device).
--tokens_as_input needs no SentencePiece: the model reads
"instruction_tokens" and "instruction_mask" as observation inputs (one id
per word), for engines built without libsentencepiece.
"""
import argparse
import os
import subprocess
import sys
import zlib

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "client", "python"))
sys.path.insert(0, HERE)

from actioncache import export  # noqa: E402
from pi0_reference import Config, ReferenceVLA  # noqa: E402
from stages import PrefixStage, StepStage  # noqa: E402

CORPUS = [
    "press the red button", "press the blue button", "press the green button",
    "open the drawer", "close the drawer", "open the top drawer slowly",
    "pick up the red block and place it on the plate",
    "pick up the green block", "place the block in the bowl",
    "push the button twice", "move the arm to the left",
]
CHECKS = [("press the red button", 1, [0.1, -0.2, 0.3, 0.0, 0.5, -0.4], 11),
          ("open the drawer", 2, [-0.3, 0.2, 0.1, 0.7, -0.5, 0.2], 12),
          ("pick up the green block and place it on the plate", 3,
           [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 13),
          ("press the red button", 1, [0.4, 0.4, -0.1, 0.2, 0.0, 0.3], 14)]


def train_tokenizer(out_dir: str, name: str, vocab: int) -> str:
    corpus = os.path.join(out_dir, name + "_corpus.txt")
    with open(corpus, "w") as f:
        f.write("\n".join(CORPUS * 20) + "\n")
    prefix = os.path.join(out_dir, name + ".spm")
    subprocess.run(["spm_train", f"--input={corpus}",
                    f"--model_prefix={prefix}", f"--vocab_size={vocab}",
                    "--model_type=bpe", "--character_coverage=1.0",
                    "--minloglevel=2"], check=True, stdout=subprocess.DEVNULL)
    return prefix + ".model"


def check_image(seed: int, size: int) -> torch.Tensor:
    """A deterministic uint8 [size, size, 3] picture (the C++ tests draw the
    same): pixel (y, x, c) = (7 y + 13 x + 29 c + 31 seed) mod 256."""
    y = torch.arange(size)[:, None, None]
    x = torch.arange(size)[None, :, None]
    c = torch.arange(3)[None, None, :]
    return ((7 * y + 13 * x + 29 * c + 31 * seed) % 256).to(torch.uint8)


class WordIds:
    """Without SentencePiece (--tokens_as_input): one stable id per word."""

    def __init__(self, vocab: int):
        self.vocab = vocab

    def bos_id(self) -> int:
        return 1

    def encode(self, text: str):
        return [3 + zlib.crc32(w.encode()) % (self.vocab - 3)
                for w in text.split()]


def tokenize(sp, text: str, length: int):
    ids = ([sp.bos_id()] + sp.encode(text))[:length]
    mask = [True] * len(ids) + [False] * (length - len(ids))
    return ids + [0] * (length - len(ids)), mask


def observations(cfg: Config, sp, checks) -> dict:
    toks = [tokenize(sp, c[0], cfg.prompt_length) for c in checks]
    obs = {cam: torch.stack([check_image(c[1], cfg.image_size)
                             for c in checks]) for cam in cfg.cameras}
    obs["observation.state"] = torch.tensor([c[2] for c in checks])
    obs["instruction_tokens"] = torch.tensor([t[0] for t in toks])
    obs["instruction_mask"] = torch.tensor([t[1] for t in toks])
    return obs


def metadata(cfg: Config, name: str, state_in_key: bool, tokenizer: str):
    """tokenizer "": the ids and mask are observation inputs instead."""
    spec = [(cam, "uint8", [cfg.image_size, cfg.image_size, 3])
            for cam in cfg.cameras]
    spec.append(("observation.state", "float32", [cfg.state_dim]))
    if not tokenizer:
        spec += [("instruction_tokens", "int64", [cfg.prompt_length]),
                 ("instruction_mask", "bool", [cfg.prompt_length])]
    return export.ContractMetadata(
        model_name=name, action_horizon=cfg.horizon,
        action_dim=cfg.max_action_dim, output_action_dim=cfg.action_dim,
        num_steps=cfg.num_steps, time_convention=cfg.time_convention,
        observation_spec=spec, tokenizer=tokenizer,
        prompt_length=cfg.prompt_length if tokenizer else 0,
        state_in_key=state_in_key)


def parse_args():
    ap = argparse.ArgumentParser()
    ap.add_argument("out_dir")
    ap.add_argument("--variant", default="pi0", choices=["pi0", "pi05"])
    ap.add_argument("--time_convention", default="noise_at_1",
                    choices=["noise_at_1", "noise_at_0"])
    ap.add_argument("--name", default="reference_vla")
    ap.add_argument("--no_state_in_key", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--aoti", action="store_true")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--tokens_as_input", action="store_true")
    return ap.parse_args()


def write_checks(path: str, actions: torch.Tensor) -> None:
    with open(path, "w") as f:
        for c, a in zip(CHECKS, actions):
            f.write("\t".join([c[0], str(c[1]), ",".join(map(str, c[2])),
                               str(c[3]),
                               " ".join(f"{v:.9g}" for v in a.flatten())])
                    + "\n")


def write_package_metadata(path: str, meta, module, obs) -> None:
    names = list(module.encode(obs, "").keys())
    with open(path, "w") as f:
        for k, v in export.package_metadata(meta, names).items():
            f.write(f"{k}\t{v}\n")


def main() -> None:
    args = parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    out = os.path.join(args.out_dir, args.name)
    cfg = Config(variant=args.variant, time_convention=args.time_convention)
    if args.tokens_as_input:
        spm, sp = "", WordIds(cfg.vocab_size)
    else:
        import sentencepiece
        spm = train_tokenizer(args.out_dir, args.name, cfg.vocab_size)
        sp = sentencepiece.SentencePieceProcessor(model_file=spm)
    model = ReferenceVLA(cfg).eval().to(args.device)
    # pi0.5's prefix sees the state already; pi0's needs it appended.
    state_in_key = args.variant == "pi05" or not args.no_state_in_key
    prefix = PrefixStage(model, state_in_key and args.variant == "pi0")
    meta = metadata(cfg, args.name, state_in_key, os.path.basename(spm))
    obs = {k: v.to(args.device)
           for k, v in observations(cfg, sp, CHECKS).items()}
    module = export.export_policy(prefix, StepStage(model), obs, meta,
                                  out + ".pt")
    chunk = cfg.horizon * cfg.max_action_dim
    noise = torch.stack([export.gaussian_noise(c[3], chunk) for c in CHECKS]
                        ).view(len(CHECKS), cfg.horizon, cfg.max_action_dim
                               ).to(args.device)

    def eager(o, z):
        with torch.no_grad():
            return model.sample_actions([o[c] for c in cfg.cameras],
                                        o["instruction_tokens"],
                                        o["instruction_mask"],
                                        o["observation.state"], z)

    write_package_metadata(out + "_package_metadata.tsv", meta, module, obs)
    write_checks(out + "_check.tsv", eager(obs, noise).cpu())
    err = export.max_export_error(eager, module, obs, noise)
    params = sum(p.numel() for p in model.parameters())
    print(f"{args.name}: {args.variant}, {cfg.time_convention}, "
          f"{params} parameters ({os.path.getsize(out + '.pt')} bytes), "
          f"prefix {cfg.prefix_length} tokens, D = "
          f"{module.encode(obs, '')['key_source'].shape[1]}, "
          f"max |eager - served| = {err:.3g}")
    if err > 1e-4:
        sys.exit(f"export differs from eager PyTorch by {err}")
    if args.aoti:
        export.export_aoti_package(prefix, StepStage(model), obs, meta,
                                   out + ".pt2")
        aoti_err = (eager(obs, noise) - export.served_actions_aoti(
            out + ".pt2", obs, noise, meta)).abs().max().item()
        print(f"{args.name}.pt2: {os.path.getsize(out + '.pt2')} bytes, "
              f"max |eager - served| = {aoti_err:.3g}")
        if aoti_err > 1e-3:
            sys.exit(f"the package differs from eager PyTorch by {aoti_err}")


if __name__ == "__main__":
    main()
