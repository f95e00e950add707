"""Leader and follower search without projecting every road user onto every lane.

highway-env's neighbour search projects each road user onto the searched lanes, for every
vehicle at every tick: quadratic in the vehicle count, and most of the simulation's time with
50 vehicles. A road user can only pass the search's ``on_lane`` test inside a box around the
lane's reach (its length plus a vehicle length at either end, half its width plus the margin
beside it), so users outside every searched lane's box are skipped before any projection. The
search's result is the same: the skipped users are the ones it would have rejected, and the
others are visited in the same order (``tests/test_nearby.py`` replays episodes both ways).
"""

from __future__ import annotations

import numpy as np
from highway_env.road.lane import AbstractLane, CircularLane, SineLane, StraightLane
from highway_env.vehicle.objects import Landmark

SEARCH_MARGIN_M = 1.0  # the margin the neighbour searches pass to on_lane
_PAD_M = 0.5  # slack beyond the exact reach: rounding, and the chords of a sampled box
_BOX_STEP_M = 1.0  # centre-line sampling step of the box of other lane kinds


def maybe_on_lane(lane: AbstractLane, xy: np.ndarray) -> np.ndarray:
    """[N] bool: False only where ``lane.on_lane(xy[k], margin=SEARCH_MARGIN_M)`` is surely
    False. ``xy``: [N, 2] positions (highway-env frame). Straight, sine and circular lanes are
    tested in their own coordinates (vectorised, with ``_PAD_M`` of slack); other kinds within
    a box around their reach."""
    reach_m = AbstractLane.VEHICLE_LENGTH + _PAD_M
    half_m = lane.width_at(0.0) / 2 + SEARCH_MARGIN_M + _PAD_M
    if isinstance(lane, StraightLane):  # SineLane included: its axis, widened by the amplitude
        delta = xy - lane.start
        along = delta @ lane.direction
        beside = np.abs(delta @ lane.direction_lateral)
        if isinstance(lane, SineLane):
            half_m += abs(lane.amplitude)
        return (along >= -reach_m) & (along <= lane.length + reach_m) & (beside <= half_m)
    if isinstance(lane, CircularLane):
        delta = xy - lane.center
        turned = np.arctan2(delta[:, 1], delta[:, 0]) - lane.start_phase
        turned = (turned + np.pi) % (2 * np.pi) - np.pi
        along = lane.direction * turned * lane.radius
        radial = np.abs(lane.radius - np.linalg.norm(delta, axis=1))
        near_cut = np.abs(np.abs(turned) - np.pi) < 1e-6  # where wrap_to_pi may flip sides
        return (((along >= -reach_m) & (along <= lane.length + reach_m)) | near_cut) & (
            radial <= half_m)
    x0, y0, x1, y1 = _reach_box(lane)
    return (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)


def _reach_box(lane: AbstractLane) -> np.ndarray:
    """[x_min, y_min, x_max, y_max] around the lane's reach, computed once per lane."""
    box = lane.__dict__.get("_reach_box")
    if box is None:
        reach_m = AbstractLane.VEHICLE_LENGTH
        s_m = np.arange(-reach_m, lane.length + reach_m + _BOX_STEP_M, _BOX_STEP_M)
        centre = np.array([lane.position(s, 0.0) for s in s_m])
        half_m = max(lane.width_at(s) for s in s_m) / 2 + SEARCH_MARGIN_M + 2 * _PAD_M
        box = np.concatenate([centre.min(0) - half_m, centre.max(0) + half_m])
        lane.__dict__["_reach_box"] = box
    return box


def candidates(road, vehicle, lanes: list[AbstractLane]) -> list:
    """The road users (vehicles, then objects, in the road's order) other than ``vehicle``
    and landmarks that may be on at least one of ``lanes`` (``maybe_on_lane``)."""
    users = [v for v in road.vehicles + road.objects
             if v is not vehicle and not isinstance(v, Landmark)]
    if not users:
        return users
    xy = np.array([v.position for v in users])  # [N, 2]
    inside = np.zeros(len(users), bool)
    for lane in lanes:
        inside |= maybe_on_lane(lane, xy)
    return [v for v, keep in zip(users, inside, strict=True) if keep]


def front_and_rear(road, vehicle, s_m: float, searched: list[tuple[AbstractLane, float]]
                   ) -> tuple[object, float | None, object, float | None]:
    """The search's core: over ``candidates`` of the ``searched`` (lane, offset_m) pairs, the
    nearest road user at or ahead of ``s_m`` and the nearest behind it along them, with their
    positions along the path: ``(front, s_front_m, rear, s_rear_m)`` (None where there is none).
    Each user counts on the first searched lane it is on."""
    s_front = s_rear = None
    v_front = v_rear = None
    for v in candidates(road, vehicle, [search_lane for search_lane, _ in searched]):
        for search_lane, offset_m in searched:
            s_v, lat_v = search_lane.local_coordinates(v.position)
            if not search_lane.on_lane(v.position, s_v, lat_v, margin=SEARCH_MARGIN_M):
                continue
            s_v += offset_m
            if s_m <= s_v and (s_front is None or s_v <= s_front):
                s_front, v_front = s_v, v
            if s_v < s_m and (s_rear is None or s_v > s_rear):
                s_rear, v_rear = s_v, v
            break
    return v_front, s_front, v_rear, s_rear


def stock_neighbour_vehicles(road, vehicle, lane_index=None):
    """highway-env's ``Road.neighbour_vehicles`` (its connected-lanes option included), over
    ``candidates`` only: the same leader and follower, found faster. Installed on a stock
    env's road by ``chauffeurnet.sim.stock``."""
    lane_index = lane_index or vehicle.lane_index
    if not lane_index:
        return None, None
    lane = road.network.get_lane(lane_index)
    s_m = lane.local_coordinates(vehicle.position)[0]
    searched = [(lane, 0.0)]
    if road.neighbour_vehicles_connected_lanes:
        _from, _to, _id = lane_index
        for next_lanes in road.network.graph.get(_to, {}).values():
            if _id < len(next_lanes):
                searched.append((next_lanes[_id], lane.length))
            elif next_lanes:
                searched.append((next_lanes[0], lane.length))
        for to_dict in road.network.graph.values():
            if _from in to_dict:
                prev_lanes = to_dict[_from]
                if _id < len(prev_lanes):
                    prev = prev_lanes[_id]
                elif prev_lanes:
                    prev = prev_lanes[0]
                else:
                    continue
                searched.append((prev, -prev.length))
    v_front, _, v_rear, _ = front_and_rear(road, vehicle, s_m, searched)
    return v_front, v_rear
