"""Road Mask Net (training only): a small conv net on F -> drivable-area logits.

Like PerceptionRNN it is an auxiliary task that makes F encode where the road is; inference never
runs it.
"""

from __future__ import annotations

import torch
from torch import nn


class RoadMaskNet(nn.Module):
    def __init__(self, feature_channels: int, width: int = 16) -> None:
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(feature_channels, width, 3, padding=1),
            nn.ReLU(inplace=True),
            nn.Conv2d(width, 1, 1),
        )

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        """F [B, C_F, h, w] -> road logits [B, h, w]."""
        return self.net(features).squeeze(1)
