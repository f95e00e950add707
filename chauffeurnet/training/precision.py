"""Mixed precision: bf16 autocast for the forward pass, fp32 for the losses.

bf16 autocast is the fastest measured training setting on a CPU with native bf16 (AMX or
AVX512-BF16: 1.7x over fp32 eager) and the slowest on one without, where it is emulated (0.16x
of fp32 channels_last on an AVX2-only AMD EPYC; experiments/benchmarks/model_speed.py), so
``auto`` asks the hardware. The losses read fp32 copies so that the spatial softmax over 2500
cells and the small per-pixel means keep their precision.
"""

from __future__ import annotations

import contextlib
from dataclasses import fields, replace
from typing import TypeVar

import torch

PRECISIONS = ("fp32", "bf16")
CHOICES = ("auto", *PRECISIONS)
T = TypeVar("T")


def native_bf16(device: torch.device) -> bool:
    """Whether ``device`` computes in bf16 natively rather than by emulation."""
    if device.type == "cuda":
        return torch.cuda.is_bf16_supported(including_emulation=False)
    if device.type == "cpu":
        cpu = torch.cpu  # private probes, absent from some builds: then assume none
        return any(getattr(cpu, probe, lambda: False)()
                   for probe in ("_is_amx_tile_supported", "_is_avx512_bf16_supported"))
    return False


def resolve_precision(precision: str, device: torch.device) -> str:
    """``fp32`` or ``bf16``: as asked, or for ``auto`` bf16 where ``device`` has it natively."""
    if precision not in CHOICES:
        raise ValueError(f"precision={precision!r}; choose one of {CHOICES}")
    if precision == "auto":
        return "bf16" if native_bf16(device) else "fp32"
    return precision


def autocast(device: torch.device, precision: str) -> contextlib.AbstractContextManager:
    """The forward pass's autocast at a resolved precision (``resolve_precision``)."""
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
