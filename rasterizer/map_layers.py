"""The static map layers: what each pixel of the road shows, drawn from a MapData.

Layers (uint8, one image each, ``MAP_LAYERS`` order):
- ``roadmap_r``: lane boundaries, solid 255, dashed 128 (``LINE_WIDTH_PX``, ~3 px).
- ``roadmap_g``: lane centre lines 128 (``LINE_WIDTH_PX``), stop lines 255 (``STOP_LINE_WIDTH_M``).
- ``roadmap_b``: drivable area (every lane's surface) 255; also the road-mask target.
- ``speed_limit``: lane surfaces at round(255 * limit / ``SPEED_FULL_SCALE_MPS``), clipped to
  255; lanes without a limit (NaN) stay 0.
- ``light_id``: 1 + index of the map light controlling the lane surface, 0 elsewhere (the
  rasterizer turns it into gray levels per history step with a lookup table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rasterizer.draw import draw_polyline, fill_polygon
from rasterizer.frame import transform_points
from rasterizer.scene import LineKind, MapData

MAP_LAYERS = ("roadmap_r", "roadmap_g", "roadmap_b", "speed_limit", "light_id")
SOLID_LINE = 255
DASHED_LINE = 128
CENTRE_LINE = 128
STOP_LINE = 255
DRIVABLE = 255
SPEED_FULL_SCALE_MPS = 40.0  # drawn as 255; 144 km/h is above every limit highway-env uses
STOP_LINE_WIDTH_M = 0.4
# Lines are bands, not 1 px Bresenham lines: a 1 px diagonal line is only 0.7 px thick across,
# and sampling the tiles into a turned view with nearest neighbour breaks it up. This is
# OpenCV's thickness: with sub-pixel (fixed-point) coordinates, thickness 2 paints a band
# about 3 px across (2.8-3.1 px of area per px of length, measured at 0-45 deg), 1.2 m at the
# cpu preset, centred on the line to within half a pixel.
LINE_WIDTH_PX = 2
MAX_LIGHTS = 255  # light ids must fit the uint8 layer


def speed_level(speed_limit_mps: float) -> int:
    """Gray level of a speed limit on the ``speed_limit`` channel (0 when the map gives none)."""
    if not np.isfinite(speed_limit_mps):
        return 0
    return int(np.clip(round(255.0 * speed_limit_mps / SPEED_FULL_SCALE_MPS), 0, 255))


@dataclass(frozen=True)
class LaneGeometry:
    lane_id: str
    surface_m: np.ndarray  # [2P, 2] world polygon: left boundary then right boundary reversed
    centre_m: np.ndarray  # [P, 2] world
    left_m: np.ndarray  # [P, 2] world
    right_m: np.ndarray  # [P, 2] world
    left_line: LineKind
    right_line: LineKind
    speed_level: int
    light_id: int  # 0 when no light controls the lane
    bounds_m: np.ndarray  # [4] world x_min, y_min, x_max, y_max


class MapGeometry:
    """A MapData checked (finite coordinates, known lane ids) and ready to draw."""

    def __init__(self, the_map: MapData) -> None:
        if len(the_map.lights) > MAX_LIGHTS:
            raise ValueError(f"map {the_map.map_id!r} has {len(the_map.lights)} lights, "
                             f"at most {MAX_LIGHTS} are supported")
        lane_ids = {lane.lane_id for lane in the_map.lanes}
        light_of_lane: dict[str, int] = {}
        for k, light in enumerate(the_map.lights):
            for lane_id in light.controlled_lane_ids:
                if lane_id not in lane_ids:
                    raise ValueError(f"light {light.light_id!r} controls unknown lane {lane_id!r}")
                light_of_lane[lane_id] = k + 1  # the last light listed wins, as when drawing
        self.map_id = the_map.map_id
        self.lanes: list[LaneGeometry] = []
        for lane in the_map.lanes:
            arrays = [np.asarray(a, np.float64).reshape(-1, 2)
                      for a in (lane.centre_m, lane.left_boundary_m, lane.right_boundary_m)]
            if not all(np.isfinite(a).all() for a in arrays):
                raise ValueError(f"lane {lane.lane_id!r} has NaN or infinite coordinates")
            centre, left, right = arrays
            surface = np.concatenate([left, right[::-1]], 0)
            everything = np.concatenate([centre, surface], 0)
            bounds = (np.concatenate([everything.min(0), everything.max(0)])
                      if len(everything) else np.full(4, np.nan))
            self.lanes.append(LaneGeometry(
                lane.lane_id, surface, centre, left, right, lane.left_line, lane.right_line,
                speed_level(lane.speed_limit_mps), light_of_lane.get(lane.lane_id, 0), bounds))
        self.stop_lines_m: list[np.ndarray] = []  # [2, 2] world each
        for stop in the_map.stop_lines:
            points = np.asarray(stop.points_m, np.float64).reshape(-1, 2)
            if not np.isfinite(points).all():
                raise ValueError(f"stop line of lane {stop.lane_id!r} has NaN or infinite "
                                 "coordinates")
            self.stop_lines_m.append(points)
        self.lane_bounds_m = (np.array([lane.bounds_m for lane in self.lanes])
                              if self.lanes else np.zeros((0, 4)))  # [L, 4]

    def lanes_near(self, bounds_m: np.ndarray) -> list[LaneGeometry]:
        """Lanes whose bounding box meets the world box ``bounds_m`` [4] (x/y min, x/y max)."""
        b = self.lane_bounds_m
        near = (b[:, 0] <= bounds_m[2]) & (b[:, 2] >= bounds_m[0]) & \
               (b[:, 1] <= bounds_m[3]) & (b[:, 3] >= bounds_m[1])
        return [lane for lane, ok in zip(self.lanes, near, strict=True) if ok]


def draw_map_layers(
    layers: np.ndarray,
    geometry: MapGeometry,
    world_to_px: np.ndarray,
    pixel_size_m: float,
    lanes: list[LaneGeometry] | None = None,
) -> None:
    """Draw ``lanes`` (default: all) and every stop line into ``layers`` [5, H, W] (MAP_LAYERS).

    ``world_to_px`` is a [2, 3] matrix into the layers' continuous pixel coordinates; the layers
    may be a world-aligned cache tile or an agent-frame view, the drawing is the same.
    """
    lanes = geometry.lanes if lanes is None else lanes
    road_r, road_g, road_b, speed, light = layers
    surfaces = [transform_points(world_to_px, lane.surface_m) for lane in lanes]
    for lane, surface in zip(lanes, surfaces, strict=True):
        fill_polygon(road_b, surface, DRIVABLE)
        if lane.speed_level:
            fill_polygon(speed, surface, lane.speed_level)
        if lane.light_id:
            fill_polygon(light, surface, lane.light_id)
    width_px = LINE_WIDTH_PX
    for lane in lanes:
        draw_polyline(road_g, transform_points(world_to_px, lane.centre_m), CENTRE_LINE, width_px)
    # Neighbouring lanes share a boundary that each may paint differently: solid wins.
    for kind, level in ((LineKind.DASHED, DASHED_LINE), (LineKind.SOLID, SOLID_LINE)):
        for lane in lanes:
            if lane.left_line == kind:
                draw_polyline(road_r, transform_points(world_to_px, lane.left_m), level, width_px)
            if lane.right_line == kind:
                draw_polyline(road_r, transform_points(world_to_px, lane.right_m), level, width_px)
    stop_px = max(LINE_WIDTH_PX, round(STOP_LINE_WIDTH_M / pixel_size_m))
    for points in geometry.stop_lines_m:
        draw_polyline(road_g, transform_points(world_to_px, points), STOP_LINE, stop_px)
