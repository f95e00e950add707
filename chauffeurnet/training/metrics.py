"""Open-loop metrics: L2 error of each predicted waypoint, and the constant-velocity yardstick."""

from __future__ import annotations

import torch

from rasterizer.frame import RasterConfig


def waypoint_l2_px(
    predicted_px: torch.Tensor,  # [B, N, 2] (col, row)
    target_px: torch.Tensor,  # [B, N, 2]
    valid: torch.Tensor,  # [B, N] bool
) -> tuple[torch.Tensor, torch.Tensor]:
    """Summed L2 error per waypoint [N] and the count of valid samples per waypoint [N]."""
    error = torch.linalg.vector_norm(predicted_px - target_px, dim=-1)  # [B, N]
    mask = valid.to(error.dtype)
    return (error * mask).sum(0), mask.sum(0)


def constant_velocity_px(speed_now_mps: torch.Tensor, raster: RasterConfig) -> torch.Tensor:
    """Waypoints [B, N, 2] of driving straight on at the current speed, in input pixels.

    Valid for unrotated rasters (validation), where the ego's heading points up the image.
    """
    steps = torch.arange(1, raster.future_steps + 1, dtype=speed_now_mps.dtype)
    ahead_px = speed_now_mps[:, None] * steps * raster.dt_s / raster.pixel_size_m  # [B, N]
    col = torch.full_like(ahead_px, raster.ego_pixel[0] + 0.5)
    row = raster.ego_pixel[1] + 0.5 - ahead_px
    return torch.stack([col, row], -1)
