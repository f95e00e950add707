"""FeatureNet: the rendered input raster -> a feature map F at the heatmap stride.

The paper only says "convolutional, large receptive field, skip connections". Ours is a small
FPN-style encoder-decoder chosen for CPU throughput:

- a patchify stem (kernel = stride = ``stride``) lands directly on the heatmap grid. Every input
  pixel still reaches the stem (it is a full linear map of each patch), so the thin lines and
  single-pixel past poses of the raster are not skipped by striding;
- ``len(widths)`` levels, each halving the resolution (level 0 stays at the stem's resolution)
  with ``blocks`` residual 3x3 blocks; at the cpu preset the deepest level sees the whole
  200 x 200 px input, so the receptive field covers the field of view;
- a top-down decoder adds each deeper level, upsampled, to a 1x1 lateral projection of the
  shallower one (the skip connections), then one 3x3 conv smooths the result at stride ``stride``.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def conv_bn_relu(
    in_channels: int, out_channels: int, kernel: int = 3, stride: int = 1
) -> nn.Sequential:
    """The one conv building block of FeatureNet (bias folded into BatchNorm)."""
    return nn.Sequential(
        nn.Conv2d(in_channels, out_channels, kernel, stride, padding=kernel // 2, bias=False),
        nn.BatchNorm2d(out_channels),
        nn.ReLU(inplace=True),
    )


class ResidualBlock(nn.Module):
    """Two 3x3 convs with an identity shortcut."""

    def __init__(self, channels: int) -> None:
        super().__init__()
        self.conv1 = conv_bn_relu(channels, channels)
        self.conv2 = nn.Sequential(
            nn.Conv2d(channels, channels, 3, padding=1, bias=False), nn.BatchNorm2d(channels)
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(x + self.conv2(self.conv1(x)))


class FeatureNet(nn.Module):
    """Raster [B, C_in, H, W] float -> F [B, out_channels, H/stride, W/stride].

    Args:
        in_channels: raster channels (17 for the project's contract).
        widths: channels of each encoder level; level i runs at stride ``stride * 2**i``.
        blocks: residual blocks per level (the depth knob).
        stride: output stride = heatmap stride; H and W must be divisible by it.
        out_channels: channels of F.
    """

    def __init__(
        self,
        in_channels: int,
        widths: tuple[int, ...] = (32, 48, 64, 96),
        blocks: int = 1,
        stride: int = 4,
        out_channels: int = 32,
    ) -> None:
        super().__init__()
        if stride < 1 or not widths:
            raise ValueError(f"need stride >= 1 and at least one level, got {stride}, {widths}")
        self.stride = stride
        self.out_channels = out_channels
        self.stem = conv_bn_relu(in_channels, widths[0], kernel=stride, stride=stride)
        # the stem has kernel == stride, so padding must be 0 (conv_bn_relu pads kernel // 2)
        self.stem[0].padding = (0, 0)
        levels = []
        for i, width in enumerate(widths):
            down = [] if i == 0 else [conv_bn_relu(widths[i - 1], width, stride=2)]
            levels.append(nn.Sequential(*down, *[ResidualBlock(width) for _ in range(blocks)]))
        self.levels = nn.ModuleList(levels)
        self.laterals = nn.ModuleList(nn.Conv2d(w, out_channels, 1) for w in widths)
        self.smooth = conv_bn_relu(out_channels, out_channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h, w = x.shape[-2:]
        if h % self.stride or w % self.stride:
            raise ValueError(f"raster {h}x{w} is not divisible by the stride {self.stride}")
        feats = []
        y = self.stem(x)  # [B, widths[0], H/s, W/s]
        for level in self.levels:
            y = level(y)
            feats.append(y)
        top = self.laterals[-1](feats[-1])
        for lateral, feat in zip(self.laterals[-2::-1], feats[-2::-1], strict=True):
            # nearest upsampling to the exact lateral size: odd sizes (13 -> 25) round up
            top = lateral(feat) + F.interpolate(top, size=feat.shape[-2:], mode="nearest")
        return self.smooth(top)  # [B, out_channels, H/s, W/s]
