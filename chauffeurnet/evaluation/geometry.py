"""Where the ego is relative to the route and the lanes (world frame, numpy only)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rasterizer.scene import MapData


def project_on_polyline(polyline: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arc length [P] of each point's projection onto ``polyline`` [R, 2], and its signed
    lateral offset [P] (positive: left of the direction of travel)."""
    seg = np.diff(polyline, axis=0)  # [R-1, 2]
    seg_len = np.maximum(np.linalg.norm(seg, axis=1), 1e-9)
    arc = np.concatenate([[0.0], np.cumsum(seg_len)])
    rel = points[:, None, :] - polyline[None, :-1, :]  # [P, R-1, 2]
    t = np.clip((rel * seg).sum(-1) / seg_len**2, 0.0, 1.0)  # [P, R-1]
    nearest = polyline[None, :-1] + t[..., None] * seg  # [P, R-1, 2]
    distance = np.linalg.norm(points[:, None, :] - nearest, axis=-1)
    k = distance.argmin(1)  # [P]
    rows = np.arange(len(points))
    along = arc[k] + t[rows, k] * seg_len[k]
    cross = seg[k, 0] * rel[rows, k, 1] - seg[k, 1] * rel[rows, k, 0]
    return along, np.sign(cross) * distance[rows, k]


@dataclass(frozen=True)
class LaneFit:
    lateral_m: np.ndarray  # [P] signed offset from the nearest lane's centre line
    heading_error_rad: np.ndarray  # [P] ego heading minus the lane's, wrapped
    speed_limit_mps: np.ndarray  # [P] that lane's limit (NaN when it has none)


def fit_to_lanes(the_map: MapData, poses: np.ndarray) -> LaneFit:
    """For each pose [P, 3] the lane whose centre line is nearest and agrees in direction
    (within 90 deg), with the offset, heading error and limit there."""
    n = len(poses)
    best = np.full(n, np.inf)
    lateral = np.full(n, np.nan)
    heading_error = np.full(n, np.nan)
    limit = np.full(n, np.nan)
    for lane in the_map.lanes:
        centre = lane.centre_m
        if len(centre) < 2:
            continue
        near = np.linalg.norm(centre[None] - poses[:, None, :2], axis=-1).min(1)
        close = near < np.minimum(best + lane.width_m, 30.0)
        if not close.any():
            continue
        along, offset = project_on_polyline(centre, poses[close, :2])
        seg = np.diff(centre, axis=0)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(seg, axis=1))])
        k = np.clip(np.searchsorted(arc, along) - 1, 0, len(seg) - 1)
        lane_heading = np.arctan2(seg[k, 1], seg[k, 0])
        error = (poses[close, 2] - lane_heading + np.pi) % (2 * np.pi) - np.pi
        better = (np.abs(offset) < best[close]) & (np.abs(error) < np.pi / 2)
        idx = np.flatnonzero(close)[better]
        best[idx] = np.abs(offset[better])
        lateral[idx] = offset[better]
        heading_error[idx] = error[better]
        limit[idx] = lane.speed_limit_mps
    return LaneFit(lateral, heading_error, limit)


def plan_world(origin: np.ndarray, waypoints_m: np.ndarray) -> np.ndarray:
    """Agent-frame waypoints [N, 2] of a plan made at world pose ``origin`` [3] -> world [N, 3]
    (the heading column is the origin's: only positions are fitted to lanes)."""
    c, s = np.cos(origin[2]), np.sin(origin[2])
    x = origin[0] + c * waypoints_m[:, 0] - s * waypoints_m[:, 1]
    y = origin[1] + s * waypoints_m[:, 0] + c * waypoints_m[:, 1]
    return np.stack([x, y, np.full(len(x), origin[2])], 1)


def truncate_polyline(polyline: np.ndarray, length_m: float) -> np.ndarray:
    """The first ``length_m`` of a polyline [P, 2], ending at an interpolated point."""
    if len(polyline) < 2:
        return polyline
    along_m = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(polyline, axis=0), axis=1))])
    if length_m >= along_m[-1]:
        return polyline
    keep = int(np.searchsorted(along_m, length_m, side="right"))
    end = np.array([np.interp(length_m, along_m, polyline[:, k]) for k in range(2)])
    return np.concatenate([polyline[:keep], end[None]], 0)
