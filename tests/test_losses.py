"""Each loss on hand-built tensors; total_loss weighting and imitation dropout."""

from __future__ import annotations

import math

import pytest
import torch

from chauffeurnet.losses import (
    ENVIRONMENT_TERMS,
    IMITATION_TERMS,
    LossWeights,
    Targets,
    box_loss,
    collision_loss,
    geometry_loss,
    heading_loss,
    imitation_keep_mask,
    on_road_loss,
    perception_loss,
    road_mask_loss,
    speed_loss,
    subpixel_loss,
    total_loss,
    waypoint_loss,
)
from chauffeurnet.model import ChauffeurNetOutput

B, N, H, W, S = 2, 3, 8, 8, 4  # heatmap 8 x 8 at stride 4: a 32 x 32 px raster
FAR = 30.0  # |logit| at which sigmoid is 0 or 1 to float precision


def box_at(rows: slice, cols: slice) -> torch.Tensor:
    """Logits [B, N, H, W]: the same box at every step, FAR outside."""
    logits = torch.full((B, N, H, W), -FAR)
    logits[:, :, rows, cols] = FAR
    return logits.requires_grad_()


def all_valid() -> torch.Tensor:
    return torch.ones(B, N, dtype=torch.bool)


def test_waypoint_loss_values_and_validity() -> None:
    waypoints_px = torch.tensor([[9.0, 5.0]]).expand(B, N, 2)  # cell (col 2, row 1)
    logits = torch.zeros(B, N, H, W, requires_grad=True)
    uniform = waypoint_loss(logits, waypoints_px, all_valid(), S)
    torch.testing.assert_close(uniform, torch.full((B,), N * math.log(H * W)))
    peaked = torch.full((B, N, H, W), -FAR)
    peaked[:, :, 1, 2] = FAR
    assert waypoint_loss(peaked, waypoints_px, all_valid(), S).max() < 1e-6
    wrong = torch.full((B, N, H, W), -FAR)
    wrong[:, :, 2, 1] = FAR  # the transposed cell
    assert waypoint_loss(wrong, waypoints_px, all_valid(), S).min() > N * FAR
    valid = torch.tensor([[True, False, False], [True, True, True]])
    torch.testing.assert_close(
        waypoint_loss(logits, waypoints_px, valid, S), uniform * torch.tensor([1 / 3, 1.0])
    )
    off_map = waypoints_px.clone()
    off_map[0, :, 0] = -3.0
    torch.testing.assert_close(
        waypoint_loss(logits, off_map, all_valid(), S), uniform * torch.tensor([0.0, 1.0])
    )
    uniform.sum().backward()
    # the gradient of a cross-entropy: softmax - one-hot, negative only at the target cell
    assert logits.grad[0, 0, 1, 2] < 0 and (logits.grad[0, 0].flatten()[:10] > 0).all()


def test_subpixel_loss() -> None:
    waypoints_px = torch.tensor([[9.0, 5.0]]).expand(B, N, 2)  # offsets (0.25, 0.25)
    own_cell = torch.full((B, N), 1 * W + 2)  # cell (col 2, row 1)
    exact = torch.full((B, N, 2), 0.25, requires_grad=True)
    assert subpixel_loss(exact, own_cell, waypoints_px, all_valid(), S, (H, W)).abs().max() < 1e-7
    off = torch.tensor([0.75, 0.0]).expand(B, N, 2)
    torch.testing.assert_close(
        subpixel_loss(off, own_cell, waypoints_px, all_valid(), S, (H, W)),
        torch.full((B,), N * 0.75),
    )
    # read out one cell up and left: the same waypoint is offset (1.25, 1.25) from there
    neighbour = own_cell - W - 1
    reach = torch.full((B, N, 2), 1.25)
    assert subpixel_loss(reach, neighbour, waypoints_px, all_valid(), S, (H, W)).abs().max() < 1e-6


def test_heading_loss_wraps_angles() -> None:
    pred = torch.full((B, N), math.pi - 0.01, requires_grad=True)
    target = torch.full((B, N), -math.pi + 0.01)
    loss = heading_loss(pred, target, all_valid())
    torch.testing.assert_close(loss, torch.full((B,), N * 0.02), atol=1e-5, rtol=1e-4)
    loss.sum().backward()
    # going up from pi - 0.01 brings the heading closer to -pi + 0.01
    assert (pred.grad < 0).all()
    assert heading_loss(target + 2 * math.pi, target, all_valid()).max() < 1e-5


def test_speed_loss() -> None:
    pred = torch.tensor([[10.0, 12.0, 9.0], [0.0, 0.0, 0.0]])
    target = torch.full((B, N), 10.0)
    valid = torch.tensor([[True, True, True], [True, False, False]])
    torch.testing.assert_close(speed_loss(pred, target, valid), torch.tensor([3.0, 10.0]))


def test_box_loss_is_mean_pixel_bce() -> None:
    target = torch.zeros(B, N, H, W)
    target[:, :, 2:4, 3:5] = 1.0
    assert box_loss(box_at(slice(2, 4), slice(3, 5)), target, all_valid()).max() < 1e-6
    shifted = box_loss(box_at(slice(4, 6), slice(3, 5)), target, all_valid())
    # 8 wrong cells out of 64, each costing ~FAR, at N steps
    torch.testing.assert_close(shifted, torch.full((B,), N * 8 * FAR / (H * W)))


def test_collision_loss_zero_without_overlap_and_grad_on_overlap() -> None:
    objects = torch.zeros(B, N, H, W)
    objects[:, :, 0:2, 0:2] = 1.0
    apart = box_at(slice(4, 6), slice(4, 6))
    assert collision_loss(apart, objects, all_valid()).max() < 1e-9
    logits = torch.zeros(B, N, H, W, requires_grad=True)  # sigmoid 0.5 everywhere
    loss = collision_loss(logits, objects, all_valid())
    torch.testing.assert_close(loss, torch.full((B,), N * 0.5 * 4 / (H * W)))
    loss.sum().backward()
    assert (logits.grad[objects > 0] > 0).all() and (logits.grad[objects == 0] == 0).all()


def test_on_road_and_geometry_penalise_only_outside_the_mask() -> None:
    mask = torch.zeros(B, H, W)
    mask[:, :, 2:6] = 1.0  # columns 2..5: road / path
    for loss_fn in (on_road_loss, geometry_loss):
        inside = box_at(slice(3, 5), slice(3, 5))
        assert loss_fn(inside, mask, all_valid()).max() < 1e-9
        half_out = box_at(slice(3, 5), slice(5, 7))  # column 6 is outside
        torch.testing.assert_close(
            loss_fn(half_out, mask, all_valid()), torch.full((B,), N * 2 / (H * W))
        )
        logits = torch.zeros(B, N, H, W, requires_grad=True)
        loss_fn(logits, mask, all_valid()).sum().backward()
        outside = (mask == 0).unsqueeze(1).expand(B, N, H, W)
        assert (logits.grad[outside] > 0).all() and (logits.grad[~outside] == 0).all()


def test_road_mask_and_perception_bce() -> None:
    road = torch.zeros(B, H, W)
    road[:, :, :4] = 1.0
    perfect = (road * 2 - 1) * FAR
    assert road_mask_loss(perfect, road).max() < 1e-6
    torch.testing.assert_close(
        road_mask_loss(torch.zeros(B, H, W), road), torch.full((B,), math.log(2))
    )
    objects = torch.zeros(B, N, H, W)
    objects[:, :, 5, 5] = 1.0
    valid = torch.tensor([[True, True, False], [True, True, True]])
    torch.testing.assert_close(
        perception_loss(torch.zeros(B, N, H, W), objects, valid),
        torch.tensor([2.0, 3.0]) * math.log(2),
    )


def hand_built(requires_grad: bool = True) -> tuple[ChauffeurNetOutput, Targets]:
    g = torch.Generator().manual_seed(0)
    outputs = ChauffeurNetOutput(
        waypoint_logits=torch.randn(B, N, H, W, generator=g),
        box_logits=torch.randn(B, N, H, W, generator=g),
        subpixel=torch.rand(B, N, 2, generator=g),
        readout_cells=torch.randint(0, H * W, (B, N), generator=g),
        heading_rad=torch.randn(B, N, generator=g),
        speed_mps=torch.randn(B, N, generator=g),
        waypoints_px=torch.zeros(B, N, 2),
        memory=torch.zeros(B, H, W),
        stride=S,
        perception_logits=torch.randn(B, N, H, W, generator=g),
        road_mask_logits=torch.randn(B, H, W, generator=g),
    )
    for name in (
        "waypoint_logits",
        "box_logits",
        "subpixel",
        "heading_rad",
        "speed_mps",
        "perception_logits",
        "road_mask_logits",
    ):
        getattr(outputs, name).requires_grad_(requires_grad)
    targets = Targets(
        ego_boxes=(torch.rand(B, N, H, W, generator=g) > 0.9).float(),
        object_boxes=(torch.rand(B, N, H, W, generator=g) > 0.9).float(),
        road_mask=(torch.rand(B, H, W, generator=g) > 0.3).float(),
        geometry_mask=(torch.rand(B, H, W, generator=g) > 0.5).float(),
        waypoints_px=torch.rand(B, N, 2, generator=g) * H * S,
        headings_rad=torch.randn(B, N, generator=g),
        speeds_mps=torch.rand(B, N, generator=g) * 20,
        valid=all_valid(),
    )
    return outputs, targets


def test_total_loss_combines_weighted_terms() -> None:
    outputs, targets = hand_built()
    ones = torch.ones(B)
    total, logs = total_loss(outputs, targets, LossWeights(), ones)
    expected = logs["imitation"] + logs["environment"]
    torch.testing.assert_close(total.detach(), expected)
    half, _ = total_loss(outputs, targets, LossWeights(imitation=0.5, environment=0.0), ones)
    torch.testing.assert_close(half.detach(), 0.5 * logs["imitation"])
    perturbed, _ = total_loss(
        outputs, targets, LossWeights(environment=0.0), torch.tensor([0.1, 0.1])
    )
    torch.testing.assert_close(perturbed.detach(), 0.1 * logs["imitation"])
    for term in IMITATION_TERMS + ENVIRONMENT_TERMS:
        assert logs[term].shape == () and logs[term] > 0


def test_environment_only_leaves_imitation_outputs_without_gradient() -> None:
    outputs, targets = hand_built()
    total, _ = total_loss(outputs, targets, LossWeights(imitation=0.0), torch.ones(B))
    total.backward()
    for name in ("waypoint_logits", "subpixel", "heading_rad", "speed_mps"):
        grad = getattr(outputs, name).grad
        assert grad is None or not grad.any(), name
    for name in ("box_logits", "perception_logits", "road_mask_logits"):
        assert getattr(outputs, name).grad.abs().sum() > 0, name


def test_imitation_only_trains_no_auxiliary_head() -> None:
    outputs, targets = hand_built()
    total, _ = total_loss(outputs, targets, LossWeights(environment=0.0), torch.ones(B))
    total.backward()
    assert outputs.perception_logits.grad is None or not outputs.perception_logits.grad.any()
    assert outputs.waypoint_logits.grad.abs().sum() > 0


def test_missing_head_with_weight_is_an_error() -> None:
    outputs, targets = hand_built(requires_grad=False)
    outputs.perception_logits = None
    with pytest.raises(ValueError, match="perception"):
        total_loss(outputs, targets, LossWeights(), torch.ones(B))
    _, logs = total_loss(outputs, targets, LossWeights(perception=0.0), torch.ones(B))
    assert "perception" not in logs and "road_mask" in logs


def test_imitation_dropout_statistics() -> None:
    g = torch.Generator().manual_seed(0)
    kept = imitation_keep_mask(20000, 0.5, g)
    assert set(kept.unique().tolist()) == {0.0, 1.0}
    assert abs(kept.mean().item() - 0.5) < 0.02  # 0.02 is > 5 standard deviations
    assert imitation_keep_mask(1000, 0.0, g).all()
    assert not imitation_keep_mask(1000, 1.0, g).any()
    with pytest.raises(ValueError):
        imitation_keep_mask(10, 1.5, g)
    a = imitation_keep_mask(100, 0.5, torch.Generator().manual_seed(7))
    b = imitation_keep_mask(100, 0.5, torch.Generator().manual_seed(7))
    assert torch.equal(a, b)


def test_imitation_dropout_drops_whole_examples() -> None:
    outputs, targets = hand_built(requires_grad=False)
    weights = LossWeights()
    _, logs = total_loss(outputs, targets, weights, torch.ones(B))
    dropped, logs_dropped = total_loss(outputs, targets, weights, torch.ones(B), 1.0)
    torch.testing.assert_close(dropped, logs["environment"])
    assert logs_dropped["imitation_kept"] == 0.0
    torch.testing.assert_close(logs_dropped["waypoint"], logs["waypoint"])  # still logged
