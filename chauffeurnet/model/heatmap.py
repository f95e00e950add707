"""The heatmap grid shared by the model and the losses.

A heatmap of stride s covers the input raster with cells of s x s input pixels: cell (col, row)
spans input pixels [col * s, (col + 1) * s) x [row * s, (row + 1) * s). A waypoint at input pixel
(u, v) (column, row, the rasterizer's pixel frame) falls in cell (floor(u / s), floor(v / s)) and
its sub-pixel part is (u / s - floor(u / s), v / s - floor(v / s)), in cell units, in [0, 1).
The meta head's offset is relative to the cell it reads out, which need not be the waypoint's
own cell (see ``jitter_cells``): then it lies in [-1, 2). Cells are flattened row-major:
index = row * w + col.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F


def to_float_raster(raster: torch.Tensor) -> torch.Tensor:
    """uint8 raster [B, C, H, W] (what the data loader carries, 4x lighter) -> float in [0, 1]."""
    if raster.dtype == torch.uint8:
        return raster.float().div_(255.0)
    return raster


def pool_to_grid(channel: torch.Tensor, stride: int) -> torch.Tensor:
    """[B, H, W] -> [B, 1, H/s, W/s] by max-pooling, so a one-pixel past pose survives."""
    return F.max_pool2d(channel.unsqueeze(1), kernel_size=stride, stride=stride)


def waypoint_cells(
    waypoints_px: torch.Tensor, stride: int, grid_hw: tuple[int, int]
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Target cells of waypoints [B, N, 2] (col, row) in input pixels.

    Returns flat cell indices [B, N] (clamped into the grid so they can index it), the sub-pixel
    parts [B, N, 2] in cell units, and in_grid [B, N] (False where the waypoint is off the map:
    such a step has no cell to supervise).
    """
    h, w = grid_hw
    scaled = waypoints_px / stride  # [B, N, 2] in cell units
    cell = torch.floor(scaled)
    subpixel = scaled - cell
    col, row = cell[..., 0].long(), cell[..., 1].long()
    in_grid = (col >= 0) & (col < w) & (row >= 0) & (row < h)
    flat = row.clamp(0, h - 1) * w + col.clamp(0, w - 1)
    return flat, subpixel, in_grid


MAX_OFFSET_CELLS = 1.0
"""How far beyond its read-out cell a waypoint may be decoded, in cells on each side: the
offset is clamped to [-1, 2), so a waypoint stays within the 3 x 3 patch the meta head sees."""


def cell_coordinates(cells: torch.Tensor, grid_hw: tuple[int, int]) -> torch.Tensor:
    """Flat cells [...] -> (col, row) [..., 2] float, in cell units."""
    w = grid_hw[1]
    return torch.stack([cells % w, torch.div(cells, w, rounding_mode="floor")], dim=-1).float()


def jitter_cells(
    cells: torch.Tensor, grid_hw: tuple[int, int], generator: torch.Generator | None = None
) -> torch.Tensor:
    """Each flat cell moved to one of its 3 x 3 neighbours (itself included), uniformly, clamped
    into the grid: the training read-out of the meta head, so that its offset is learnt for
    the cells around the waypoint that the arg-max may pick at inference. The draws come from
    ``generator`` (a CPU one; the training loop seeds one per step, so a resumed run draws the
    same) or from torch's global generator."""
    h, w = grid_hw
    coords = cell_coordinates(cells, grid_hw).long()
    shift = torch.randint(-1, 2, tuple(coords.shape), generator=generator)
    moved = coords + shift.to(cells.device)
    col, row = moved[..., 0].clamp(0, w - 1), moved[..., 1].clamp(0, h - 1)
    return row * w + col


def decode_waypoints(
    readout_cells: torch.Tensor, subpixel: torch.Tensor, stride: int, grid_hw: tuple[int, int]
) -> torch.Tensor:
    """Read-out cell [B, N] (the arg-max at inference) plus its offset [B, N, 2] (cell units,
    clamped to [-1, 2), then into the map) -> waypoints [B, N, 2] (col, row) in input pixels,
    float32 (bf16 would round to ~1 px)."""
    offset = subpixel.float().clamp(-MAX_OFFSET_CELLS, 1.0 + MAX_OFFSET_CELLS)
    cells = cell_coordinates(readout_cells, grid_hw) + offset  # [B, N, 2] cell units
    h, w = grid_hw
    size = torch.tensor([w, h], device=cells.device, dtype=cells.dtype)
    return torch.minimum(cells.clamp(min=0.0), size) * stride


def gather_patches(features: torch.Tensor, cells: torch.Tensor) -> torch.Tensor:
    """The 3 x 3 neighbourhood (zeros beyond the border) of one flat cell per example.

    features [B, C, h, w], cells [B] -> [B, C * 9], ordered (channel, row, col): the input of a
    3x3 conv evaluated at that cell alone, with its weight flattened the same way. Indexes only
    the 9 cells, rather than padding the whole map at every recurrent step.
    """
    b, c, h, w = features.shape
    offsets = torch.arange(-1, 2, device=features.device)
    rows = (cells // w)[:, None, None] + offsets[None, :, None]  # [B, 3, 1]
    cols = (cells % w)[:, None, None] + offsets[None, None, :]  # [B, 1, 3]
    inside = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)  # [B, 3, 3]
    flat_cells = (rows.clamp(0, h - 1) * w + cols.clamp(0, w - 1)).view(b, 9)  # [B, 9]
    # Indexed through the [B, h*w, C] view, a view only when ``features`` is channels_last:
    # the backward then scatters into a channels_last gradient too. Indexing [B, C, h, w]
    # directly gave an NCHW one, and every later backward op of the unrolled RNN mixed the two
    # layouts (a ReLU backward 20x slower than on one layout).
    by_cell = features.permute(0, 2, 3, 1).reshape(b, h * w, c)
    batch = torch.arange(b, device=features.device)[:, None]
    patch = by_cell[batch, flat_cells] * inside.view(b, 9, 1).to(features.dtype)  # [B, 9, C]
    return patch.transpose(1, 2).flatten(1)
