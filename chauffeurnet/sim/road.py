"""A highway-env Road that carries a signal controller and a clock, plus path look-ahead."""

from __future__ import annotations

from typing import TYPE_CHECKING
from weakref import WeakKeyDictionary

import numpy as np
from highway_env.road.lane import AbstractLane
from highway_env.road.road import Road, RoadNetwork

from chauffeurnet.sim.lights import SignalController
from chauffeurnet.sim.nearby import front_and_rear

if TYPE_CHECKING:
    from highway_env.vehicle.kinematics import Vehicle

LaneIndex = tuple[str, str, int]
Route = list[LaneIndex]


class SignalRoad(Road):
    """A Road whose vehicles can ask for light states at the current simulation time.

    ``time_s`` is counted in ticks (``ticks * dt``) so that it lands exactly on policy-step
    boundaries, where the env's own ``time`` is compared with it.
    """

    def __init__(
        self,
        network: RoadNetwork,
        np_random: np.random.Generator,
        signals: SignalController | None = None,
        record_history: bool = False,
    ) -> None:
        super().__init__(
            network=network,
            np_random=np_random,
            record_history=record_history,
            neighbour_vehicles_connected_lanes=True,
        )
        self.signals = signals or SignalController({}, [])
        self.ticks = 0
        self.dt_s = 0.0

    @property
    def time_s(self) -> float:
        return self.ticks * self.dt_s

    def step(self, dt: float) -> None:
        super().step(dt)
        self.dt_s = dt
        self.ticks += 1

    def neighbour_vehicles(self, vehicle: Vehicle, lane_index: LaneIndex | None = None):
        """``neighbours_with_gaps`` without the gaps (stock signature)."""
        front, _, rear, _ = neighbours_with_gaps(self, vehicle, lane_index)
        return front, rear


def neighbours_with_gaps(road: Road, vehicle: Vehicle, lane_index: LaneIndex | None = None):
    """Stock leader / follower search over the lane (default the vehicle's) and the lanes
    connected to it, with the gaps it measured: ``(front, front_gap_m, rear, rear_gap_m)``,
    centre to centre along those lanes (inf where there is no such vehicle). Unlike stock, a
    connected lane pointing back the way we came (the opposite carriageway that starts where
    an exit lane ends) is not a continuation. The search itself is
    ``chauffeurnet.sim.nearby.front_and_rear``. A function, not a method: our vehicles also drive
    on highway-env's own roads."""
    lane_index = lane_index or vehicle.lane_index
    if not lane_index:
        return None, np.inf, None, np.inf
    network = road.network
    lane = network.get_lane(lane_index)
    s_m = lane.local_coordinates(vehicle.position)[0]
    _from, _to, _id = lane_index
    searched = [(lane, 0.0)]
    for lanes in network.graph.get(_to, {}).values():
        nxt = lanes[min(_id, len(lanes) - 1)]
        if same_direction(lane.heading_at(lane.length), nxt.heading_at(0.0)):
            searched.append((nxt, lane.length))
    for to_dict in network.graph.values():
        lanes = to_dict.get(_from)
        if lanes:
            prev = lanes[min(_id, len(lanes) - 1)]
            if same_direction(prev.heading_at(prev.length), lane.heading_at(0.0)):
                searched.append((prev, -prev.length))
    v_front, s_front, v_rear, s_rear = front_and_rear(road, vehicle, s_m, searched)
    front_gap_m = np.inf if s_front is None else float(s_front - s_m)
    rear_gap_m = np.inf if s_rear is None else float(s_m - s_rear)
    return v_front, front_gap_m, v_rear, rear_gap_m


def reached(vehicle: Vehicle, destination: tuple[str, str, float] | None) -> bool:
    """Whether ``vehicle`` is on road (from, to) of ``destination`` at least s_m along it."""
    if destination is None:
        return False
    _from, _to, s_m = destination
    if vehicle.lane_index[:2] != (_from, _to):
        return False
    return bool(vehicle.lane.local_coordinates(vehicle.position)[0] >= s_m)


def same_direction(heading_a_rad: float, heading_b_rad: float) -> bool:
    """Two headings point the same way when they differ by less than 120 degrees: a lane
    continues another, a road user is not oncoming."""
    return abs((heading_b_rad - heading_a_rad + np.pi) % (2 * np.pi) - np.pi) < 2 * np.pi / 3


def next_lane_on_path(
    network: RoadNetwork, lane_index: LaneIndex, route: Route | None
) -> LaneIndex | None:
    """The lane after ``lane_index``: the route's next road, else the only road onward."""
    _from, _to, _id = lane_index
    onward = network.graph.get(_to, {})
    if not onward:
        return None
    next_to, next_id = None, None
    for r_from, r_to, r_id in route or []:
        if r_from == _to:
            next_to, next_id = r_to, r_id
            break
    if next_to is None:
        if len(onward) != 1:
            return None
        next_to = next(iter(onward))
    lanes = onward.get(next_to)
    if not lanes:
        return None
    if next_id is None or next_id >= len(lanes):
        if len(lanes) == len(network.graph[_from][_to]):
            next_id = _id
        else:  # lane counts differ: take the lane nearest to where this one ends
            end = network.get_lane(lane_index).position(network.get_lane(lane_index).length, 0)
            next_id = int(np.argmin([lane.distance(end) for lane in lanes]))
    return _to, next_to, next_id


def lanes_ahead(
    network: RoadNetwork,
    lane_index: LaneIndex,
    route: Route | None,
    position: np.ndarray,
    horizon_m: float,
    max_lanes: int = 8,
) -> list[tuple[LaneIndex, AbstractLane, float]]:
    """Lanes along the path from ``position``: (index, lane, start_m).

    ``start_m`` is the distance along the path from ``position`` to the lane's start; it is
    negative (minus the distance travelled on it) for the current lane.
    """
    lane = network.get_lane(lane_index)
    s_m = lane.local_coordinates(position)[0]
    out = [(tuple(lane_index), lane, -s_m)]
    start_m = lane.length - s_m
    index = tuple(lane_index)
    while start_m < horizon_m and len(out) < max_lanes:
        index = next_lane_on_path(network, index, route)
        if index is None:
            break
        lane = network.get_lane(index)
        out.append((index, lane, start_m))
        start_m += lane.length
    return out


_OPPOSED_CACHE: WeakKeyDictionary = WeakKeyDictionary()


def opposed_lanes(network: RoadNetwork) -> frozenset[LaneIndex]:
    """Lanes that share their ground with a lane of the opposite direction: the oncoming half
    of an undivided street, where overtaking means driving against traffic. A lane counts
    when its midpoint lies on a lane heading more than 120 degrees away. Cached per network
    (networks are built once per episode and not changed)."""
    cached = _OPPOSED_CACHE.get(network)
    if cached is not None:
        return cached
    indices = [(a, b, i) for a, to in network.graph.items() for b, lanes in to.items()
               for i in range(len(lanes))]
    opposed = set()
    for index in indices:
        lane = network.get_lane(index)
        mid_xy = lane.position(lane.length / 2, 0.0)
        heading = lane.heading_at(lane.length / 2)
        for other in indices:
            other_lane = network.get_lane(other)
            if other == index or not other_lane.on_lane(mid_xy):
                continue
            s_m = other_lane.local_coordinates(mid_xy)[0]
            if not same_direction(heading, other_lane.heading_at(s_m)):
                opposed.add(index)
                break
    result = frozenset(opposed)
    _OPPOSED_CACHE[network] = result
    return result


OFFROAD_MARGIN_M = 0.5


def is_offroad(road: Road, vehicle: Vehicle) -> bool:
    """True when the vehicle's centre lies more than ``OFFROAD_MARGIN_M`` outside every lane.

    The margin absorbs the slivers where highway-env's lane pieces do not tile the road (the
    sine links of the roundabout meet the ring with a gap of a few decimetres); a car whose
    centre is beyond it has half its body off the drivable area.
    """
    margin = OFFROAD_MARGIN_M
    if vehicle.lane is not None and vehicle.lane.on_lane(vehicle.position, margin=margin):
        return False
    return not any(lane.on_lane(vehicle.position, margin=margin)
                   for lane in road.network.lanes_list())
