"""The baseline's classifier: 1 x 84 x 84 frame -> 7 logits (layers as in the baseline doc)."""

from __future__ import annotations

import torch
from torch import nn

from chauffeurnet.baselines.actions import NUM_CLASSES


class BCNet(nn.Module):
    """Three convolutions (BN, ELU, 2-D dropout), BN + dropout on 3136 features, fc 120, fc 7."""

    def __init__(self, num_classes: int = NUM_CLASSES, dropout: float = 0.5) -> None:
        super().__init__()
        self.features = nn.Sequential(
            nn.Conv2d(1, 32, 8, stride=4),  # [B, 32, 20, 20]
            nn.BatchNorm2d(32),
            nn.ELU(),
            nn.Dropout2d(dropout),
            nn.Conv2d(32, 64, 4, stride=2),  # [B, 64, 9, 9]
            nn.BatchNorm2d(64),
            nn.ELU(),
            nn.Dropout2d(dropout),
            nn.Conv2d(64, 64, 3, stride=1),  # [B, 64, 7, 7]
            nn.ELU(),
            nn.Flatten(),  # [B, 3136]
            nn.BatchNorm1d(64 * 7 * 7),
            nn.Dropout(dropout),
        )
        self.head = nn.Sequential(
            nn.Linear(64 * 7 * 7, 120),
            nn.ELU(),
            nn.BatchNorm1d(120),
            nn.Dropout(dropout),
            nn.Linear(120, num_classes),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x [B, 1, 84, 84] in [0, 1] -> logits [B, num_classes]."""
        return self.head(self.features(x))
