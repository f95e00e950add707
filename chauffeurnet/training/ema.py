"""Exponential moving average of the weights, the copy that validates, plans and is saved.

Closed-loop results of neighbouring checkpoints of one run differ by more than the open-loop
metric shows (a nudge pass rate moved 30 points between checkpoints 3,000 steps apart), so a
run can average its weights over the last ~1 / (1 - decay) steps: the average is what
``best.pt`` and ``last.pt`` hold under ``model``, and the raw weights, which the optimiser
continues from, go under ``train_model``.
"""

from __future__ import annotations

import copy

import torch
from torch import nn


class WeightAverage:
    """ema <- decay * ema + (1 - decay) * weights after every step; buffers too (BatchNorm's
    running statistics are averaged like the weights, integer counters are copied)."""

    def __init__(self, model: nn.Module, decay: float) -> None:
        if not 0.0 < decay < 1.0:
            raise ValueError(f"ema_decay={decay} must lie strictly between 0 and 1")
        self.decay = decay
        self.model = copy.deepcopy(model).eval()
        self.model.requires_grad_(False)

    @torch.no_grad()
    def update(self, model: nn.Module) -> None:
        averaged = self.model.state_dict()
        for name, value in model.state_dict().items():
            target = averaged[name]
            if target.is_floating_point():
                target.lerp_(value.detach(), 1.0 - self.decay)
            else:
                target.copy_(value)
