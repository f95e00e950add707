"""ChauffeurNet losses (paper sections 4-5): each term a function of tensors returning one value
per example [B], summed over the steps k = 1..N where ``valid``; ``total_loss`` weighs and sums.

Per-pixel terms are means over the h * w heatmap cells (the paper's 1/WH), at the heatmap stride.
Conventions of the heatmap grid (cells, sub-pixel parts) are those of chauffeurnet.model.heatmap.

Imitation terms: waypoint, subpixel, heading, speed, box.
Environment terms: collision, on_road, geometry (the predicted box B_k against binary masks; the
box carries the gradient since the arg-max waypoint is not differentiable), road_mask, perception
(the auxiliary heads, counted as environment terms as in the paper, so M0/M1 with w_env = 0 do not
train them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

import torch
import torch.nn.functional as F

from chauffeurnet.model.chauffeurnet import ChauffeurNetOutput
from chauffeurnet.model.heatmap import cell_coordinates, waypoint_cells

IMITATION_TERMS = ("waypoint", "subpixel", "heading", "speed", "box")
ENVIRONMENT_TERMS = ("collision", "on_road", "geometry", "road_mask", "perception")


@dataclass
class Targets:
    """Training targets of a batch, as the rasterizer makes them; h = H / s, w = W / s."""

    ego_boxes: torch.Tensor  # [B, N, h, w] 0/1 future ego box at k = 1..N
    object_boxes: torch.Tensor  # [B, N, h, w] 0/1 future boxes of the other agents
    road_mask: torch.Tensor  # [B, h, w] 0/1 drivable area
    geometry_mask: torch.Tensor  # [B, h, w] 0/1 the target path drawn with the agent's width
    waypoints_px: torch.Tensor  # [B, N, 2] (col, row) input pixels
    headings_rad: torch.Tensor  # [B, N] agent frame, relative to the current heading
    speeds_mps: torch.Tensor  # [B, N]
    valid: torch.Tensor  # [B, N] bool: step k has a ground truth

    @classmethod
    def from_batch(cls, batch: Mapping[str, torch.Tensor]) -> Targets:
        """The targets of a dataset batch (chauffeurnet.data.dataset), by field name; the batch's
        other keys (inputs, speed_now_mps...) are left out."""
        return cls(**{f.name: batch[f.name] for f in fields(cls)})


@dataclass
class LossWeights:
    """Per-term weights and the paper's w_imit / w_env. The paper gives no per-term weights; ours
    are chosen so that each term is O(1) per step for a reasonable error:

    - waypoint: cross-entropy over 2500 cells starts at ln(2500) = 7.8 per step: weight 1.
    - subpixel: L1 in cell units, at most 6 per step (targets in [-1, 2)): weight 1.
    - heading: L1 in rad; 0.1 rad is a large error at 0.2 s: weight 1.
    - speed: L1 in m/s; 0.2 makes a 5 m/s error count like one unit.
    - box, collision, on_road, geometry, perception: means over the h * w cells of a few positive
      cells (a 4.5 m x 2 m box covers ~3 cells of 1.6 m out of 2500), so the per-cell gradient is
      ~1 / 2500 of a dense loss: weight 100 brings them to ~0.04 per cell and the same scale as
      each other, so the environment terms weigh about as much as the box's own BCE.
    - road_mask: dense (the road is a large part of the map): weight 1.
    """

    imitation: float = 1.0  # w_imit
    environment: float = 1.0  # w_env
    waypoint: float = 1.0
    subpixel: float = 1.0
    heading: float = 1.0
    speed: float = 0.2
    box: float = 100.0
    collision: float = 100.0
    on_road: float = 100.0
    geometry: float = 100.0
    road_mask: float = 1.0
    perception: float = 100.0


def _sum_valid(per_step: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """[B, N] per-step losses -> [B], summed over the valid steps only."""
    return (per_step * valid.to(per_step.dtype)).sum(dim=1)


def waypoint_loss(
    waypoint_logits: torch.Tensor,  # [B, N, h, w]
    waypoints_px: torch.Tensor,  # [B, N, 2] target (col, row), input pixels
    valid: torch.Tensor,  # [B, N]
    stride: int,
) -> torch.Tensor:
    """Cross-entropy of the spatial softmax against the one-hot target at the floor cell. Steps
    whose target lies off the heatmap have no cell and are skipped."""
    h, w = waypoint_logits.shape[-2:]
    cells, _, in_grid = waypoint_cells(waypoints_px, stride, (h, w))
    log_p = F.log_softmax(waypoint_logits.float().flatten(2), dim=-1)  # [B, N, h * w]
    nll = -log_p.gather(2, cells.unsqueeze(-1)).squeeze(-1)  # [B, N]
    return _sum_valid(nll, valid & in_grid)


def subpixel_loss(
    subpixel: torch.Tensor,  # [B, N, 2] predicted offset from the read-out cell, cell units
    readout_cells: torch.Tensor,  # [B, N] flat cells the meta head read
    waypoints_px: torch.Tensor,  # [B, N, 2]
    valid: torch.Tensor,  # [B, N]
    stride: int,
    grid_hw: tuple[int, int],
) -> torch.Tensor:
    """L1 (summed over col and row) between the offset and p_gt / s - readout cell; with the
    read-out at the waypoint's own cell, the paper's p_gt / s - floor(p_gt / s)."""
    _, _, in_grid = waypoint_cells(waypoints_px, stride, grid_hw)
    target = waypoints_px.float() / stride - cell_coordinates(readout_cells, grid_hw)
    l1 = (subpixel.float() - target).abs().sum(dim=-1)  # [B, N]
    return _sum_valid(l1, valid & in_grid)


def wrap_angle_rad(angle_rad: torch.Tensor) -> torch.Tensor:
    """Angles to [-pi, pi)."""
    return torch.remainder(angle_rad + math.pi, 2 * math.pi) - math.pi


def heading_loss(
    heading_rad: torch.Tensor, target_rad: torch.Tensor, valid: torch.Tensor
) -> torch.Tensor:
    """L1 of the wrapped difference: -pi + 0.01 and pi - 0.01 are 0.02 rad apart."""
    return _sum_valid(wrap_angle_rad(heading_rad.float() - target_rad).abs(), valid)


def speed_loss(
    speed_mps: torch.Tensor, target_mps: torch.Tensor, valid: torch.Tensor
) -> torch.Tensor:
    """L1 in m/s."""
    return _sum_valid((speed_mps.float() - target_mps).abs(), valid)


def box_loss(
    box_logits: torch.Tensor,  # [B, N, h, w]
    ego_boxes: torch.Tensor,  # [B, N, h, w] 0/1
    valid: torch.Tensor,  # [B, N]
) -> torch.Tensor:
    """Per-pixel binary cross-entropy of B_k against the future ego box, mean over pixels."""
    return _per_step_bce(box_logits, ego_boxes, valid)


def _per_step_bce(
    logits: torch.Tensor, target: torch.Tensor, valid: torch.Tensor  # [B, N, h, w] x2, [B, N]
) -> torch.Tensor:
    """Per-pixel BCE, mean over pixels, summed over the valid steps: [B]."""
    bce = F.binary_cross_entropy_with_logits(logits.float(), target.float(), reduction="none")
    return _sum_valid(bce.mean(dim=(2, 3)), valid)


def _overlap(box_logits: torch.Tensor, penalty_mask: torch.Tensor) -> torch.Tensor:
    """Mean over pixels of sigmoid(B_k) * mask: [B, N, h, w] x [B, (N,) h, w] -> [B, N]."""
    if penalty_mask.dim() == 3:
        penalty_mask = penalty_mask.unsqueeze(1)
    return (torch.sigmoid(box_logits.float()) * penalty_mask.float()).mean(dim=(2, 3))


def collision_loss(
    box_logits: torch.Tensor,  # [B, N, h, w]
    object_boxes: torch.Tensor,  # [B, N, h, w] 0/1 ground-truth future boxes of other agents
    valid: torch.Tensor,  # [B, N]
) -> torch.Tensor:
    """Predicted ego box overlapping the other agents' future boxes at the same step."""
    return _sum_valid(_overlap(box_logits, object_boxes), valid)


def on_road_loss(
    box_logits: torch.Tensor,  # [B, N, h, w]
    road_mask: torch.Tensor,  # [B, h, w] 0/1
    valid: torch.Tensor,  # [B, N]
) -> torch.Tensor:
    """Predicted ego box off the drivable area: sigmoid(B_k) * (1 - road)."""
    return _sum_valid(_overlap(box_logits, 1.0 - road_mask.float()), valid)


def geometry_loss(
    box_logits: torch.Tensor,  # [B, N, h, w]
    geometry_mask: torch.Tensor,  # [B, h, w] 0/1
    valid: torch.Tensor,  # [B, N]
) -> torch.Tensor:
    """Predicted ego box outside the target path's geometry: sigmoid(B_k) * (1 - geom)."""
    return _sum_valid(_overlap(box_logits, 1.0 - geometry_mask.float()), valid)


def road_mask_loss(road_mask_logits: torch.Tensor, road_mask: torch.Tensor) -> torch.Tensor:
    """Per-pixel BCE of the Road Mask Net [B, h, w] against the road [B, h, w], mean over pixels
    (one map per example, no steps)."""
    bce = F.binary_cross_entropy_with_logits(
        road_mask_logits.float(), road_mask.float(), reduction="none"
    )
    return bce.mean(dim=(1, 2))


def perception_loss(
    perception_logits: torch.Tensor,  # [B, N, h, w]
    object_boxes: torch.Tensor,  # [B, N, h, w] 0/1
    valid: torch.Tensor,  # [B, N]
) -> torch.Tensor:
    """Per-pixel BCE of Obj_k against the other agents' future boxes, mean over pixels."""
    return _per_step_bce(perception_logits, object_boxes, valid)


def loss_terms(outputs: ChauffeurNetOutput, targets: Targets) -> dict[str, torch.Tensor]:
    """Every term that the outputs allow, per example [B]; road_mask and perception only where
    their head ran."""
    grid_hw = tuple(outputs.waypoint_logits.shape[-2:])
    valid = targets.valid.bool()
    terms = {
        "waypoint": waypoint_loss(
            outputs.waypoint_logits, targets.waypoints_px, valid, outputs.stride
        ),
        "subpixel": subpixel_loss(
            outputs.subpixel, outputs.readout_cells, targets.waypoints_px, valid,
            outputs.stride, grid_hw,
        ),
        "heading": heading_loss(outputs.heading_rad, targets.headings_rad, valid),
        "speed": speed_loss(outputs.speed_mps, targets.speeds_mps, valid),
        "box": box_loss(outputs.box_logits, targets.ego_boxes, valid),
        "collision": collision_loss(outputs.box_logits, targets.object_boxes, valid),
        "on_road": on_road_loss(outputs.box_logits, targets.road_mask, valid),
        "geometry": geometry_loss(outputs.box_logits, targets.geometry_mask, valid),
    }
    if outputs.road_mask_logits is not None:
        terms["road_mask"] = road_mask_loss(outputs.road_mask_logits, targets.road_mask)
    if outputs.perception_logits is not None:
        terms["perception"] = perception_loss(
            outputs.perception_logits, targets.object_boxes, valid
        )
    return terms


def imitation_keep_mask(
    batch_size: int, dropout_p: float, generator: torch.Generator | None = None
) -> torch.Tensor:
    """Imitation dropout: per example, w_imit = 1 with probability 1 - p, else 0. [B] float."""
    if not 0.0 <= dropout_p <= 1.0:
        raise ValueError(f"imitation dropout p must be in [0, 1], got {dropout_p}")
    keep_p = torch.full((batch_size,), 1.0 - dropout_p)
    return torch.bernoulli(keep_p, generator=generator)


def total_loss(
    outputs: ChauffeurNetOutput,
    targets: Targets,
    weights: LossWeights,
    imitation_weight: torch.Tensor,  # [B] 1 clean, 0.1 perturbed (per-example)
    imitation_dropout_p: float = 0.0,
    generator: torch.Generator | None = None,  # CPU generator of the dropout draws
) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """L = mean over the batch of w_imit * keep_b * imitation_weight_b * sum_t w_t L_t
    + w_env * sum_t w_t L_t (the environment terms are not affected by either per-example
    factor). Returns the scalar to back-propagate and, for logging, the batch mean of every
    unweighted term, of the two weighted sums, and the kept fraction of imitation."""
    terms = loss_terms(outputs, targets)
    for name in ("road_mask", "perception"):
        if name not in terms and weights.environment * getattr(weights, name) > 0:
            raise ValueError(
                f"loss term {name!r} has weight > 0 but its head did not run: "
                "pass heads=('perception', 'road_mask') to the model or set its weight to 0"
            )
    device = outputs.waypoint_logits.device
    keep = imitation_keep_mask(imitation_weight.shape[0], imitation_dropout_p, generator)
    keep = keep.to(device)
    imitation = sum(getattr(weights, t) * terms[t] for t in IMITATION_TERMS)  # [B]
    environment = sum(getattr(weights, t) * terms[t] for t in ENVIRONMENT_TERMS if t in terms)
    per_example = (
        weights.imitation * keep * imitation_weight.to(device) * imitation
        + weights.environment * environment
    )
    total = per_example.mean()
    logs = {name: value.detach().mean() for name, value in terms.items()}
    logs["imitation"] = imitation.detach().mean()
    logs["environment"] = environment.detach().mean()
    logs["imitation_kept"] = keep.mean()
    logs["total"] = total.detach()
    return total, logs
