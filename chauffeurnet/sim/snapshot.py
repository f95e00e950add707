"""Read any highway-env env into the project's vector data (world frame, rasterizer.scene).

Works on our scenarios and on stock highway-env envs (highway, merge, roundabout,
intersection, racetrack, ...). Besides ``chauffeurnet.sim`` itself this is the only module that
reads highway-env internals. Frames: every output is in the right-handed world frame, via
``chauffeurnet.sim.frame``.

Controls in a Frame are (steering_rad, acceleration_mps2) exactly as the ego's kinematic
model last applied them, in highway-env's sign: steering > 0 turns to the driver's right
(world heading decreases). That is also the sign ``env.step`` takes, so logged controls replay
as actions unchanged.
"""

from __future__ import annotations

import hashlib

import numpy as np
from highway_env.road.lane import AbstractLane, LineType
from highway_env.vehicle.objects import Landmark, Obstacle

from chauffeurnet.data.episode import Frame
from chauffeurnet.sim.frame import heading_to_world, xy_to_world
from chauffeurnet.sim.road import is_offroad, lanes_ahead
from rasterizer.scene import Lane, LineKind, MapData, StopLine, TrafficLight

SAMPLE_STEP_M = 1.0  # centre-line spacing: curves of 10 m radius stay within 1.3 cm
LINE_KINDS = {
    LineType.NONE: LineKind.NONE,
    LineType.STRIPED: LineKind.DASHED,
    LineType.CONTINUOUS: LineKind.SOLID,
    LineType.CONTINUOUS_LINE: LineKind.SOLID,
}


def lane_id(index: tuple) -> str:
    """The map's name for a highway-env lane index (from, to, id)."""
    return f"{index[0]}>{index[1]}>{index[2]}"


def _sample(lane: AbstractLane, lateral_of_s, s_m: np.ndarray) -> np.ndarray:
    return np.array([lane.position(s, lateral_of_s(s)) for s in s_m], dtype=np.float64)


def _lane_to_map(index: tuple, lane: AbstractLane) -> Lane:
    n = max(2, int(np.ceil(lane.length / SAMPLE_STEP_M)) + 1)
    s_m = np.linspace(0.0, lane.length, n)
    centre = _sample(lane, lambda s: 0.0, s_m)
    # highway-env's lateral axis points to the driver's right
    left = _sample(lane, lambda s: -lane.width_at(s) / 2, s_m)
    right = _sample(lane, lambda s: lane.width_at(s) / 2, s_m)
    line_types = list(getattr(lane, "line_types", None) or [LineType.NONE, LineType.NONE])
    limit = lane.speed_limit
    return Lane(
        lane_id=lane_id(index),
        centre_m=xy_to_world(centre),
        left_boundary_m=xy_to_world(left),
        right_boundary_m=xy_to_world(right),
        left_line=LINE_KINDS.get(line_types[0], LineKind.NONE),
        right_line=LINE_KINDS.get(line_types[1], LineKind.NONE),
        width_m=float(lane.width_at(0.0)),
        speed_limit_mps=float("nan") if limit is None else float(limit),
    )


def _signals(env):
    return getattr(env.unwrapped.road, "signals", None)


def read_map(env) -> MapData:
    """Every lane, stop line and light of the env's road network. ``map_id`` hashes the
    geometry, limits and signals, so the same network always gets the same id."""
    road = env.unwrapped.road
    lanes = tuple(_lane_to_map(index, lane) for index, lane in road.network.lanes_dict().items())
    stop_lines, lights = [], []
    signals = _signals(env)
    if signals is not None:
        for head in signals.heads:
            controlled = []
            for stop in head.stops:
                lane = road.network.get_lane(stop.lane_index)
                half_m = lane.width_at(stop.s_m) / 2
                ends = np.array([lane.position(stop.s_m, -half_m), lane.position(stop.s_m, half_m)])
                stop_lines.append(StopLine(lane_id(stop.lane_index), xy_to_world(ends)))
                controlled.append(lane_id(stop.lane_index))
            first = head.stops[0]
            lane = road.network.get_lane(first.lane_index)
            # the signal head stands at the kerb, just right of the first stop line
            position = lane.position(first.s_m, lane.width_at(first.s_m) / 2 + 1.0)
            lights.append(TrafficLight(head.light_id, xy_to_world(position), tuple(controlled)))
    digest = hashlib.sha1()
    for lane in lanes:
        digest.update(lane.lane_id.encode())
        digest.update(np.round(lane.centre_m, 3).tobytes())
        digest.update(np.array([lane.width_m, lane.speed_limit_mps, lane.left_line,
                                lane.right_line]).tobytes())
    for stop in stop_lines:
        digest.update(stop.lane_id.encode())
        digest.update(np.round(stop.points_m, 3).tobytes())
    return MapData(f"hw-{digest.hexdigest()[:16]}", lanes, tuple(stop_lines), tuple(lights))


def _stable_id(env, obj) -> int:
    """Our vehicles carry ``vehicle_id``; others (stock envs) get one on first sight, kept on
    the object itself so that a deep copy of the env (a forked simulation) keeps it too."""
    given = getattr(obj, "vehicle_id", -1)
    if given is not None and given >= 0:
        return int(given)
    if getattr(obj, "chauffeur_id", None) is None:
        u = env.unwrapped
        count = u.__dict__.get("chauffeur_ids_given", 0)
        u.chauffeur_ids_given = count + 1
        obj.chauffeur_id = 1_000_000 + count
    return int(obj.chauffeur_id)


def _kind(obj) -> str:
    kind = getattr(obj, "kind", None)
    if kind:
        return kind
    if isinstance(obj, Obstacle):
        return "obstacle"
    return "truck" if obj.LENGTH > 6.0 else "car"


def _state(obj) -> list[float]:
    x_m, y_m = xy_to_world(obj.position)
    return [x_m, y_m, heading_to_world(obj.heading), float(obj.speed), float(obj.LENGTH),
            float(obj.WIDTH)]


def read_frame(env) -> Frame:
    """The env's current state: ego, controls, every other road user, lights, flags."""
    u = env.unwrapped
    road, ego = u.road, u.vehicle
    others = [v for v in road.vehicles if v is not ego]
    others += [o for o in road.objects if not isinstance(o, Landmark)]
    signals = _signals(env)
    time_s = float(u.time)
    lights = signals.states(time_s) if signals is not None else []
    action = getattr(ego, "action", None) or {}
    controls = np.array([action.get("steering", np.nan), action.get("acceleration", np.nan)],
                        dtype=np.float64)
    return Frame(
        time_s=time_s,
        ego=np.array(_state(ego), dtype=np.float64),
        controls=controls,
        agent_ids=np.array([_stable_id(env, v) for v in others], dtype=np.int64),
        agent_kinds=[_kind(v) for v in others],
        agents=np.array([_state(v) for v in others], dtype=np.float64).reshape(-1, 6),
        light_states=np.array([int(s) for s in lights], dtype=np.uint8),
        crashed=bool(ego.crashed),
        offroad=bool(is_offroad(road, ego)),
        red_light_violation=bool(getattr(u, "red_light_violation", False)),
    )


def read_route(env, horizon_m: float = 1000.0) -> np.ndarray:
    """The ego's route as a world polyline [R, 2]: the lanes of its planned route from its
    position (or, without one, its current lane and the only way onward), up to
    ``horizon_m`` ahead."""
    u = env.unwrapped
    ego = u.vehicle
    route = getattr(ego, "route", None)
    path = lanes_ahead(u.road.network, ego.lane_index, route, ego.position, horizon_m,
                       max_lanes=64)
    points = []
    for _, lane, start_m in path:
        s_from = max(-start_m, 0.0)
        s_to = min(lane.length, horizon_m - start_m)
        if s_to <= s_from:
            continue
        n = max(2, int(np.ceil((s_to - s_from) / (2 * SAMPLE_STEP_M))) + 1)
        points.append(np.array([lane.position(s, 0.0) for s in np.linspace(s_from, s_to, n)]))
    return xy_to_world(np.concatenate(points, 0)) if points else np.zeros((0, 2))
