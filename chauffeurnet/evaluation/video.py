"""Rollout videos: the simulator view beside the raster input with the planned waypoints."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import imageio.v2 as imageio
import numpy as np

from chauffeurnet.atomic import atomic_path
from chauffeurnet.planning.plan import Plan
from rasterizer.frame import RasterConfig, transform_points, world_to_pixel_matrix
from rasterizer.rasterizer import Rasterizer
from rasterizer.scene import Scene
from rasterizer.viz import to_rgb


def raster_panel(rasterizer: Rasterizer, scene: Scene, plan: Plan | None,
                 size_px: int) -> np.ndarray:
    """The composite raster of ``scene`` with ``plan``'s waypoints as magenta dots."""
    cfg: RasterConfig = rasterizer.config
    picture = to_rgb(rasterizer.render(scene))  # [H, W, 3]
    scale = size_px / cfg.height_px
    picture = cv2.resize(picture, (round(cfg.width_px * scale), size_px),
                         interpolation=cv2.INTER_NEAREST)
    if plan is not None:
        agent_to_pixel = world_to_pixel_matrix(cfg, np.zeros(3))
        points = transform_points(agent_to_pixel, plan.waypoints_m) * scale
        for col, row in points:
            cv2.circle(picture, (round(col), round(row)), max(2, round(2 * scale)),
                       (255, 0, 255), -1, cv2.LINE_AA)
    return picture


def side_by_side(sim_rgb: np.ndarray, panel: np.ndarray) -> np.ndarray:
    height = panel.shape[0]
    scale = height / sim_rgb.shape[0]
    sim = cv2.resize(sim_rgb, (round(sim_rgb.shape[1] * scale), height),
                     interpolation=cv2.INTER_AREA)
    return np.concatenate([sim, panel], 1)


def write_gif(path: str | os.PathLike, frames: list[np.ndarray], fps: float) -> Path:
    """An animated GIF, written to a temporary name and renamed into place."""
    path = Path(path)
    with atomic_path(path, suffix=".gif") as tmp:
        imageio.mimsave(tmp, frames, duration=1000.0 / fps, loop=0)
    return path
