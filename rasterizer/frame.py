"""Raster geometry: the configuration and the one world -> pixel matrix.

Frames (see ``rasterizer.scene``):
- world: right-handed, x east, y north, heading counter-clockwise from +x, metres.
- agent: origin at the ego, x forward, y to the ego's left, metres.
- pixel: continuous (column, row); column grows to the right, row grows downwards, the ego's
  forward direction points up. Pixel (c, r) of an image covers [c, c+1) x [r, r+1), so its
  centre is (c + 0.5, r + 0.5) and the ego (at ``ego_pixel`` (u0, v0)) sits at (u0 + 0.5, v0 + 0.5).
  A continuous point p lies in pixel floor(p); at output stride s it lies in cell floor(p / s).

Rotation augmentation: ``rotation_rad`` > 0 turns the picture counter-clockwise on the screen
about the ego, so something straight ahead moves to the ego's left (smaller column).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RasterConfig:
    """What a raster covers and at which resolution; Table 1 of the paper for ``paper()``."""

    image_size_px: tuple[int, int]  # (W, H)
    pixel_size_m: float  # metres per pixel, the same along both axes
    ego_pixel: tuple[int, int]  # (column u0, row v0) of the pixel holding the ego
    t_scene_s: float = 1.0  # history of lights and objects
    t_pose_s: float = 8.0  # history of past ego poses
    dt_s: float = 0.2
    future_steps: int = 10  # N target waypoints
    target_stride: int = 4  # input pixels per target (heatmap) cell, along each axis

    def __post_init__(self) -> None:
        width_px, height_px = self.image_size_px
        if width_px % self.target_stride or height_px % self.target_stride:
            raise ValueError(
                f"image size {self.image_size_px} is not divisible by target_stride "
                f"{self.target_stride}"
            )
        if not (self.pixel_size_m > 0 and self.dt_s > 0 and self.future_steps >= 1):
            raise ValueError(f"invalid raster config {self}")

    @property
    def width_px(self) -> int:
        return self.image_size_px[0]

    @property
    def height_px(self) -> int:
        return self.image_size_px[1]

    @property
    def history_steps(self) -> int:
        """Frames of lights and objects: round(T_scene / dt), 5 for the paper (t-0.8 .. t)."""
        return max(1, round(self.t_scene_s / self.dt_s))

    @property
    def pose_steps(self) -> int:
        """Past poses drawn besides the present one: round(T_pose / dt), 40 for the paper."""
        return round(self.t_pose_s / self.dt_s)

    @property
    def target_size_px(self) -> tuple[int, int]:
        """(W, H) of the target grids."""
        return self.width_px // self.target_stride, self.height_px // self.target_stride

    @classmethod
    def paper(cls) -> RasterConfig:
        """Table 1: 400 x 400 px at 0.2 m/px, ego at column 200, row 320 (64 m ahead, 16 m behind).

        The target stride 4 (100 x 100 heatmaps, 0.8 m per cell) is our choice; the sub-pixel
        offset target restores the precision.
        """
        return cls((400, 400), 0.2, (200, 320), target_stride=4)

    @classmethod
    def cpu(cls) -> RasterConfig:
        """The paper's 80 m x 80 m field of view at half the resolution (0.4 m/px)."""
        return cls((200, 200), 0.4, (100, 160), target_stride=2)

    @classmethod
    def cpu_far(cls) -> RasterConfig:
        """The cpu preset's pixels and 16 m behind, stretched to 115.2 m ahead (200 x 328 px).

        A pass of a parked car into the oncoming lane needs 100-125 m of that lane clear (the
        pull-out and the oncoming car's approach meanwhile), and the expert decides on all of
        it: with 64 m ahead about half of its waits behind a parked car have nothing in view.
        The 128 rows added above the cpu preset's are a multiple of 32 px, its FeatureNet's
        coarsest stride, so that ``chauffeurnet.training.widen`` can start it from a cpu model.
        """
        return cls((200, 328), 0.4, (100, 288), target_stride=2)

    @classmethod
    def tiny(cls) -> RasterConfig:
        """The same field of view at 64 x 64 px (1.25 m/px), for tests."""
        return cls((64, 64), 1.25, (32, 51))

    @classmethod
    def preset(cls, name: str) -> RasterConfig:
        """A preset by name: "paper", "cpu", "cpu_far" or "tiny"."""
        presets = {"paper": cls.paper, "cpu": cls.cpu, "cpu_far": cls.cpu_far, "tiny": cls.tiny}
        if name not in presets:
            raise ValueError(f"unknown raster preset {name!r}; choose one of {sorted(presets)}")
        return presets[name]()


def world_to_pixel_matrix(
    config: RasterConfig, ego_pose: np.ndarray, rotation_rad: float = 0.0, stride: int = 1
) -> np.ndarray:
    """The [2, 3] affine matrix taking world (x_m, y_m, 1) to continuous pixel (column, row).

    ``ego_pose`` is world (x_m, y_m, heading_rad). With ``stride`` s the result is in the
    coordinates of a grid s times coarser (cell = pixel / s), e.g. the target heatmaps.
    """
    x0_m, y0_m, heading_rad = (float(v) for v in ego_pose[:3])
    # Rotating the picture by +rotation about the ego is seeing the world from a frame whose
    # heading is heading - rotation.
    angle_rad = heading_rad - rotation_rad
    cos_a, sin_a = np.cos(angle_rad), np.sin(angle_rad)
    # world -> agent: p_agent = R(-angle) (p_world - p_ego)
    world_to_agent = np.array(
        [
            [cos_a, sin_a, -(cos_a * x0_m + sin_a * y0_m)],
            [-sin_a, cos_a, sin_a * x0_m - cos_a * y0_m],
            [0.0, 0.0, 1.0],
        ]
    )
    # agent -> pixel: column = u0 + 0.5 - y/phi (left is smaller column), row = v0 + 0.5 - x/phi
    inv_px = 1.0 / config.pixel_size_m
    u_px = config.ego_pixel[0] + 0.5
    v_px = config.ego_pixel[1] + 0.5
    agent_to_pixel = np.array([[0.0, -inv_px, u_px], [-inv_px, 0.0, v_px]])
    return (agent_to_pixel @ world_to_agent) / stride


def transform_points(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a [2, 3] affine matrix to points [..., 2]; returns [..., 2] float64."""
    points = np.asarray(points, np.float64)
    return points @ matrix[:, :2].T + matrix[:, 2]


def wrap_angle_rad(angle_rad: np.ndarray | float) -> np.ndarray:
    """Wrap to [-pi, pi)."""
    return (np.asarray(angle_rad) + np.pi) % (2.0 * np.pi) - np.pi
