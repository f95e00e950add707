"""Road networks made of chained straight and circular segments (highway-env's frame).

Nodes are named ``f"{prefix}{k}"``: segment k runs from node k to node k+1. Lane 0 is the
leftmost; lanes are ``lane_width_m`` apart. Each segment carries its own speed limit per lane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from highway_env.road.lane import AbstractLane, CircularLane, LineType, StraightLane
from highway_env.road.road import RoadNetwork


@dataclass(frozen=True)
class Segment:
    """A straight (``radius_m`` None) or an arc turning by ``angle_rad``.

    ``angle_rad > 0`` turns clockwise in highway-env's y-down frame, i.e. to the driver's right.
    """

    length_m: float = 0.0
    radius_m: float | None = None
    angle_rad: float = 0.0
    speed_limits_mps: tuple[float, ...] = (20.0,)  # one per lane, or one for all


def _line_types(lane: int, lanes: int) -> list[int]:
    return [
        LineType.CONTINUOUS_LINE if lane == 0 else LineType.STRIPED,
        LineType.CONTINUOUS_LINE if lane == lanes - 1 else LineType.NONE,
    ]


def chained_road(
    segments: list[Segment],
    lanes: int,
    prefix: str = "n",
    start_xy_m: tuple[float, float] = (0.0, 0.0),
    start_heading_rad: float = 0.0,
    lane_width_m: float = AbstractLane.DEFAULT_WIDTH,
    net: RoadNetwork | None = None,
) -> RoadNetwork:
    """Chain the segments from the centre line of lane 0 at ``start_xy_m``."""
    net = net or RoadNetwork()
    position = np.array(start_xy_m, dtype=float)
    heading = float(start_heading_rad)
    for k, seg in enumerate(segments):
        limits = seg.speed_limits_mps
        direction = np.array([np.cos(heading), np.sin(heading)])
        lateral = np.array([-direction[1], direction[0]])  # driver's right in y-down
        for lane in range(lanes):
            limit = float(limits[lane] if len(limits) > 1 else limits[0])
            kwargs = {"width": lane_width_m, "line_types": _line_types(lane, lanes),
                      "speed_limit": limit}
            if seg.radius_m is None:
                start = position + lane * lane_width_m * lateral
                end = start + seg.length_m * direction
                geometry = StraightLane(start, end, **kwargs)
            else:
                sign = 1.0 if seg.angle_rad > 0 else -1.0
                phase0 = heading - sign * np.pi / 2
                centre = position - seg.radius_m * np.array([np.cos(phase0), np.sin(phase0)])
                geometry = CircularLane(
                    centre, seg.radius_m - sign * lane * lane_width_m, phase0,
                    phase0 + seg.angle_rad, clockwise=sign > 0, **kwargs)
            net.add_lane(f"{prefix}{k}", f"{prefix}{k + 1}", geometry)
        lane0 = net.get_lane((f"{prefix}{k}", f"{prefix}{k + 1}", 0))
        position = lane0.position(lane0.length, 0.0)
        heading = float(lane0.heading_at(lane0.length))
    return net
