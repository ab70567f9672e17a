"""Writes a TorchScript policy that reads instruction token ids, with the
SentencePiece model it names, to test the server's tokenization.

Trains a tiny SentencePiece model with spm_train on a few robot
instructions, then writes, into OUT_DIR:
  token_policy.pt            the policy (tokenizer, prompt_length = 12)
  token_policy.spm.model     its SentencePiece model, beside it
  token_policy_expected.tsv  instruction, then the 12 ids Python's
                             sentencepiece gives it ([BOS] + ids, cut, 0-padded)

The policy is analytic:
  key_source = [ids * mask (12) as floats, state (4)]   -> D = 16
  velocity   = the ids as floats, shaped [B, H = 4, A = 3], whatever x is
so one velocity call shows the ids the server passed.

And a pi0.5-style policy whose prompt is a template with the state in it:
  template_policy.pt            prompt_template "Task: {instruction},
                                State: {state};\nAction: ", the state
                                (scaled by 0.5) in 256 bins, L = 40,
                                H = 4, A = 10
  template_policy_expected.tsv  instruction, state (4, comma-separated),
                                then the 40 ids, the bins by numpy.digitize

Usage: python3 make_token_policy.py OUT_DIR
"""
import os
import subprocess
import sys
from typing import Dict, List

import numpy as np
import sentencepiece
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "client", "python"))

from actioncache.contract import (ModelContract,  # noqa: E402
                                  set_contract_attributes)

PROMPT_LENGTH = 12
CORPUS = [
    "press the red button", "press the blue button", "open the drawer",
    "close the drawer", "pick up the red block and place it on the plate",
    "pick up the green block", "place the block in the bowl",
    "push the button twice", "open the top drawer slowly",
]
SAMPLES = ["press the red button", "open the drawer",
           "pick up the red block and place it on the plate and then go home",
           "", "grab the purple sphere"]


class TokenPolicy(torch.nn.Module):
    tokenizer: str
    prompt_length: int
    pad_token_id: int
    add_bos: bool

    def __init__(self, name: str = "token-test-policy", action_dim: int = 3,
                 prompt_length: int = PROMPT_LENGTH):
        super().__init__()
        set_contract_attributes(self, ModelContract(
            model_name=name, action_horizon=4, action_dim=action_dim,
            num_steps=4, time_convention="noise_at_0",
            observation_spec=[("state", "float32", [4])]))
        self.tokenizer = "token_policy.spm.model"
        self.prompt_length = prompt_length
        self.pad_token_id = 0
        self.add_bos = True

    @torch.jit.export
    def encode(self, obs: Dict[str, torch.Tensor],
               instruction: str) -> Dict[str, torch.Tensor]:
        ids = obs["instruction_tokens"].float()
        mask = obs["instruction_mask"].float()
        key_source = torch.cat([ids * mask, obs["state"]], dim=1)
        return {"key_source": key_source, "ids": ids}

    @torch.jit.export
    def velocity(self, x: torch.Tensor, tau: torch.Tensor,
                 cond: Dict[str, torch.Tensor]) -> torch.Tensor:
        return cond["ids"].view(-1, 4, 3) + 0.0 * x

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x


TEMPLATE = "Task: {instruction}, State: {state};\nAction: "
TEMPLATE_SAMPLES = [("press the red button", [0.1, -0.4, 1.9, -3.0]),
                    ("open the drawer", [0.0, 0.0, 0.0, 0.0])]


class TemplatePolicy(TokenPolicy):
    prompt_template: str
    prompt_state_input: str
    prompt_state_bins: int
    prompt_state_scale: List[float]
    prompt_state_offset: List[float]

    def __init__(self):
        super().__init__("template-test-policy", action_dim=10,
                         prompt_length=40)
        self.prompt_template = TEMPLATE
        self.prompt_state_input = "state"
        self.prompt_state_bins = 256
        self.prompt_state_scale = [0.5] * 4
        self.prompt_state_offset = [0.0] * 4

    @torch.jit.export
    def velocity(self, x: torch.Tensor, tau: torch.Tensor,
                 cond: Dict[str, torch.Tensor]) -> torch.Tensor:
        return cond["ids"].view(-1, 4, 10) + 0.0 * x


def expected_template_ids(sp) -> List[str]:
    lines = []
    for text, state in TEMPLATE_SAMPLES:
        normalized = np.clip(0.5 * np.array(state, dtype=np.float32), -1, 1)
        bins = np.digitize(normalized, np.linspace(-1, 1, 257)[:-1]) - 1
        prompt = TEMPLATE.replace("{instruction}", text).replace(
            "{state}", " ".join(str(b) for b in bins))
        ids = ([sp.bos_id()] + sp.encode(prompt))[:40]
        ids += [0] * (40 - len(ids))
        lines.append(text + "\t" + ",".join(map(str, state)) + "\t"
                     + " ".join(map(str, ids)))
    return lines


def main(out_dir: str) -> None:
    os.makedirs(out_dir, exist_ok=True)
    corpus = os.path.join(out_dir, "token_policy_corpus.txt")
    with open(corpus, "w") as f:
        f.write("\n".join(CORPUS * 20) + "\n")
    prefix = os.path.join(out_dir, "token_policy.spm")
    subprocess.run(["spm_train", f"--input={corpus}", f"--model_prefix={prefix}",
                    "--vocab_size=40", "--model_type=bpe",
                    "--character_coverage=1.0", "--minloglevel=2"],
                   check=True, stdout=subprocess.DEVNULL)
    sp = sentencepiece.SentencePieceProcessor(model_file=prefix + ".model")
    with open(os.path.join(out_dir, "token_policy_expected.tsv"), "w") as f:
        for text in SAMPLES:
            ids = ([sp.bos_id()] + sp.encode(text))[:PROMPT_LENGTH]
            ids += [0] * (PROMPT_LENGTH - len(ids))
            f.write(text + "\t" + " ".join(map(str, ids)) + "\n")
    torch.jit.save(torch.jit.script(TokenPolicy()),
                   os.path.join(out_dir, "token_policy.pt"))
    with open(os.path.join(out_dir, "template_policy_expected.tsv"), "w") as f:
        f.write("\n".join(expected_template_ids(sp)) + "\n")
    torch.jit.save(torch.jit.script(TemplatePolicy()),
                   os.path.join(out_dir, "template_policy.pt"))


if __name__ == "__main__":
    main(sys.argv[1])
