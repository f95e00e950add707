"""The ego vehicle: driven by the expert, or by external steering / acceleration commands.

The expert is our ``TrafficVehicle`` (IDM + MOBIL, lights, limits, yielding) tuned to be a
good teacher: gentler acceleration and braking, a longer time gap, softer lateral gains
(steering reacts over ~0.35 s and lane offsets decay over ~1 s, so 5 Hz logs show no chatter),
lane changes that consider the followers (politeness), a longer stand-off behind stationary
obstacles so that it can still steer around them, and lane changes from low speed when a
stationary obstacle blocks its lane. On an undivided street it overtakes through the oncoming
lane only when every oncoming road user is far enough away for the whole pass, and returns to
its own lane as soon as it has cleared what it passed.

External mode: ``set_controls(steering_rad, acceleration_mps2)`` holds a command until the
next one. Steering uses highway-env's sign: positive steering turns clockwise seen from above,
i.e. to the driver's RIGHT (world heading decreases); negative turns left.
"""

from __future__ import annotations

import itertools

import numpy as np
from highway_env import utils
from highway_env.road.lane import CircularLane, SineLane
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.kinematics import Vehicle

from chauffeurnet.sim.road import (
    LaneIndex,
    lanes_ahead,
    neighbours_with_gaps,
    opposed_lanes,
    same_direction,
)
from chauffeurnet.sim.vehicles import TrafficVehicle


class EgoVehicle(TrafficVehicle):
    """The ego; ``mode`` is "expert" (drives itself) or "external" (takes commands)."""

    kind = "ego"

    TAU_ACC = 0.6  # [s]
    TAU_HEADING = 0.35  # [s]
    TAU_LATERAL = 1.0  # [s]
    TAU_PURSUIT = 0.5 * TAU_HEADING  # [s]
    KP_A = 1 / TAU_ACC
    KP_HEADING = 1 / TAU_HEADING
    KP_LATERAL = 1 / TAU_LATERAL  # [1/s]
    ACC_MAX = 5.0  # [m/s2]
    COMFORT_ACC_MAX = 2.0  # [m/s2]
    COMFORT_ACC_MIN = -3.5  # [m/s2]
    DISTANCE_WANTED = 5.0 + 5.0  # [m]
    TIME_WANTED = 1.8  # [s]
    DELTA = 4.0
    POLITENESS = 0.3
    LANE_CHANGE_MIN_ACC_GAIN = 0.3  # [m/s2]
    LANE_CHANGE_MAX_BRAKING_IMPOSED = 1.5  # [m/s2]
    LANE_CHANGE_DELAY = 1.0  # [s]
    LIMIT_DECEL_MPS2 = 1.5
    STATIC_STANDOFF_M = 6.0  # extra gap behind a stationary obstacle, room to steer around it
    STATIONARY_MPS = 0.5  # slower than this counts as a stationary obstacle
    MIN_STEER_SPEED_MPS = 2.0
    CREEP_SPEED_MPS = 3.0  # while pulling out around a stationary obstacle
    # Passing through an oncoming lane
    PULL_OUT_GAP_M = 30.0  # bumper to bumper: pull out around a stationary obstacle this close
    PASS_LOOKAHEAD_M = 100.0  # a stationary obstacle this close ahead is still being passed
    PASS_BEYOND_M = 15.0  # a pass ends this far past the obstacle's front (back in lane)
    PASS_ACC_MPS2 = 1.0  # the pass's average acceleration, for its duration
    ONCOMING_MARGIN_M = 25.0  # spare distance to an oncoming road user when the pass ends
    RETURN_CLEARANCE_M = 3.0  # bumper to bumper, ahead of what was passed, before returning
    ABORT_ROOM_M = 8.0  # bumper to bumper behind the obstacle to abort a pass into
    MAX_COMMAND_STEERING_RAD = np.pi / 3
    MAX_COMMAND_ACC_MPS2 = 6.0

    # How far ahead the pass decisions look for oncoming road users [m]; None: the whole road.
    # The planner's raster shows 64 m ahead while a pass needs 100-125 m clear: an expert that
    # sees only as far (scenario config ``expert_sight_m``) waits and aborts for what the
    # planner can see.
    oncoming_sight_m: float | None = None
    # Our scenarios' limits already fit their curves; highway-env's own roads carry 20 m/s on
    # 20 m radii, so in those the expert also keeps curves within this (chauffeurnet.sim.stock)
    curve_lateral_acc_mps2: float | None = None

    def __init__(self, road, position, heading: float = 0.0, speed: float = 0.0,
                 mode: str = "expert") -> None:
        if mode not in ("expert", "external"):
            raise ValueError(f"ego mode must be 'expert' or 'external', not {mode!r}")
        super().__init__(road, position, heading, speed, target_speed=Vehicle.MAX_SPEED)
        self.mode = mode
        self.vehicle_id = 0

    def set_controls(self, steering_rad: float, acceleration_mps2: float) -> None:
        """External command, held until the next one (clipped to the vehicle's limits)."""
        steering = float(np.clip(steering_rad, -self.MAX_COMMAND_STEERING_RAD,
                                 self.MAX_COMMAND_STEERING_RAD))
        acceleration = float(np.clip(acceleration_mps2, -self.MAX_COMMAND_ACC_MPS2,
                                     self.MAX_COMMAND_ACC_MPS2))
        Vehicle.act(self, {"steering": steering, "acceleration": acceleration})

    def act(self, action: dict | str | None = None) -> None:
        if self.mode == "external":
            return  # the command set by set_controls stays applied
        super().act(action)

    def step(self, dt: float) -> None:
        if self.mode == "external":  # the command is applied as given, reversing included
            Vehicle.step(self, dt)
            self.timer += dt
            return
        super().step(dt)

    def steering_control(self, target_lane_index) -> float:
        """Stock pursuit + lateral cascade, with the speed floored at ``MIN_STEER_SPEED_MPS``:
        near standstill the stock law divides by ~0 and bangs between full locks."""
        lane = self.road.network.get_lane(target_lane_index)
        s_m, lateral_m = lane.local_coordinates(self.position)
        v_mps = max(self.speed, self.MIN_STEER_SPEED_MPS)
        lane_heading = lane.heading_at(s_m + v_mps * self.TAU_PURSUIT)
        lateral_speed = -self.KP_LATERAL * lateral_m
        heading_cmd = np.arcsin(np.clip(lateral_speed / v_mps, -1, 1))
        heading_ref = lane_heading + np.clip(heading_cmd, -np.pi / 4, np.pi / 4)
        heading_rate = self.KP_HEADING * utils.wrap_to_pi(heading_ref - self.heading)
        slip = np.arcsin(np.clip(self.LENGTH / 2 / v_mps * heading_rate, -1, 1))
        steering = np.arctan(2 * np.tan(slip))
        return float(np.clip(steering, -self.MAX_STEERING_ANGLE, self.MAX_STEERING_ANGLE))

    def acceleration(self, ego_vehicle, front_vehicle=None, rear_vehicle=None,
                     gap_m: float | None = None) -> float:
        """While steering out from behind a stationary obstacle, creep instead of waiting for
        it: stock IDM keeps the ego stopped behind it, so the lane change never happens."""
        if (ego_vehicle is self and self._stationary(front_vehicle)
                and self.lane_index != self.target_lane_index):
            v_mps = max(self.speed, 0.0)
            centres_m = self.lane_distance_to(front_vehicle) if gap_m is None else gap_m
            bumpers_m = self._bumper_gap_m(centres_m, front_vehicle)
            return min(self._free_acceleration(v_mps, self.CREEP_SPEED_MPS),
                       self._stop_acceleration(bumpers_m, v_mps), self._rules_acc_mps2)
        return super().acceleration(ego_vehicle, front_vehicle, rear_vehicle, gap_m)

    def desired_gap(self, ego_vehicle, front_vehicle=None, projected: bool = True) -> float:
        gap_m = super().desired_gap(ego_vehicle, front_vehicle, projected)
        if ego_vehicle is self and self._stationary(front_vehicle):
            gap_m += self.STATIC_STANDOFF_M
        return gap_m

    def rules_acceleration(self) -> float:
        """Our traffic's rules; yielding at a merge to highway-env's stock traffic, which knows
        no priorities (on roundabout-v0's ring, its cars enter without looking); and, where
        ``curve_lateral_acc_mps2`` is set, speeds that keep curves within it."""
        acc = min(super().rules_acceleration(), self._unyielding_traffic_acceleration())
        if self.curve_lateral_acc_mps2 is not None:
            acc = min(acc, self._curve_acceleration(self.curve_lateral_acc_mps2))
        return acc

    def _curve_acceleration(self, lateral_acc_mps2: float) -> float:
        """Anticipate each curve ahead (like a lower limit) at sqrt(lateral_acc * radius)."""
        path = lanes_ahead(self.road.network, self.lane_index, self.route, self.position,
                           self.LOOKAHEAD_M)
        v_mps = max(self.speed, 0.0)
        acc = np.inf
        for _, lane, start_m in path:
            radius_m = _min_radius_m(lane)
            if radius_m is None:
                continue
            reach_m = max(start_m - self.LENGTH / 2, 0.0)
            allowed_mps = np.sqrt(lateral_acc_mps2 * radius_m
                                  + 2 * self.LIMIT_DECEL_MPS2 * reach_m)
            acc = min(acc, self._free_acceleration(v_mps, allowed_mps))
        return acc

    def _unyielding_traffic_acceleration(self) -> float:
        """Stop before the next node where another lane joins ours if a stock vehicle on it is
        due there within ``YIELD_GAP_S`` of the ego (unless it is too late to stop
        comfortably: then the ego is committed)."""
        stock = [v for v in self.road.vehicles
                 if isinstance(v, IDMVehicle) and not isinstance(v, TrafficVehicle)]
        if not stock:
            return np.inf
        path = lanes_ahead(self.road.network, self.lane_index, self.route, self.position,
                           self.YIELD_HORIZON_M)
        v_mps = max(self.speed, 0.0)
        for (before, _, _), (index, lane, start_m) in itertools.pairwise(path):
            gap_m = start_m - self.LENGTH / 2
            if gap_m > self.YIELD_HORIZON_M:
                return np.inf
            if gap_m < 0 or v_mps**2 / (2 * max(gap_m, 0.05)) > -self.COMFORT_ACC_MIN:
                continue  # at or past the node, or committed to it: look further on
            t_me_s = self._reach_time_s(start_m, v_mps, lane.speed_limit or self.target_speed)
            node = index[0]
            for other in stock:
                other_path = lanes_ahead(self.road.network, other.lane_index,
                                         getattr(other, "route", None), other.position,
                                         self.YIELD_HORIZON_M, max_lanes=3)
                for other_index, other_lane, other_start_m in other_path:
                    if other_index[1] != node:
                        continue
                    if other_index[:2] == before[:2]:
                        break  # on our own road behind or beside us: no merge
                    reach_m = other_start_m + other_lane.length
                    t_other_s = reach_m / max(other.speed, 0.5)
                    if reach_m > -other.LENGTH and abs(t_other_s - t_me_s) < self.YIELD_GAP_S:
                        return self._stop_acceleration(gap_m, v_mps)
                    break
        return np.inf

    def change_lane_policy(self) -> None:
        """Stock MOBIL, except that a stationary obstacle ahead allows changing at low speed,
        and that in an oncoming lane the only move is back to our own lane, when clear."""
        if self.lane_index != self.target_lane_index:
            super().change_lane_policy()  # stock handling of an ongoing change
            return
        if self.lane_index in opposed_lanes(self.road.network):
            self._return_from_oncoming_lane()
            return
        front, _ = self.road.neighbour_vehicles(self, self.lane_index)
        blocked = self._stationary(front) and self.lane_distance_to(front) < 40
        if abs(self.speed) >= 1 or not blocked:
            super().change_lane_policy()
            return
        if not self._lane_change_due():
            return
        for lane_index in self.road.network.side_lanes(self.lane_index):
            lane = self.road.network.get_lane(lane_index)
            if lane.is_reachable_from(self.position) and self.mobil(lane_index):
                self.target_lane_index = lane_index
                return

    def mobil(self, lane_index: LaneIndex) -> bool:
        """Stock MOBIL, except into an oncoming lane: there only around a stationary obstacle
        ``PULL_OUT_GAP_M`` ahead, and only when the pass can be completed. Stock MOBIL would
        take an oncoming car for a leader or a follower: the one we just let by would hold
        us back like a car closing in from behind."""
        if lane_index not in opposed_lanes(self.road.network):
            return super().mobil(lane_index)
        front, gap_m, _, _ = neighbours_with_gaps(self.road, self, self.lane_index)
        if not (self._stationary(front)
                and self._bumper_gap_m(gap_m, front) < self.PULL_OUT_GAP_M):
            return False
        return self._oncoming_clear(lane_index, gap_m + front.LENGTH / 2,
                                    self.ONCOMING_MARGIN_M)

    def _oncoming_clear(self, lane_index: LaneIndex, obstacle_end_m: float,
                        margin_m: float) -> bool:
        """Every oncoming road user on ``lane_index`` is further ahead than the pass needs:
        the pass, to ``PASS_BEYOND_M`` past the obstacle's front ``obstacle_end_m`` ahead,
        at ``PASS_ACC_MPS2`` from the current speed (at least the creep speed), plus what
        the oncoming user covers meanwhile, plus ``margin_m``; those beyond
        ``oncoming_sight_m`` are not seen."""
        pass_m = obstacle_end_m + self.PASS_BEYOND_M
        v0_mps = max(self.speed, self.CREEP_SPEED_MPS)
        a_mps2 = self.PASS_ACC_MPS2
        pass_s = (np.sqrt(v0_mps**2 + 2 * a_mps2 * pass_m) - v0_mps) / a_mps2
        lane = self.road.network.get_lane(lane_index)
        s_m = lane.local_coordinates(self.position)[0]
        for other in self.road.vehicles:
            if other is self or same_direction(self.heading, other.heading):
                continue
            s_other_m, lateral_m = lane.local_coordinates(other.position)
            if s_other_m < s_m - self.LENGTH or not lane.on_lane(
                    other.position, s_other_m, lateral_m, margin=1):
                continue
            if self.oncoming_sight_m is not None and s_other_m - s_m > self.oncoming_sight_m:
                continue
            if s_other_m - s_m < pass_m + max(other.speed, 0.0) * pass_s + margin_m:
                return False
        return True

    def _return_from_oncoming_lane(self) -> None:
        """Back to the neighbouring lane of our own direction once what we passed is
        ``RETURN_CLEARANCE_M`` behind our rear; or, before the obstacle there, abort the pass
        when an oncoming road user leaves no time for it and there is room behind it."""
        opposed = opposed_lanes(self.road.network)
        for lane_index in self.road.network.side_lanes(self.lane_index):
            if lane_index in opposed:
                continue
            front, front_gap_m, rear, rear_gap_m = neighbours_with_gaps(self.road, self,
                                                                        lane_index)
            if rear is not None and (self._bumper_gap_m(rear_gap_m, rear)
                                     < self.RETURN_CLEARANCE_M):
                continue
            if self._stationary(front) and front_gap_m < self.PASS_LOOKAHEAD_M:
                room_m = self._bumper_gap_m(front_gap_m, front)
                if room_m < self.ABORT_ROOM_M or self._oncoming_clear(
                        self.lane_index, front_gap_m + front.LENGTH / 2, margin_m=0.0):
                    continue  # still passing it
            self.target_lane_index = lane_index
            return

    def _stationary(self, other) -> bool:
        return other is not None and abs(other.speed) < self.STATIONARY_MPS

    def _bumper_gap_m(self, centres_m: float, other) -> float:
        """Bumper to bumper along the lane, from the centre-to-centre gap."""
        return centres_m - (self.LENGTH + other.LENGTH) / 2

    def _lane_change_due(self) -> bool:
        if self.timer < self.LANE_CHANGE_DELAY:
            return False
        self.timer = 0
        return True


def _min_radius_m(lane) -> float | None:
    """The tightest radius of a circular or sine lane [m]; None for a straight one."""
    if isinstance(lane, CircularLane):
        return float(lane.radius)
    if isinstance(lane, SineLane):
        curvature = abs(lane.amplitude) * lane.pulsation**2  # the most of A sin(w s)
        return float(1.0 / curvature) if curvature > 0 else None
    return None
