"""Light building blocks of the recurrent heads, which run N = 10 times per planning step."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def in_layout_of(t: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    """``t`` in ``like``'s memory layout, with channels_last strides even for a one-channel map.

    PyTorch counts a [B, 1, h, w] map as contiguous in both layouts, but a convolution of one
    with NCHW strides gives an NCHW output, and adding that to a channels_last map (and every
    backward op after it) mixes the two layouts, which measured up to 20x slower per op.
    """
    if not (like.is_contiguous(memory_format=torch.channels_last) and like.shape[1] > 1):
        return t
    if t.is_contiguous(memory_format=torch.channels_last) and t.stride(1) == 1:
        return t
    return torch.empty_like(t, memory_format=torch.channels_last).copy_(t)


def pointwise_conv(x: torch.Tensor, conv: nn.Conv2d) -> torch.Tensor:
    """``conv`` (1 x 1) as a matmul over the [B, h, w, C] view of a channels_last ``x``; the
    output [B, out, h, w] has channels_last strides and the gradient it passes back to ``x`` is
    channels_last too, also when the gradients of its output channels come back as NCHW
    slices (a stack or cat of the per-step heads), which a Conv2d would mix with ``x``'s."""
    out = F.linear(x.permute(0, 2, 3, 1), conv.weight.flatten(1), conv.bias)  # [B, h, w, out]
    return out.permute(0, 3, 1, 2)


class DilatedBlock(nn.Module):
    """Residual dilated 3x3 conv: the dilation lets two blocks reach the next waypoint (up to
    ~6 m, ~4 cells of 1.6 m, per 0.2 s step on a highway) at the cost of one conv each.

    Dense, not depthwise-separable: at these widths (16 channels, 50 x 50 grid) the step is
    memory-bound, and measured on the 2-core CPU (channels_last, forward + backward, batch 16) a
    dense 3x3 took 4.2 ms against 7.6 ms for depthwise 3x3 + pointwise 1x1, despite 4x the FLOPs.
    """

    def __init__(self, channels: int, dilation: int) -> None:
        super().__init__()
        self.conv = nn.Conv2d(channels, channels, 3, padding=dilation, dilation=dilation)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + F.relu(self.conv(x))


class StepConv(nn.Module):
    """3x3 conv of the fed-back heatmaps with a learned bias per step k: the step embedding e_k
    (the same as one-hot planes of k through a 1x1 conv), folded into the conv's bias so that it
    costs no extra full-map add in a loop that runs N times per sample."""

    def __init__(self, in_channels: int, out_channels: int, num_steps: int) -> None:
        super().__init__()
        self.conv = nn.Conv2d(in_channels, out_channels, 3, padding=1, bias=False)
        self.step_bias = nn.Parameter(torch.zeros(num_steps, out_channels))

    def forward(self, x: torch.Tensor, k: int) -> torch.Tensor:
        return F.conv2d(x, self.conv.weight, self.step_bias[k], padding=1)


PRIOR_LOGIT = -4.0
"""Initial bias of per-pixel sigmoid heads whose positives are rare (boxes, objects): sigmoid(-4)
= 0.018, so training does not start with every pixel at 0.5, which would swamp the mean-over-pixel
BCE and the environment losses in the first steps (the focal-loss prior trick)."""
