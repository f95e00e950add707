"""ChauffeurNet: FeatureNet -> AgentRNN x N, plus PerceptionRNN and Road Mask Net when training.

The raster channels the model reads by index (past poses, current objects, agent box) are found
by name in the rasterizer's channel list (``raster_channels``); the defaults are those of the
cpu raster preset (every preset has the same history).
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass

import torch
from torch import nn

from chauffeurnet.model.agentrnn import AgentRNN
from chauffeurnet.model.featurenet import FeatureNet
from chauffeurnet.model.heatmap import (
    decode_waypoints,
    pool_to_grid,
    to_float_raster,
    waypoint_cells,
)
from chauffeurnet.model.perception import PerceptionRNN
from chauffeurnet.model.roadmask import RoadMaskNet
from rasterizer.frame import RasterConfig
from rasterizer.rasterizer import stack_channel_names

# the training-only heads and the state-dict prefix of each one's weights
TRAINING_HEAD_PREFIXES = {"perception": "perception_rnn.", "road_mask": "road_mask_net."}
TRAINING_HEADS = tuple(TRAINING_HEAD_PREFIXES)


def raster_channels(channel_names: Sequence[str]) -> dict[str, int]:
    """ChauffeurNet's channel keywords for an input stack, by the rasterizer's channel names
    (``stack_channel_names``; history channels oldest first, so the last objects one is now)."""
    names = list(channel_names)
    objects = [k for k, name in enumerate(names) if name.startswith("objects_t-")]
    return {"in_channels": len(names), "past_poses_channel": names.index("past_poses"),
            "current_objects_channel": objects[-1], "agent_box_channel": names.index("agent_box")}


def config_channels(raster: RasterConfig) -> dict[str, int]:
    """``raster_channels`` of the stack a RasterConfig renders."""
    return raster_channels(stack_channel_names(raster.history_steps, raster.dt_s))


_DEFAULT_CHANNELS = config_channels(RasterConfig.cpu())


@dataclass
class ChauffeurNetOutput:
    """Everything one forward pass predicts; h = H / stride, w = W / stride."""

    waypoint_logits: torch.Tensor  # [B, N, h, w] spatial-softmax logits of P_k
    box_logits: torch.Tensor  # [B, N, h, w] per-pixel sigmoid logits of B_k
    subpixel: torch.Tensor  # [B, N, 2] (col, row) offset from readout_cells, cell units
    readout_cells: torch.Tensor  # [B, N] flat cells the meta head read (arg-max at inference)
    heading_rad: torch.Tensor  # [B, N] agent frame, relative to the current heading
    speed_mps: torch.Tensor  # [B, N]
    waypoints_px: torch.Tensor  # [B, N, 2] (col, row) input pixels: read-out cell + offset
    memory: torch.Tensor  # [B, h, w] the additive memory after step N
    stride: int  # heatmap stride in input pixels (the losses need it)
    perception_logits: torch.Tensor | None = None  # [B, N, h, w] Obj_k, when asked for
    road_mask_logits: torch.Tensor | None = None  # [B, h, w], when asked for


class ChauffeurNet(nn.Module):
    """Args (all plain values, see ``model_preset`` for the named sets):
    in_channels, past_poses_channel, current_objects_channel, agent_box_channel: the raster
        contract. B_0, the box fed to AgentRNN's first step, is the current agent box channel.
    image_size_px: (H, W) of the raster; checked on every call.
    stride: heatmap stride (output stride of FeatureNet).
    feature_widths, feature_blocks, feature_channels: FeatureNet levels, residual blocks per
        level, channels of F.
    agent_width, perception_width, road_mask_width: widths of the heads.
    dilations: dilated blocks of the two recurrent heads.
    num_steps: N.
    with_perception, with_road_mask: build the training-only heads at all.
    teacher_forcing: during training (targets given), feed the ground-truth waypoint cell into the
        memory instead of the predicted one. Default False: the prediction, as at inference.
    readout_jitter: during training, read the meta head (offset, heading, speed) at a random
        3 x 3 neighbour of the ground-truth cell (see AgentRNN); False reads the cell itself.
    channels_last: run the convolutions in NHWC. On the 2-core CPU this measured ~1.5x faster for
        training at the cpu preset (the recurrent heads are memory-bound; see model_speed.py).
    """

    def __init__(
        self,
        in_channels: int = _DEFAULT_CHANNELS["in_channels"],
        past_poses_channel: int = _DEFAULT_CHANNELS["past_poses_channel"],
        current_objects_channel: int = _DEFAULT_CHANNELS["current_objects_channel"],
        agent_box_channel: int = _DEFAULT_CHANNELS["agent_box_channel"],
        image_size_px: tuple[int, int] = (200, 200),
        stride: int = 4,
        feature_widths: tuple[int, ...] = (32, 48, 64, 96),
        feature_blocks: int = 1,
        feature_channels: int = 32,
        agent_width: int = 16,
        perception_width: int = 16,
        road_mask_width: int = 16,
        dilations: tuple[int, ...] = (2, 4),
        num_steps: int = 10,
        with_perception: bool = True,
        with_road_mask: bool = True,
        teacher_forcing: bool = False,
        readout_jitter: bool = True,
        channels_last: bool = True,
    ) -> None:
        super().__init__()
        for name, channel in (
            ("past_poses_channel", past_poses_channel),
            ("current_objects_channel", current_objects_channel),
            ("agent_box_channel", agent_box_channel),
        ):
            if not 0 <= channel < in_channels:
                raise ValueError(f"{name}={channel} is not one of {in_channels} channels")
        self.in_channels = in_channels
        self.past_poses_channel = past_poses_channel
        self.current_objects_channel = current_objects_channel
        self.agent_box_channel = agent_box_channel
        self.image_size_px = tuple(image_size_px)
        self.stride = stride
        self.grid_hw = (image_size_px[0] // stride, image_size_px[1] // stride)
        self.num_steps = num_steps
        self.teacher_forcing = teacher_forcing
        self.memory_format = torch.channels_last if channels_last else torch.contiguous_format
        self.feature_net = FeatureNet(
            in_channels, feature_widths, feature_blocks, stride, feature_channels
        )
        self.agent_rnn = AgentRNN(
            feature_channels, agent_width, num_steps, dilations, readout_jitter=readout_jitter
        )
        self.perception_rnn = (
            PerceptionRNN(feature_channels, perception_width, num_steps, dilations)
            if with_perception
            else None
        )
        self.road_mask_net = (
            RoadMaskNet(feature_channels, road_mask_width) if with_road_mask else None
        )

    def forward(
        self,
        raster: torch.Tensor,  # [B, C, H, W] uint8 (or float in [0, 1])
        target_waypoints_px: torch.Tensor | None = None,  # [B, N, 2] (col, row), training
        heads: Collection[str] = (),
        generator: torch.Generator | None = None,  # CPU, for the training read-out jitter
    ) -> ChauffeurNetOutput:
        """Plan N waypoints. ``heads`` names the training-only heads to run ("perception",
        "road_mask"); by default none run, which is inference. Target waypoints (training) set
        the meta head's read-out cells and, with teacher forcing, the memory feedback."""
        unknown = set(heads) - set(TRAINING_HEADS)
        if unknown:
            raise ValueError(f"unknown heads {sorted(unknown)}; known: {TRAINING_HEADS}")
        if "perception" in heads and self.perception_rnn is None:
            raise ValueError("perception head asked for, but built with with_perception=False")
        if "road_mask" in heads and self.road_mask_net is None:
            raise ValueError("road_mask head asked for, but built with with_road_mask=False")
        if raster.shape[1] != self.in_channels or tuple(raster.shape[-2:]) != self.image_size_px:
            raise ValueError(
                f"raster {tuple(raster.shape)} does not match [B, {self.in_channels}, "
                f"{self.image_size_px[0]}, {self.image_size_px[1]}]"
            )
        # the layout change on uint8, before the float copy: a quarter of the bytes to move
        x = to_float_raster(raster.contiguous(memory_format=self.memory_format))
        features = self.feature_net(x)  # [B, C_F, h, w]
        memory = pool_to_grid(x[:, self.past_poses_channel], self.stride)  # [B, 1, h, w]
        box = pool_to_grid(x[:, self.agent_box_channel], self.stride)  # [B, 1, h, w]
        target_cells = None
        if target_waypoints_px is not None:
            target_cells, _, _ = waypoint_cells(target_waypoints_px, self.stride, self.grid_hw)
        agent = self.agent_rnn(
            features, memory, box, target_cells, self.teacher_forcing, generator
        )
        perception_logits = None
        if "perception" in heads:
            objects = pool_to_grid(x[:, self.current_objects_channel], self.stride)
            perception_logits = self.perception_rnn(features, objects)
        road_mask_logits = self.road_mask_net(features) if "road_mask" in heads else None
        return ChauffeurNetOutput(
            waypoint_logits=agent.waypoint_logits,
            box_logits=agent.box_logits,
            subpixel=agent.subpixel,
            readout_cells=agent.readout_cells,
            heading_rad=agent.heading_rad,
            speed_mps=agent.speed_mps,
            waypoints_px=decode_waypoints(
                agent.readout_cells, agent.subpixel, self.stride, self.grid_hw
            ),
            memory=agent.memory,
            stride=self.stride,
            perception_logits=perception_logits,
            road_mask_logits=road_mask_logits,
        )
