"""Mixed precision: bf16 autocast for the forward pass, fp32 for the losses.

bf16 autocast is the fastest measured training setting on this CPU (1.7x over fp32 eager, see
experiments/benchmarks/model_speed.py); the losses read fp32 copies so that the spatial
softmax over 2500 cells and the small per-pixel means keep their precision.
"""

from __future__ import annotations

import contextlib
from dataclasses import fields, replace
from typing import TypeVar

import torch

PRECISIONS = ("fp32", "bf16")
T = TypeVar("T")


def autocast(device: torch.device, precision: str) -> contextlib.AbstractContextManager:
    if precision not in PRECISIONS:
        raise ValueError(f"precision={precision!r}; choose one of {PRECISIONS}")
    if precision == "fp32":
        return contextlib.nullcontext()
    return torch.autocast(device_type=device.type, dtype=torch.bfloat16)


def as_float(output: T) -> T:
    """A copy of a dataclass of tensors with every floating tensor in fp32."""
    changes = {}
    for f in fields(output):
        value = getattr(output, f.name)
        if isinstance(value, torch.Tensor) and value.is_floating_point():
            changes[f.name] = value.float()
    return replace(output, **changes)
