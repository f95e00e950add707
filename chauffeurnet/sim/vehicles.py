"""Traffic that obeys lights and speed limits: IDM + MOBIL with virtual stop-line leaders.

``TrafficVehicle`` defines every class constant of IDMVehicle / ControlledVehicle / Vehicle on
itself: stock ``IntersectionEnv`` assigns ``IDMVehicle.DISTANCE_WANTED`` and friends
process-wide, and our behaviour must not change because some stock env ran in the same process.

Rules on top of stock IDM (all expressed as extra IDM constraints, the minimum wins):
- a red stop line ahead is a stationary leader; so is a yellow one when the vehicle can stop
  with at most ``YELLOW_STOP_DECEL_MPS2`` (decided once per yellow phase, so it never dithers);
- a lower speed limit ahead is anticipated at ``LIMIT_DECEL_MPS2`` (stock IDM only clips the
  target speed to the current lane's limit, verified in highway_env.vehicle.behavior);
- entering a lane of higher ``priority`` (roundabout ring) from a lower one, the vehicle yields
  to anyone due at the merge point within ``YIELD_GAP_S`` of itself.
"""

from __future__ import annotations

import itertools

import numpy as np
from highway_env import utils
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.kinematics import Vehicle

from chauffeurnet.sim.road import LaneIndex, lanes_ahead, neighbours_with_gaps
from rasterizer.scene import LightState


class TrafficVehicle(IDMVehicle):
    """A road user driven by IDM + MOBIL that also stops for lights and respects limits."""

    kind = "car"

    # Vehicle
    LENGTH = 5.0  # [m]
    WIDTH = 2.0  # [m]
    DEFAULT_INITIAL_SPEEDS = (23, 25)  # [m/s]
    MAX_SPEED = 40.0  # [m/s]
    MIN_SPEED = -40.0  # [m/s]
    HISTORY_SIZE = 30
    # ControlledVehicle
    TAU_ACC = 0.6  # [s]
    TAU_HEADING = 0.2  # [s]
    TAU_LATERAL = 0.6  # [s]
    TAU_PURSUIT = 0.5 * TAU_HEADING  # [s]
    KP_A = 1 / TAU_ACC
    KP_HEADING = 1 / TAU_HEADING
    KP_LATERAL = 1 / TAU_LATERAL  # [1/s]
    MAX_STEERING_ANGLE = np.pi / 3  # [rad]
    DELTA_SPEED = 5  # [m/s]
    # IDMVehicle
    ACC_MAX = 6.0  # [m/s2]
    COMFORT_ACC_MAX = 3.0  # [m/s2]
    COMFORT_ACC_MIN = -5.0  # [m/s2]
    DISTANCE_WANTED = 5.0 + 5.0  # [m] centre to centre: 5 m bumper gap for 5 m cars
    TIME_WANTED = 1.5  # [s]
    DELTA = 4.0
    DELTA_RANGE = (3.5, 4.5)
    POLITENESS = 0.0
    LANE_CHANGE_MIN_ACC_GAIN = 0.2  # [m/s2]
    LANE_CHANGE_MAX_BRAKING_IMPOSED = 2.0  # [m/s2]
    LANE_CHANGE_DELAY = 1.0  # [s]
    # ours
    STOP_GAP_M = 1.0  # front bumper to stop line when stopped
    YELLOW_STOP_DECEL_MPS2 = 3.0  # stop for yellow if it takes at most this
    LIMIT_DECEL_MPS2 = 2.0  # braking used to anticipate a lower limit ahead
    LOOKAHEAD_M = 150.0
    YIELD_GAP_S = 2.5
    YIELD_HORIZON_M = 40.0

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.vehicle_id = -1  # the env assigns a stable id
        self._rules_acc_mps2 = np.inf
        self._yellow_stop: dict[LaneIndex, bool] = {}

    # ---- decision ------------------------------------------------------------------------
    def act(self, action: dict | str | None = None) -> None:
        """Stock IDMVehicle.act, except that the leader found on each lane (current and
        target) is followed at its gap along that lane. Stock measures both along the current
        lane: just past a roundabout exit's node, still on the ring but aiming at the exit, a
        car far down the exit projects a few metres ahead on the ring, and the vehicle stopped
        there for good."""
        if self.crashed:
            return
        self._rules_acc_mps2 = self.rules_acceleration()
        self.follow_road()
        if self.enable_lane_change:
            self.change_lane_policy()
        steering = np.clip(self.steering_control(self.target_lane_index),
                           -self.MAX_STEERING_ANGLE, self.MAX_STEERING_ANGLE)
        acc = np.inf
        for lane_index in dict.fromkeys((self.lane_index, self.target_lane_index)):
            front, gap_m, _, _ = neighbours_with_gaps(self.road, self, lane_index)
            acc = min(acc, self.acceleration(self, front, gap_m=gap_m))
        acc = np.clip(acc, -self.ACC_MAX, self.ACC_MAX)
        Vehicle.act(self, {"steering": float(steering), "acceleration": float(acc)})

    def step(self, dt: float) -> None:
        # IDM asks for braking even at standstill; stock vehicles then roll backwards
        if not self.crashed and self.speed + self.action["acceleration"] * dt < 0:
            self.action["acceleration"] = -self.speed / dt
        super().step(dt)

    def plan_route_to(self, destination: str) -> TrafficVehicle:
        """Stock routing, but free to use any lane of the current road (stock pins the first)."""
        super().plan_route_to(destination)
        if self.route:
            self.route[0] = (*self.route[0][:2], None)
        return self

    def acceleration(self, ego_vehicle, front_vehicle=None, rear_vehicle=None,
                     gap_m: float | None = None) -> float:
        """Stock IDM; ``gap_m`` (centre to centre) replaces the stock gap, measured along
        ``ego_vehicle``'s current lane, when the caller measured it along the right lane."""
        if front_vehicle is not None and gap_m is not None:
            acc = super().acceleration(ego_vehicle) - self.COMFORT_ACC_MAX * (
                self.desired_gap(ego_vehicle, front_vehicle) / utils.not_zero(gap_m)) ** 2
        else:
            acc = super().acceleration(ego_vehicle, front_vehicle, rear_vehicle)
        if ego_vehicle is self:
            acc = min(acc, self._rules_acc_mps2)
        return acc

    def rules_acceleration(self) -> float:
        """The tightest of the light, limit-anticipation and yielding constraints [m/s2]."""
        path = lanes_ahead(self.road.network, self.lane_index, self.route, self.position,
                           self.LOOKAHEAD_M)
        v_mps = max(self.speed, 0.0)
        acc = np.inf
        for _, lane, start_m in path[1:]:
            if lane.speed_limit is not None:
                reach_m = max(start_m - self.LENGTH / 2, 0.0)
                allowed_mps = np.sqrt(lane.speed_limit**2 + 2 * self.LIMIT_DECEL_MPS2 * reach_m)
                acc = min(acc, self._free_acceleration(v_mps, allowed_mps))
        acc = min(acc, self._light_acceleration(path, v_mps))
        acc = min(acc, self._yield_acceleration(path, v_mps))
        return acc

    def _free_acceleration(self, v_mps: float, v0_mps: float) -> float:
        return self.COMFORT_ACC_MAX * (1 - (v_mps / utils.not_zero(v0_mps)) ** self.DELTA)

    def _stop_acceleration(self, gap_m: float, v_mps: float) -> float:
        """IDM towards a stationary leader ``gap_m`` ahead of the front bumper."""
        ab = -self.COMFORT_ACC_MAX * self.COMFORT_ACC_MIN
        s_star_m = self.STOP_GAP_M + v_mps * self.TIME_WANTED + v_mps**2 / (2 * np.sqrt(ab))
        return self.COMFORT_ACC_MAX * (1 - (s_star_m / max(gap_m, 0.05)) ** 2)

    def _light_acceleration(self, path, v_mps: float) -> float:
        signals = getattr(self.road, "signals", None)
        if signals is None or not signals.heads:
            return np.inf
        for index, _, start_m in path:
            stop = signals.stop_on(index)
            if stop is None:
                continue
            gap_m = start_m + stop.s_m - self.LENGTH / 2  # front bumper to line
            if gap_m < -0.5:
                continue  # already across
            state = signals.lane_state(index, self.road.time_s)
            if state == LightState.GREEN:
                self._yellow_stop.pop(index, None)
                return np.inf
            if state == LightState.YELLOW:
                if index not in self._yellow_stop:
                    need_mps2 = v_mps**2 / (2 * max(gap_m - self.STOP_GAP_M, 0.05))
                    self._yellow_stop[index] = need_mps2 <= self.YELLOW_STOP_DECEL_MPS2
                if not self._yellow_stop[index]:
                    return np.inf
            if gap_m < 0:
                return np.inf  # the bumper is over the line: stopping now helps no one
            return self._stop_acceleration(gap_m, v_mps)
        return np.inf

    def _yield_acceleration(self, path, v_mps: float) -> float:
        for (_, lane, _), (next_index, next_lane, start_m) in itertools.pairwise(path):
            if start_m > self.YIELD_HORIZON_M:
                return np.inf
            if next_lane.priority <= lane.priority:
                continue
            gap_m = start_m - self.LENGTH / 2
            if v_mps**2 / (2 * max(gap_m, 0.05)) > -self.COMFORT_ACC_MIN:
                return np.inf  # too late to stop comfortably: committed
            v_top_mps = next_lane.speed_limit or self.target_speed
            t_me_s = self._reach_time_s(start_m, v_mps, v_top_mps)
            if self._priority_traffic_due(next_index, t_me_s + self.YIELD_GAP_S):
                return self._stop_acceleration(gap_m, v_mps)
            return np.inf
        return np.inf

    def _reach_time_s(self, distance_m: float, v_mps: float, v_top_mps: float) -> float:
        """Time to drive ``distance_m`` from ``v_mps``, speeding up at ``COMFORT_ACC_MAX`` to
        at most ``max(v_mps, v_top_mps)``. A vehicle waiting at the give-way line reaches the
        ring in ~2 s; distance / max(speed, 1 m/s) said ~4 s, so with ``YIELD_GAP_S`` it
        waited for any ring car due within 6.6 s and stood at the line for 5 s and more."""
        a_mps2 = self.COMFORT_ACC_MAX
        v_top_mps = max(v_mps, v_top_mps, 0.1)
        distance_m = max(distance_m, 0.0)
        speedup_m = (v_top_mps**2 - v_mps**2) / (2 * a_mps2)
        if distance_m <= speedup_m:
            return (np.sqrt(v_mps**2 + 2 * a_mps2 * distance_m) - v_mps) / a_mps2
        return (v_top_mps - v_mps) / a_mps2 + (distance_m - speedup_m) / v_top_mps

    def _priority_traffic_due(self, merge_index: LaneIndex, within_s: float) -> bool:
        """Is anyone else heading into road ``merge_index[:2]`` due within ``within_s``?"""
        node = merge_index[0]
        for other in self.road.vehicles:
            if other is self or other.lane_index is None:
                continue
            if other.lane_index[:2] == self.lane_index[:2]:
                continue
            other_path = lanes_ahead(self.road.network, other.lane_index,
                                     getattr(other, "route", None), other.position,
                                     self.YIELD_HORIZON_M, max_lanes=3)
            for (index, lane, start_m), following in zip(other_path, [*other_path[1:], None],
                                                         strict=True):
                if index[1] != node:
                    continue
                if following is not None and following[0][:2] != merge_index[:2]:
                    break  # it leaves before our merge point
                reach_m = start_m + lane.length
                if reach_m > -other.LENGTH and reach_m / max(other.speed, 0.5) < within_s:
                    return True
                break
        return False


class TrafficTruck(TrafficVehicle):
    """A longer, wider road user with a longer jam distance."""

    kind = "truck"
    LENGTH = 9.0  # [m]
    WIDTH = 2.5  # [m]
    DISTANCE_WANTED = 5.0 + 9.0  # [m]


class ParkedVehicle(Vehicle):
    """A car parked in a lane: it never moves and takes no actions."""

    kind = "parked"
    LENGTH = 4.8  # [m]
    WIDTH = 1.9  # [m]

    def __init__(self, road, position, heading: float = 0.0) -> None:
        super().__init__(road, position, heading, speed=0.0)
        self.vehicle_id = -1

    def act(self, action: dict | str | None = None) -> None:
        self.action = {"steering": 0.0, "acceleration": 0.0}
