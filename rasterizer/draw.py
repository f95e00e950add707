"""Drawing primitives on uint8 images, in continuous pixel coordinates (see ``frame``).

OpenCV puts pixel centres at integer coordinates, ours at c + 0.5, so every point is shifted by
-0.5 and passed as fixed point with ``SHIFT`` fractional bits: sub-pixel positions survive.

OpenCV fills every pixel whose centre lies inside or on a polygon, rounding half up. Filled
boxes are therefore shrunk by half a pixel on each side (``box_corners_m``) and every point is
nudged by one fixed-point unit (1/256 px) towards smaller coordinates, so that an edge on a
pixel centre falls on the same side at both ends: a box covering [a, b) fills exactly the
pixels whose centres lie in [a, b), which keeps box centres within half a pixel of the truth.
"""

from __future__ import annotations

import cv2
import numpy as np

SHIFT = 8  # fractional bits of OpenCV's fixed-point coordinates (1/256 px)
_SCALE = float(1 << SHIFT)
# Far-away points are clamped so that fixed point fits int32; only points over 4e6 px
# (800 km at 0.2 m/px) from the image move.
_LIMIT_PX = float(1 << 22)


def to_cv_fixed(points_px: np.ndarray) -> np.ndarray:
    """Continuous pixel points [..., 2] -> OpenCV fixed-point int32 [..., 2]."""
    clamped = np.clip(points_px - 0.5, -_LIMIT_PX, _LIMIT_PX)
    return (np.round(clamped * _SCALE) - 1.0).astype(np.int32)


def box_corners_m(boxes: np.ndarray, shrink_m: float = 0.0) -> np.ndarray:
    """Corners [A, 4, 2] (world) of boxes [A, 5] (x_m, y_m, heading_rad, length_m, width_m).

    ``shrink_m`` is taken off length and width: OpenCV fills every pixel the outline touches,
    about half a pixel too much on each side, so callers pass one pixel's size to get the
    analytic area.
    """
    boxes = np.asarray(boxes, np.float64).reshape(-1, 5)
    cos_h, sin_h = np.cos(boxes[:, 2]), np.sin(boxes[:, 2])
    half_l = np.maximum(boxes[:, 3] - shrink_m, 0.0) / 2.0
    half_w = np.maximum(boxes[:, 4] - shrink_m, 0.0) / 2.0
    # front-left, front-right, rear-right, rear-left in the box's own frame
    sign_l = np.array([1.0, 1.0, -1.0, -1.0])
    sign_w = np.array([1.0, -1.0, -1.0, 1.0])
    dx = sign_l * half_l[:, None]  # [A, 4]
    dy = sign_w * half_w[:, None]
    x = boxes[:, 0:1] + dx * cos_h[:, None] - dy * sin_h[:, None]
    y = boxes[:, 1:2] + dx * sin_h[:, None] + dy * cos_h[:, None]
    return np.stack([x, y], -1)


def in_view(points_px: np.ndarray, size_px: tuple[int, int]) -> np.ndarray:
    """[A] bool: whether the bounding box of each point set [A, P, 2] meets a (W, H) image."""
    lo = points_px.min(1)
    hi = points_px.max(1)
    return (hi[:, 0] >= 0) & (lo[:, 0] < size_px[0]) & (hi[:, 1] >= 0) & (lo[:, 1] < size_px[1])


def fill_convex(image: np.ndarray, polygons_px: np.ndarray, value: int) -> None:
    """Fill convex polygons [A, P, 2] (pixel) one by one.

    One ``cv2.fillPoly`` call for all of them would be faster but fills overlaps even-odd,
    leaving holes where two boxes overlap (a crash).
    """
    if len(polygons_px) == 0:
        return
    keep = in_view(polygons_px, (image.shape[1], image.shape[0]))
    for polygon in to_cv_fixed(polygons_px[keep]):
        cv2.fillConvexPoly(image, polygon, value, cv2.LINE_8, SHIFT)


def fill_boxes(
    images: np.ndarray,
    boxes: np.ndarray,
    image_index: np.ndarray,
    world_to_px: np.ndarray,
    shrink_m: float,
    value: int,
) -> None:
    """Fill boxes [M, 5] (world x, y, heading, length, width) into images[image_index] [K, H, W].

    One batch for all boxes of all images: the per-box work left in Python is the OpenCV call.
    ``shrink_m`` is one pixel's size in metres (see ``box_corners_m``).
    """
    if len(boxes) == 0:
        return
    corners = box_corners_m(boxes, shrink_m) @ world_to_px[:, :2].T + world_to_px[:, 2]
    keep = in_view(corners, (images.shape[2], images.shape[1]))
    for k, polygon in zip(image_index[keep], to_cv_fixed(corners[keep]), strict=True):
        cv2.fillConvexPoly(images[k], polygon, value, cv2.LINE_8, SHIFT)


def fill_polygon(image: np.ndarray, polygon_px: np.ndarray, value: int) -> None:
    """Fill one simple (possibly concave) polygon [P, 2] (pixel)."""
    if len(polygon_px) >= 3:
        cv2.fillPoly(image, [to_cv_fixed(polygon_px)], value, cv2.LINE_8, SHIFT)


def draw_polyline(image: np.ndarray, points_px: np.ndarray, value: int, thickness_px: int) -> None:
    """An open polyline [P, 2] (pixel), ``thickness_px`` wide."""
    if len(points_px) >= 2:
        cv2.polylines(
            image, [to_cv_fixed(points_px)], False, value, thickness_px, cv2.LINE_8, SHIFT
        )


def visible_runs(points_px: np.ndarray, size_px: tuple[int, int], margin_px: float) -> list:
    """The stretches [Q, 2] of a polyline [P, 2] whose segments come within ``margin_px`` of a
    (W, H) image: a 1 km route is mostly off screen, and thick lines cost per segment."""
    if len(points_px) < 2:
        return []
    a, b = points_px[:-1], points_px[1:]
    lo, hi = np.minimum(a, b) - margin_px, np.maximum(a, b) + margin_px
    near = (hi[:, 0] >= 0) & (lo[:, 0] < size_px[0]) & (hi[:, 1] >= 0) & (lo[:, 1] < size_px[1])
    segments = np.flatnonzero(near)
    if len(segments) == 0:
        return []
    breaks = np.flatnonzero(np.diff(segments) > 1)
    starts = np.concatenate([[segments[0]], segments[breaks + 1]])
    ends = np.concatenate([segments[breaks], [segments[-1]]])
    return [points_px[s : e + 2] for s, e in zip(starts, ends, strict=True)]


def draw_points(image: np.ndarray, points_px: np.ndarray, value: int) -> None:
    """Set the pixel holding each point [P, 2] (pixel); points outside the image are dropped."""
    cells = np.floor(points_px).astype(np.int64)
    height_px, width_px = image.shape
    inside = (cells[:, 0] >= 0) & (cells[:, 0] < width_px)
    inside &= (cells[:, 1] >= 0) & (cells[:, 1] < height_px)
    image[cells[inside, 1], cells[inside, 0]] = value
