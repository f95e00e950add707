"""Training targets of one Scene at the heatmap resolution (``config.target_stride``).

Waypoints are in continuous *input* pixel coordinates (``rasterizer.frame``): the heatmap cell
of waypoint p is floor(p / stride) and its sub-pixel target is p / stride - floor(p / stride).
Boxes and masks are 0/1 on the target grid, drawn with the same matrix (divided by the stride)
so that they agree with the waypoints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rasterizer.draw import fill_boxes, fill_convex
from rasterizer.frame import RasterConfig, transform_points, world_to_pixel_matrix, wrap_angle_rad
from rasterizer.scene import Scene

SAMPLES_PER_STEP = 8  # points of the smooth path per waypoint interval


@dataclass
class RasterTargets:
    ego_boxes: np.ndarray  # uint8 [N, H/s, W/s] 0/1, the ego's box at future step k = 1..N
    object_boxes: np.ndarray  # uint8 [N, H/s, W/s] 0/1, every other agent's box at step k
    road_mask: np.ndarray  # uint8 [H/s, W/s] 0/1, drivable area
    geometry_mask: np.ndarray  # uint8 [H/s, W/s] 0/1, the ego's box swept along the target path
    waypoints_px: np.ndarray  # float32 [N, 2] (column, row), continuous input pixels; 0 if invalid
    headings_rad: np.ndarray  # float32 [N] agent frame: heading - current heading + rotation
    speeds_mps: np.ndarray  # float32 [N]
    valid: np.ndarray  # bool [N] False where the scene's future is shorter than N


def smooth_path_m(poses: np.ndarray) -> np.ndarray:
    """A C1 curve [S, 2] (world) through poses [K, 3] (x_m, y_m, heading_rad), in order.

    Cubic Hermite segments whose end tangents follow each pose's heading, scaled by the
    segment's chord, so the curve leaves and enters every waypoint the way the car points.
    """
    if len(poses) < 2:
        return poses[:, :2].copy()
    p0, p1 = poses[:-1, :2], poses[1:, :2]  # [K-1, 2]
    chord_m = np.linalg.norm(p1 - p0, axis=1, keepdims=True)
    m0 = chord_m * np.stack([np.cos(poses[:-1, 2]), np.sin(poses[:-1, 2])], 1)
    m1 = chord_m * np.stack([np.cos(poses[1:, 2]), np.sin(poses[1:, 2])], 1)
    s = np.linspace(0.0, 1.0, SAMPLES_PER_STEP, endpoint=False)[None, :, None]  # [1, S, 1]
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    curve = (h00 * p0[:, None] + h10 * m0[:, None] + h01 * p1[:, None] + h11 * m1[:, None])
    return np.concatenate([curve.reshape(-1, 2), poses[-1:, :2]], 0)


def corridor_quads_m(poses: np.ndarray, length_m: float, width_m: float) -> np.ndarray:
    """Quads [Q, 4, 2] (world) covering the ego's box swept along ``smooth_path_m(poses)``.

    The path is extended by half the ego's length before the first pose and after the last, so
    the box at every waypoint lies inside: the geometry loss must be zero for the expert.
    """
    path = smooth_path_m(poses)
    first = np.array([np.cos(poses[0, 2]), np.sin(poses[0, 2])])
    last = np.array([np.cos(poses[-1, 2]), np.sin(poses[-1, 2])])
    half_l = length_m / 2.0
    path = np.concatenate([path[:1] - half_l * first, path, path[-1:] + half_l * last], 0)
    a, b = path[:-1], path[1:]
    step = b - a
    norm = np.linalg.norm(step, axis=1)
    keep = norm > 1e-9
    a, b, step, norm = a[keep], b[keep], step[keep], norm[keep]
    normal = np.stack([-step[:, 1], step[:, 0]], 1) / norm[:, None] * (width_m / 2.0)
    return np.stack([a + normal, b + normal, b - normal, a - normal], 1)


def build_targets(
    config: RasterConfig, scene: Scene, rotation_rad: float, road_mask: np.ndarray
) -> RasterTargets:
    """Targets of ``scene``; ``road_mask`` (0/1, target grid) comes from the map cache."""
    n = config.future_steps
    target_w, target_h = config.target_size_px
    world_to_px = world_to_pixel_matrix(config, scene.ego_pose, rotation_rad)
    world_to_cell = world_to_px / config.target_stride
    shrink_m = config.pixel_size_m * config.target_stride  # see box_corners_m

    future = (np.zeros((0, 4)) if scene.future_poses is None
              else np.asarray(scene.future_poses, np.float64).reshape(-1, 4)[:n])
    k_valid = len(future)
    valid = np.arange(n) < k_valid
    waypoints = np.zeros((n, 2), np.float32)
    headings = np.zeros(n, np.float32)
    speeds = np.zeros(n, np.float32)
    waypoints[:k_valid] = transform_points(world_to_px, future[:, :2])
    headings[:k_valid] = wrap_angle_rad(future[:, 2] - scene.ego_pose[2] + rotation_rad)
    speeds[:k_valid] = future[:, 3]

    ego_boxes = np.zeros((n, target_h, target_w), np.uint8)
    sizes = np.tile([scene.ego_length_m, scene.ego_width_m], (k_valid, 1))
    fill_boxes(ego_boxes, np.concatenate([future[:, :3], sizes], 1), np.arange(k_valid),
               world_to_cell, shrink_m, 1)

    object_boxes = np.zeros((n, target_h, target_w), np.uint8)
    if scene.future_agents is not None and scene.future_agents_valid is not None:
        valid_agents = scene.future_agents_valid[:n]  # [N', A]
        steps, _ = np.nonzero(valid_agents)
        fill_boxes(object_boxes, scene.future_agents[:n][valid_agents], steps, world_to_cell,
                   shrink_m, 1)

    geometry_mask = np.zeros((target_h, target_w), np.uint8)
    path_poses = np.concatenate([np.asarray(scene.ego_pose, np.float64)[None, :3], future[:, :3]])
    quads = corridor_quads_m(path_poses, scene.ego_length_m, scene.ego_width_m)
    fill_convex(geometry_mask, transform_points(world_to_cell, quads), 1)

    return RasterTargets(ego_boxes, object_boxes, road_mask, geometry_mask, waypoints, headings,
                         speeds, valid)
