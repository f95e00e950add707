"""Plain data for one moment of driving: the map, the ego's past and future, other agents.

Frames: every array here is in the *world* frame, right-handed, metres and radians:
x east, y north, heading counter-clockwise from +x. (``chauffeurnet.sim`` converts highway-env's
y-down frame into this one; nothing downstream knows about highway-env.) The rasterizer turns the
world frame into the *agent* frame (x forward, y to the ego's left) and then into *pixels*.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np


class LineKind(IntEnum):
    """How a lane boundary is painted."""

    NONE = 0
    DASHED = 1
    SOLID = 2


class LightState(IntEnum):
    """State of a traffic light; UNKNOWN is drawn like GREEN (the paper's 'darkest')."""

    UNKNOWN = 0
    GREEN = 1
    YELLOW = 2
    RED = 3


@dataclass(frozen=True)
class Lane:
    """One lane segment of the road network."""

    lane_id: str
    centre_m: np.ndarray  # [P, 2] world
    left_boundary_m: np.ndarray  # [P, 2] world, the boundary on the driver's left
    right_boundary_m: np.ndarray  # [P, 2] world
    left_line: LineKind
    right_line: LineKind
    width_m: float
    speed_limit_mps: float  # NaN when the map gives none


@dataclass(frozen=True)
class StopLine:
    """Where traffic on ``lane_id`` must stop for a red light."""

    lane_id: str
    points_m: np.ndarray  # [2, 2] world, the line's two ends across the lane


@dataclass(frozen=True)
class TrafficLight:
    """A signal head and the lanes it controls."""

    light_id: str
    position_m: np.ndarray  # [2] world
    controlled_lane_ids: tuple[str, ...]


@dataclass(frozen=True)
class MapData:
    """Everything that does not move. ``map_id`` keys the rasterizer's cache of map layers."""

    map_id: str
    lanes: tuple[Lane, ...] = ()
    stop_lines: tuple[StopLine, ...] = ()
    lights: tuple[TrafficLight, ...] = ()


@dataclass
class Scene:
    """One moment t with its history and, when known, its future.

    History arrays run oldest first and end at t (their last row is the present). Steps are
    ``dt_s`` apart. Agents keep one slot each across history and future, so slot a is the same
    road user in every row; ``*_valid`` says where a slot is empty.
    """

    map: MapData
    ego_pose: np.ndarray  # [3] world x_m, y_m, heading_rad at t
    ego_speed_mps: float
    ego_length_m: float
    ego_width_m: float
    # [P, 3] world x_m, y_m, heading_rad over T_pose; past_poses[-1] == ego_pose
    past_poses: np.ndarray
    route_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # [R, 2] world
    light_states: np.ndarray = field(  # [T, L] uint8 LightState per map.lights, over T_scene
        default_factory=lambda: np.zeros((1, 0), np.uint8)
    )
    agents: np.ndarray = field(  # [T, A, 5] world x_m, y_m, heading_rad, length_m, width_m
        default_factory=lambda: np.zeros((1, 0, 5))
    )
    agents_valid: np.ndarray = field(default_factory=lambda: np.zeros((1, 0), bool))  # [T, A]
    future_poses: np.ndarray | None = None  # [N, 4] world x_m, y_m, heading_rad, speed_mps; k=1..N
    future_agents: np.ndarray | None = None  # [N, A, 5] like ``agents``
    future_agents_valid: np.ndarray | None = None  # [N, A]
    dt_s: float = 0.2
