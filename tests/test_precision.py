"""Training precision: ``auto`` takes bf16 only where the device computes it natively (emulated
bf16 ran at 0.16x of fp32 on an AVX2-only CPU), and a bad value names the option."""

from __future__ import annotations

import pytest
import torch

from chauffeurnet.training import precision


@pytest.mark.parametrize("amx,avx512_bf16,expected", [
    (False, False, "fp32"), (True, False, "bf16"), (False, True, "bf16")])
def test_auto_asks_the_cpu_for_native_bf16(monkeypatch, amx, avx512_bf16, expected):
    monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: amx, raising=False)
    monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda: avx512_bf16,
                        raising=False)
    assert precision.resolve_precision("auto", torch.device("cpu")) == expected


def test_a_cpu_build_without_the_probes_trains_in_fp32(monkeypatch):
    monkeypatch.delattr(torch.cpu, "_is_amx_tile_supported", raising=False)
    monkeypatch.delattr(torch.cpu, "_is_avx512_bf16_supported", raising=False)
    assert precision.resolve_precision("auto", torch.device("cpu")) == "fp32"


def test_an_explicit_precision_is_kept_and_a_bad_one_named():
    cpu = torch.device("cpu")
    assert precision.resolve_precision("bf16", cpu) == "bf16"
    assert precision.resolve_precision("fp32", cpu) == "fp32"
    with pytest.raises(ValueError, match=r"precision='fp16'.*auto"):
        precision.resolve_precision("fp16", cpu)
