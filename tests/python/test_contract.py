"""The model contract's attributes as the two helpers write them: the C++
one (SetContractAttributes, model_contract.h) in the C++ test policy and
the Python one (actioncache/contract.py) in its twin write the same
attributes with the same TorchScript types and values; every model writer
in the tree writes that set. The backend reads both files alike
(torchscript_backend_test). Needs AC_BUILD_DIR for the built test models."""
import os
import re
import zipfile
from typing import Dict, List

import pytest
import torch

from actioncache.contract import (ATTRIBUTE_TYPES, ModelContract,
                                  set_contract_attributes)

BUILD = os.environ.get("AC_BUILD_DIR", "")
MODELS = os.path.join(BUILD, "tests", "models")
ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
needs_build = pytest.mark.skipif(not BUILD, reason="AC_BUILD_DIR not set")


def class_attributes(path: str) -> Dict[str, str]:
    """The top module's attributes and their TorchScript types, as
    torch.jit.save wrote its class into the file's code."""
    qualified = torch.jit.load(path)._c._type().qualified_name()
    module, cls = qualified.rsplit(".", 1)
    code = "code/" + module.replace(".", "/") + ".py"
    with zipfile.ZipFile(path) as z:
        name = next(n for n in z.namelist() if n.endswith(code))
        source = z.read(name).decode()
    body = source.split(f"class {cls}(Module):\n", 1)[1]
    out = {}
    for line in body.splitlines():
        if not line.startswith("  ") or line.startswith("  def "):
            break
        m = re.match(r"  (\w+) : (.+)$", line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def contract_attributes(path: str) -> Dict[str, str]:
    """Those attributes that are not tensors nor torch.nn.Module's own."""
    return {n: t for n, t in class_attributes(path).items()
            if t != "Tensor" and n != "training" and not n.startswith("_")}


def contract_values(path: str) -> Dict[str, object]:
    m = torch.jit.load(path)
    return {n: getattr(m, n) for n in ATTRIBUTE_TYPES}


class Twin(torch.nn.Module):
    """A module with attributes of its own beside the contract's."""
    vocab: List[str]

    def __init__(self, contract: ModelContract):
        super().__init__()
        self.vocab = []
        set_contract_attributes(self, contract)

    @torch.jit.export
    def encode(self, obs: Dict[str, torch.Tensor],
               instruction: str) -> Dict[str, torch.Tensor]:
        return {"key_source": obs["state"]}

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x


@needs_build
def test_both_helpers_write_the_same_attributes():
    cpp = os.path.join(MODELS, "cpp_policy.pt")
    python = os.path.join(MODELS, "contract_twin.pt")
    assert contract_attributes(cpp) == contract_attributes(python)
    assert list(contract_attributes(cpp)) == list(ATTRIBUTE_TYPES)
    assert contract_attributes(cpp)["observation_spec"] == \
        "List[Tuple[str, str, List[int]]]"
    assert contract_values(cpp) == contract_values(python)


@needs_build
def test_every_model_writer_writes_the_contract_so():
    expected = contract_attributes(os.path.join(MODELS, "cpp_policy.pt"))
    paths = [os.path.join(MODELS, "python_policy.pt"),
             os.path.join(MODELS, "state_key_liar.pt"),
             os.path.join(ROOT, "models", "demo_policy.pt")]
    paths += [p for p in (os.path.join(MODELS, "token_policy.pt"),
                          os.path.join(MODELS, "reference_vla.pt"),
                          os.path.join(BUILD, "bench", "bench_policy.pt"))
              if os.path.exists(p)]
    for path in paths:
        written = contract_attributes(path)
        assert {n: written.get(n) for n in expected} == expected, path


def test_the_helper_types_an_empty_spec_beside_a_modules_own_attributes(
        tmp_path):
    path = str(tmp_path / "empty_spec.pt")
    torch.jit.save(torch.jit.script(Twin(ModelContract(
        model_name="m", action_horizon=2, action_dim=3, num_steps=4,
        time_convention="noise_at_0", observation_spec=[]))), path)
    written = class_attributes(path)
    assert written["observation_spec"] == "List[Tuple[str, str, List[int]]]"
    assert written["vocab"] == "List[str]"
    m = torch.jit.load(path)
    assert (m.model_name, m.action_horizon, m.observation_spec) == ("m", 2, [])


@pytest.mark.parametrize("field, value", [
    ("action_horizon", 0), ("action_dim", 0), ("num_steps", -1),
    ("time_convention", "noise_at_2")])
def test_the_helper_refuses_what_the_server_would(field, value):
    contract = ModelContract(
        model_name="m", action_horizon=2, action_dim=3, num_steps=4,
        time_convention="noise_at_1", observation_spec=[])
    setattr(contract, field, value)
    with pytest.raises(ValueError):
        set_contract_attributes(torch.nn.Module(), contract)
