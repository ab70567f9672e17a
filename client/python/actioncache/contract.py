"""The model contract's metadata attributes, written once for every Python
model writer: set_contract_attributes() puts them on a torch.nn.Module
with the TorchScript types the server reads, before torch.jit.script.
The C++ writers' twin is SetContractAttributes
(server/engine/include/actioncache/engine/model_contract.h); both write
the same attributes with the same types.

    # in a torch.nn.Module's __init__, after super().__init__():
    set_contract_attributes(self, ModelContract(
        model_name="my-policy", action_horizon=4, action_dim=2,
        num_steps=10, time_convention="noise_at_1",
        observation_spec=[("state", "float32", [4])]))
"""
import dataclasses
from typing import Dict, List, Tuple

import torch

ObservationSpec = List[Tuple[str, str, List[int]]]

# The contract's attributes and their TorchScript types, in the order the
# C++ helper registers them.
ATTRIBUTE_TYPES = {
    "model_name": str,
    "action_horizon": int,
    "action_dim": int,
    "num_steps": int,
    "time_convention": str,
    "observation_spec": ObservationSpec,
}


@dataclasses.dataclass
class ModelContract:
    """The contract's required attributes, by their attribute names."""
    model_name: str
    action_horizon: int                 # H
    action_dim: int                     # A, the width velocity() sees
    num_steps: int                      # N
    time_convention: str                # "noise_at_0" or "noise_at_1"
    # (name, dtype name, shape without B) per input
    observation_spec: ObservationSpec


def declare_attribute_types(module: torch.nn.Module,
                            types: Dict[str, object]) -> None:
    """Gives `module`'s attributes named in `types` those TorchScript types
    (needed where a value alone does not tell, e.g. an empty list), beside
    the annotations of its classes: torch.jit.script reads the most
    derived class's annotations only, so they are merged here."""
    merged = {}
    for cls in reversed(type(module).__mro__):
        if issubclass(cls, torch.nn.Module) and cls is not torch.nn.Module:
            merged.update(cls.__dict__.get("__annotations__", {}))
    merged.update(module.__dict__.get("__annotations__", {}))
    merged.update(types)
    module.__dict__["__annotations__"] = merged


def set_contract_attributes(module: torch.nn.Module,
                            contract: ModelContract) -> None:
    """Sets `contract`'s attributes on `module` (typed for torch.jit.script).
    Raises ValueError where H, A or N is below 1 or the time convention is
    neither "noise_at_0" nor "noise_at_1"."""
    if min(contract.action_horizon, contract.action_dim,
           contract.num_steps) < 1:
        raise ValueError("action_horizon, action_dim and num_steps must be >= 1")
    if contract.time_convention not in ("noise_at_0", "noise_at_1"):
        raise ValueError(f"unknown time_convention '{contract.time_convention}'")
    module.model_name = str(contract.model_name)
    module.action_horizon = int(contract.action_horizon)
    module.action_dim = int(contract.action_dim)
    module.num_steps = int(contract.num_steps)
    module.time_convention = str(contract.time_convention)
    module.observation_spec = [(str(n), str(d), [int(x) for x in shape])
                               for n, d, shape in contract.observation_spec]
    declare_attribute_types(module, ATTRIBUTE_TYPES)
