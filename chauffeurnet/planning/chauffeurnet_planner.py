"""The learned planner: a training checkpoint on its inference path (no PerceptionRNN, no Road
Mask Net), seeing exactly the raster training saw."""

from __future__ import annotations

import os
import time

import numpy as np
import torch

from chauffeurnet.planning.plan import Plan
from chauffeurnet.training.loop import load_inference_model
from rasterizer.frame import RasterConfig, world_to_pixel_matrix
from rasterizer.rasterizer import Rasterizer
from rasterizer.scene import Scene


def pixel_to_agent_m(raster: RasterConfig, points_px: np.ndarray) -> np.ndarray:
    """Continuous input pixels [..., 2] (col, row) -> agent frame metres (x fwd, y left)."""
    agent_to_pixel = world_to_pixel_matrix(raster, np.zeros(3))  # [2, 3]
    linear, offset = agent_to_pixel[:, :2], agent_to_pixel[:, 2]
    return (points_px - offset) @ np.linalg.inv(linear).T


class ChauffeurNetPlanner:
    def __init__(self, checkpoint: str | os.PathLike, device: str = "cpu") -> None:
        self.name = f"chauffeurnet:{os.fspath(checkpoint)}"
        self.device = torch.device(device)
        self.model, state = load_inference_model(checkpoint, self.device)
        self.raster = RasterConfig(**state["raster"])
        self.rasterizer = Rasterizer(self.raster)
        self.last_inputs: np.ndarray | None = None  # [C, H, W] of the latest plan, for videos
        self.last_waypoints_px: np.ndarray | None = None  # [N, 2]
        self.seconds = {"render": 0.0, "model": 0.0}  # summed over plans, for benchmarks

    def reset(self, scenario: str, seed: int) -> None:
        self.last_inputs = self.last_waypoints_px = None

    @torch.inference_mode()
    def plan(self, scene: Scene) -> Plan:
        t0 = time.perf_counter()
        inputs = self.rasterizer.render(scene)  # [C, H, W] uint8
        t1 = time.perf_counter()
        out = self.model(torch.from_numpy(inputs)[None].to(self.device))
        waypoints_px = out.waypoints_px[0].float().cpu().numpy()  # [N, 2]
        self.seconds["render"] += t1 - t0
        self.seconds["model"] += time.perf_counter() - t1
        self.last_inputs, self.last_waypoints_px = inputs, waypoints_px
        return Plan(
            pixel_to_agent_m(self.raster, waypoints_px),
            out.heading_rad[0].float().cpu().numpy().astype(np.float64),
            np.maximum(out.speed_mps[0].float().cpu().numpy().astype(np.float64), 0.0),
            self.raster.dt_s,
        )
