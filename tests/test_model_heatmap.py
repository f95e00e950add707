"""The heatmap grid: target cells, decoding and the meta head's 3x3 read-out."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from chauffeurnet.model import decode_waypoints, waypoint_cells
from chauffeurnet.model.heatmap import gather_patches, jitter_cells, pool_to_grid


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
    torch.testing.assert_close(decode_waypoints(cells, subpixel, 4, (16, 16)), waypoints_px)


def test_decode_from_a_neighbour_cell_reaches_the_waypoint_but_not_beyond() -> None:
    waypoint_px = torch.tensor([[[9.0, 5.0]]])  # cell (2, 1), offset (0.25, 0.25)
    left_cell = torch.tensor([[1 * 16 + 1]])  # the arg-max one cell to the left
    offset = torch.tensor([[[1.25, 0.25]]])  # measured from that cell
    torch.testing.assert_close(decode_waypoints(left_cell, offset, 4, (16, 16)), waypoint_px)
    far = torch.tensor([[[5.0, -3.0]]])  # clamped to [-1, 2): within the 3 x 3 patch
    torch.testing.assert_close(
        decode_waypoints(left_cell, far, 4, (16, 16)), torch.tensor([[[12.0, 0.0]]])
    )


def test_jitter_cells_stays_in_the_neighbourhood_and_the_grid() -> None:
    torch.manual_seed(0)
    cells = torch.tensor([0, 5 * 16 + 7, 255]).repeat(500)  # a corner, the interior, a corner
    moved = jitter_cells(cells, (16, 16))
    d_row = torch.div(moved, 16, rounding_mode="floor") - torch.div(
        cells, 16, rounding_mode="floor"
    )
    d_col = moved % 16 - cells % 16
    assert d_row.abs().max() <= 1 and d_col.abs().max() <= 1
    assert (moved >= 0).all() and (moved < 256).all()
    interior = moved[1::3]
    assert len(set(interior.tolist())) == 9  # every neighbour is drawn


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
