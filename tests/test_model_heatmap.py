"""The heatmap grid: target cells, decoding and the meta head's 3x3 read-out."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from chauffeurnet.model import decode_waypoints, waypoint_cells
from chauffeurnet.model.heatmap import gather_patches, pool_to_grid


def test_waypoint_cells_and_subpixel() -> None:
    waypoints_px = torch.tensor([[[10.0, 6.5], [-1.0, 3.0], [63.9, 0.0]]])  # [1, 3, 2]
    cells, subpixel, in_grid = waypoint_cells(waypoints_px, stride=4, grid_hw=(16, 16))
    assert cells.tolist() == [[1 * 16 + 2, 0 * 16 + 0, 0 * 16 + 15]]
    torch.testing.assert_close(subpixel[0, 0], torch.tensor([0.5, 0.625]))
    assert in_grid.tolist() == [[True, False, True]]


def test_decode_inverts_waypoint_cells() -> None:
    g = torch.Generator().manual_seed(0)
    waypoints_px = torch.rand(3, 10, 2, generator=g) * 64  # [B, N, 2]
    cells, subpixel, _ = waypoint_cells(waypoints_px, 4, (16, 16))
    logits = F.one_hot(cells, 256).float().view(3, 10, 16, 16) * 10.0
    torch.testing.assert_close(decode_waypoints(logits, subpixel, 4), waypoints_px)


def test_gather_patches_is_a_3x3_window_with_zero_border() -> None:
    g = torch.Generator().manual_seed(0)
    x = torch.randn(3, 4, 5, 6, generator=g)
    cells = torch.tensor([0, 14, 29])  # a corner, the interior, the last cell
    padded = F.pad(x, (1, 1, 1, 1))
    patches = gather_patches(x, cells)
    for b, cell in enumerate(cells.tolist()):
        row, col = divmod(cell, 6)
        assert torch.equal(patches[b], padded[b, :, row : row + 3, col : col + 3].flatten())


def test_pool_to_grid_keeps_single_pixels() -> None:
    channel = torch.zeros(1, 8, 8)
    channel[0, 5, 2] = 0.5
    grid = pool_to_grid(channel, 4)  # [1, 1, 2, 2]
    assert grid[0, 0].tolist() == [[0.0, 0.0], [0.5, 0.0]]
