"""The model memorises a tiny synthetic data set: the end-to-end check that gradients reach
every part that the waypoint depends on."""

from __future__ import annotations

import pytest
import torch

from chauffeurnet.losses import LossWeights, Targets, total_loss
from chauffeurnet.model import ChauffeurNet, model_preset
from chauffeurnet.model.heatmap import waypoint_cells

SIZE_PX, STRIDE, N = 64, 4, 10
EGO_COL_PX, EGO_ROW_PX = 32.0, 51.0  # the paper's (200, 320) of 400 x 400, scaled
PAST_POSES, AGENT_BOX = 16, 10


def straight_line_batch(speeds_px: list[float]) -> tuple[torch.Tensor, Targets]:
    """Each sample drives straight up at its own speed (pixels per 0.2 s step); the only cue of
    the speed is the spacing of the past poses, which the model must read."""
    b = len(speeds_px)
    raster = torch.zeros(b, 17, SIZE_PX, SIZE_PX, dtype=torch.uint8)
    steps = torch.arange(1, N + 1, dtype=torch.float32)
    waypoints_px = torch.zeros(b, N, 2)
    for i, v in enumerate(speeds_px):
        raster[i, AGENT_BOX, 48:56, 30:35] = 255
        for k in range(5):  # past poses behind the agent
            raster[i, PAST_POSES, round(EGO_ROW_PX + k * v), round(EGO_COL_PX)] = 255
        waypoints_px[i, :, 0] = EGO_COL_PX + 0.5
        waypoints_px[i, :, 1] = EGO_ROW_PX - v * steps
    grid = SIZE_PX // STRIDE
    cells, _, _ = waypoint_cells(waypoints_px, STRIDE, (grid, grid))
    ego_boxes = torch.nn.functional.one_hot(cells, grid * grid).float().view(b, N, grid, grid)
    targets = Targets(
        ego_boxes=ego_boxes,
        object_boxes=torch.zeros(b, N, grid, grid),
        road_mask=torch.ones(b, grid, grid),
        geometry_mask=torch.ones(b, grid, grid),
        waypoints_px=waypoints_px,
        headings_rad=torch.zeros(b, N),
        speeds_mps=torch.tensor(speeds_px)[:, None].expand(b, N) * 2.0,  # 0.4 m/px / 0.2 s
        valid=torch.ones(b, N, dtype=torch.bool),
    )
    return raster, targets


@pytest.fixture
def one_thread():
    """Batch-4 tensors of 16 x 16 cells are too small to split: one thread is ~2x faster here
    and does not fight other processes for the cores."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.mark.usefixtures("one_thread")
def test_overfits_four_straight_lines() -> None:
    torch.manual_seed(0)
    model = ChauffeurNet(**model_preset("tiny"), with_perception=False, with_road_mask=False)
    raster, targets = straight_line_batch([1.0, 1.7, 2.4, 3.1])
    optimizer = torch.optim.Adam(model.parameters(), lr=3e-3)
    weights = LossWeights(environment=0.0)
    imitation_weight = torch.ones(4)
    history = []
    for _ in range(200):
        out = model(raster, targets.waypoints_px)
        loss, logs = total_loss(out, targets, weights, imitation_weight)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        history.append(logs["waypoint"].item())
    assert history[-1] < history[0] / 20, (history[0], history[-1])
    model.eval()
    with torch.inference_mode():
        planned = model(raster).waypoints_px
    # a cell is 4 px: within one cell of the target, at every step, every sample
    assert (planned - targets.waypoints_px).norm(dim=-1).max() < STRIDE, planned
