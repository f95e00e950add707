"""PerceptionRNN (training only): Obj_k = PerceptionRNN(k, F, Obj_{k-1}), Obj_0 = current objects.

Same shape of step as AgentRNN (the F projection computed once, the fed-back heatmap through a
3x3 conv, a per-step embedding, dilated blocks), with one output: the per-pixel logits of every
other dynamic object at future step k. It exists to make F carry the other agents' futures (a
multi-task signal); inference never runs it. Obj_{k-1} is fed back as its sigmoid.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from chauffeurnet.model.blocks import (
    PRIOR_LOGIT,
    DilatedBlock,
    StepConv,
    in_layout_of,
    pointwise_conv,
)


class PerceptionRNN(nn.Module):
    def __init__(
        self,
        feature_channels: int,
        width: int = 16,
        num_steps: int = 10,
        dilations: tuple[int, ...] = (2, 4),
    ) -> None:
        super().__init__()
        self.num_steps = num_steps
        self.from_features = nn.Conv2d(feature_channels, width, 1)
        self.from_previous = StepConv(1, width, num_steps)
        self.blocks = nn.Sequential(*[DilatedBlock(width, d) for d in dilations])
        self.head = nn.Conv2d(width, 1, 1)
        nn.init.constant_(self.head.bias, PRIOR_LOGIT)

    def forward(self, features: torch.Tensor, objects: torch.Tensor) -> torch.Tensor:
        """F [B, C_F, h, w], Obj_0 [B, 1, h, w] in [0, 1] -> Obj_1..N logits [B, N, h, w]."""
        base = self.from_features(features)  # [B, width, h, w]
        logits = []
        for k in range(self.num_steps):
            z = base + self.from_previous(in_layout_of(objects, base), k)
            step_logits = pointwise_conv(self.blocks(F.relu(z)), self.head)  # [B, 1, h, w]
            objects = torch.sigmoid(step_logits)
            logits.append(step_logits)
        return torch.cat(logits, dim=1)
