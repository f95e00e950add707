"""Hand-built Scenes for the rasterizer tests (world frame: x east, y north)."""

from __future__ import annotations

import numpy as np

from rasterizer.scene import Lane, LineKind, MapData, Scene, StopLine, TrafficLight


def straight_lane(
    lane_id: str, y_m: float, x0_m: float = -200.0, x1_m: float = 200.0, width_m: float = 4.0,
    left: LineKind = LineKind.DASHED, right: LineKind = LineKind.DASHED,
    speed_limit_mps: float = 20.0, points: int = 2,
) -> Lane:
    """A lane heading east along y = y_m."""
    x = np.linspace(x0_m, x1_m, points)
    centre = np.stack([x, np.full_like(x, y_m)], 1)
    offset = np.array([0.0, width_m / 2])
    return Lane(lane_id, centre, centre + offset, centre - offset, left, right, width_m,
                speed_limit_mps)


def arc_lane(
    lane_id: str, radius_m: float, centre_m: tuple[float, float] = (0.0, 0.0),
    start_rad: float = -np.pi / 2, sweep_rad: float = np.pi, width_m: float = 4.0,
    left: LineKind = LineKind.DASHED, right: LineKind = LineKind.SOLID,
    speed_limit_mps: float = 15.0, points: int = 120,
) -> Lane:
    """A counter-clockwise arc lane (its left side faces the arc's centre)."""
    angle = np.linspace(start_rad, start_rad + sweep_rad, points)
    direction = np.stack([np.cos(angle), np.sin(angle)], 1)
    c = np.asarray(centre_m)
    return Lane(lane_id, c + radius_m * direction, c + (radius_m - width_m / 2) * direction,
                c + (radius_m + width_m / 2) * direction, left, right, width_m, speed_limit_mps)


def highway_map(map_id: str = "straight", lanes: int = 3) -> MapData:
    """Eastbound lanes at y = 0, 4, 8, ...; solid outer edges; lane 0 stops at x = 30 m."""
    items = []
    for k in range(lanes):
        left = LineKind.SOLID if k == lanes - 1 else LineKind.DASHED
        right = LineKind.SOLID if k == 0 else LineKind.NONE
        items.append(straight_lane(f"a->b:{k}", 4.0 * k, left=left, right=right,
                                   speed_limit_mps=20.0 + 5.0 * k))
    stop = StopLine("a->b:0", np.array([[30.0, -2.0], [30.0, 2.0]]))
    light = TrafficLight("light0", np.array([30.0, -3.0]), ("a->b:0",))
    return MapData(map_id, tuple(items), (stop,), (light,))


def curved_map(map_id: str = "curved") -> MapData:
    """Two concentric arc lanes around (0, 50) m, radii 48 and 52 m, plus a straight approach."""
    lanes = (
        arc_lane("arc:0", 50.0, (0.0, 50.0), left=LineKind.DASHED, right=LineKind.SOLID),
        arc_lane("arc:1", 46.0, (0.0, 50.0), left=LineKind.SOLID, right=LineKind.NONE,
                 speed_limit_mps=12.0),
        straight_lane("in:0", 0.0, x0_m=-100.0, x1_m=0.0, right=LineKind.SOLID, points=30),
    )
    return MapData(map_id, lanes, (), (TrafficLight("l", np.array([0.0, -3.0]), ("in:0",)),))


def empty_map(map_id: str = "empty") -> MapData:
    return MapData(map_id)


def scene(
    the_map: MapData, ego_pose=(0.0, 0.0, 0.0), agents: np.ndarray | None = None,
    light_states: np.ndarray | None = None, future_poses: np.ndarray | None = None,
    future_agents: np.ndarray | None = None, past_poses: np.ndarray | None = None,
    route_m: np.ndarray | None = None, ego_length_m: float = 4.5, ego_width_m: float = 2.0,
) -> Scene:
    """A Scene; ``agents`` [T, A, 5] (all valid unless NaN in x), lights default to RED."""
    pose = np.asarray(ego_pose, np.float64)
    if agents is None:
        agents = np.zeros((5, 0, 5))
    valid = np.isfinite(agents[..., 0])
    if light_states is None:
        light_states = np.full((5, len(the_map.lights)), 3, np.uint8)
    future_valid = None if future_agents is None else np.isfinite(future_agents[..., 0])
    return Scene(
        map=the_map, ego_pose=pose, ego_speed_mps=10.0, ego_length_m=ego_length_m,
        ego_width_m=ego_width_m,
        past_poses=pose[None] if past_poses is None else past_poses,
        route_m=np.zeros((0, 2)) if route_m is None else route_m,
        light_states=light_states, agents=np.where(valid[..., None], agents, 0.0),
        agents_valid=valid, future_poses=future_poses,
        future_agents=None if future_agents is None else np.nan_to_num(future_agents),
        future_agents_valid=future_valid,
    )


def box_history(*boxes: tuple[float, float, float, float, float], steps: int = 5) -> np.ndarray:
    """[steps, A, 5]: the same boxes at every history step."""
    return np.repeat(np.array(boxes, np.float64)[None], steps, 0)
