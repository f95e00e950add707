"""AgentRNN: p_k, B_k = AgentRNN(k, F, M_{k-1}, B_{k-1}), unrolled N times.

Recurrent state (our choice, the paper leaves it open): only the fed-back tensors, the additive
memory M and the previous box heatmap B, as the paper's equation has it; there is no learned
hidden state. The per-step cost is what limits CPU throughput (10 unrolled steps per sample), and
B_{k-1} already says where the agent was, M where it has been.

One step on the heatmap grid (h x w at stride s):

    z_k   = W_F * F  +  conv3x3([M_{k-1}, B_{k-1}]) + e_k       # W_F * F computed once
    x_k   = DilatedBlock(d) ... (relu(z_k))                     # receptive field for the motion
    P_k   = 1x1 head (waypoint logits, spatial softmax over all h*w cells in the loss)
    B_k   = 1x1 head (agent box logits, per-pixel sigmoid)
    meta  = a 3x3 conv of x_k evaluated only at the read-out cell, with that cell's (col, row)
            as two more inputs, ReLU, then a fully connected layer -> sub-pixel offset (2, cell
            units, relative to the read-out cell), heading theta_k, speed s_k

W_F * F is linear in F and the same at every step, so it is computed once: this keeps the wide
feature map out of the loop. e_k is a learned per-step embedding (one-hot planes of k through a
1x1 conv), folded into the bias of the 3x3 conv.

Memory: M_0 is the past-poses channel max-pooled to the grid; after step k it gains 1 at one cell:
the arg-max of P_k (hard, not differentiable) by default, or the ground-truth cell with
``teacher_forcing=True`` (training only). Default: the prediction, so training sees the memory
inference will see. The read-out cell of the meta head is the ground-truth cell whenever target
cells are given (training; sub-pixel, heading and speed are then learned where they are supervised,
as CenterNet reads its offsets), and the arg-max cell otherwise (inference). B_{k-1} is fed back
as sigmoid(B_{k-1}) with its gradient (back-propagation through the unrolled steps).

Sub-pixel offset (our choice; the paper regresses p_gt - floor(p_gt) at the arg-max): with 1.6 m
cells, the offset within the waypoint's own cell is a saw-tooth of speed x time that a small head
learns poorly, and when the arg-max lands on a neighbouring cell (16 % of first waypoints of an
early cpu-preset model) an offset in [0, 1) cannot reach the waypoint at all. So the meta head
is told which cell it reads (its coordinates), and in training it reads a random cell of the 3 x 3
neighbourhood of the ground truth (``readout_jitter``), with the target offset measured from
that cell, in [-1, 2). The offset is then a smooth function (the waypoint's position minus the
cell's), and the decoded waypoint is right whichever neighbour the arg-max picks.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from chauffeurnet.model.blocks import (
    PRIOR_LOGIT,
    DilatedBlock,
    StepConv,
    in_layout_of,
    pointwise_conv,
)
from chauffeurnet.model.heatmap import cell_coordinates, gather_patches, jitter_cells


@dataclass
class AgentRNNOutput:
    waypoint_logits: torch.Tensor  # [B, N, h, w] P_k before the spatial softmax
    box_logits: torch.Tensor  # [B, N, h, w] B_k before the per-pixel sigmoid
    subpixel: torch.Tensor  # [B, N, 2] (col, row) offset from the read-out cell, cell units
    readout_cells: torch.Tensor  # [B, N] flat cell the meta head read at each step
    heading_rad: torch.Tensor  # [B, N] agent frame, relative to the current heading
    speed_mps: torch.Tensor  # [B, N]
    memory: torch.Tensor  # [B, h, w] M_N: past poses + 1 at each fed-back waypoint cell


class AgentRNN(nn.Module):
    """Args:
    feature_channels: channels of F.
    width: channels of the per-step state (the cost knob: it runs ``num_steps`` times).
    num_steps: N, waypoints predicted.
    dilations: one DilatedBlock per entry.
    meta_width: hidden units of the meta-prediction head.
    speed_scale_mps: the speed output is ``speed_scale_mps`` times the raw regression, so that
        highway speeds (~30 m/s) are O(1) for the optimiser.
    readout_jitter: in training (targets given, ``self.training``), read the meta head at a
        random 3 x 3 neighbour of the ground-truth cell instead of the cell itself.
    """

    def __init__(
        self,
        feature_channels: int,
        width: int = 16,
        num_steps: int = 10,
        dilations: tuple[int, ...] = (2, 4),
        meta_width: int = 32,
        speed_scale_mps: float = 10.0,
        readout_jitter: bool = True,
    ) -> None:
        super().__init__()
        self.num_steps = num_steps
        self.speed_scale_mps = speed_scale_mps
        self.readout_jitter = readout_jitter
        self.from_features = nn.Conv2d(feature_channels, width, 1)
        self.from_state = StepConv(2, width, num_steps)
        self.blocks = nn.Sequential(*[DilatedBlock(width, d) for d in dilations])
        self.heads = nn.Conv2d(width, 2, 1)  # channel 0: waypoint, 1: box
        with torch.no_grad():
            self.heads.bias[1] = PRIOR_LOGIT
        # a 3x3 conv at one cell, plus the cell's (col, row) from the grid centre
        self.meta_conv = nn.Linear(9 * width + 2, meta_width)
        self.meta_fc = nn.Linear(meta_width, 4)  # sub-pixel (2), heading, speed

    def forward(
        self,
        features: torch.Tensor,  # [B, C_F, h, w]
        memory: torch.Tensor,  # [B, 1, h, w] M_0
        box: torch.Tensor,  # [B, 1, h, w] B_0 in [0, 1] (the current agent box)
        target_cells: torch.Tensor | None = None,  # [B, N] flat ground-truth cells
        teacher_forcing: bool = False,
        generator: torch.Generator | None = None,  # CPU, for the read-out jitter
    ) -> AgentRNNOutput:
        if teacher_forcing and target_cells is None:
            raise ValueError("teacher forcing needs target cells")
        b, _, h, w = features.shape
        base = self.from_features(features)  # [B, width, h, w]
        one_hot_grid = torch.zeros(b, h * w, device=features.device, dtype=memory.dtype)
        memory = memory.clone()
        grid_centre = torch.tensor([(w - 1) / 2, (h - 1) / 2], device=features.device)
        waypoint_logits, box_logits, regressions, readouts = [], [], [], []
        for k in range(self.num_steps):
            # memory in the box's dtype: under bf16 autocast a mixed cat would promote to fp32
            # and be cast back for the conv, two extra full-map copies per step
            state = torch.cat([memory.to(box.dtype), box], dim=1)  # [B, 2, h, w]
            state = in_layout_of(state, base)  # a cat of one-channel maps comes out NCHW
            z = base + self.from_state(state, k)
            x = self.blocks(F.relu(z))  # [B, width, h, w]
            heads = pointwise_conv(x, self.heads)  # [B, 2, h, w]
            wp_logits, bx_logits = heads[:, 0], heads[:, 1]  # [B, h, w]
            predicted = wp_logits.detach().flatten(1).argmax(dim=1)  # [B]
            readout = predicted if target_cells is None else target_cells[:, k]
            if target_cells is not None and self.training and self.readout_jitter:
                readout = jitter_cells(readout, (h, w), generator)
            where = cell_coordinates(readout, (h, w)) - grid_centre  # [B, 2] cell units
            patch = torch.cat([gather_patches(x, readout).float(), where], dim=1)  # [B, 9w + 2]
            # fp32 even under bf16 autocast: bf16 keeps 8 bits, ~0.1 m/s at highway speed; the
            # head sees B x 9 cells, so its cost does not matter
            with torch.autocast(device_type=x.device.type, enabled=False):
                regressions.append(self.meta_fc(F.relu(self.meta_conv(patch))))  # [B, 4]
            fed = target_cells[:, k] if teacher_forcing else predicted
            # additive memory: one hard +1 at the fed-back cell, no gradient by construction
            memory = memory + one_hot_grid.scatter(1, fed[:, None], 1.0).view(b, 1, h, w)
            box = torch.sigmoid(bx_logits).unsqueeze(1)
            waypoint_logits.append(wp_logits)
            box_logits.append(bx_logits)
            readouts.append(readout)
        reg = torch.stack(regressions, dim=1)  # [B, N, 4]
        return AgentRNNOutput(
            waypoint_logits=torch.stack(waypoint_logits, dim=1),
            box_logits=torch.stack(box_logits, dim=1),
            subpixel=reg[..., :2],
            readout_cells=torch.stack(readouts, dim=1),
            heading_rad=reg[..., 2],
            speed_mps=reg[..., 3] * self.speed_scale_mps,
            memory=memory.squeeze(1),
        )
