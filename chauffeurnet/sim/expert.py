"""The ego vehicle: driven by the expert, or by external steering / acceleration commands.

The expert is our ``TrafficVehicle`` (IDM + MOBIL, lights, limits, yielding) tuned to be a
good teacher: gentler acceleration and braking, a longer time gap, softer lateral gains
(steering reacts over ~0.35 s and lane offsets decay over ~1 s, so 5 Hz logs show no chatter),
lane changes that consider the followers (politeness), a longer stand-off behind stationary
obstacles so that it can still steer around them, and lane changes from low speed when a
stationary obstacle blocks its lane.

External mode: ``set_controls(steering_rad, acceleration_mps2)`` holds a command until the
next one. Steering uses highway-env's sign: positive steering turns clockwise seen from above,
i.e. to the driver's RIGHT (world heading decreases); negative turns left.
"""

from __future__ import annotations

import numpy as np
from highway_env import utils
from highway_env.vehicle.kinematics import Vehicle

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
    MIN_STEER_SPEED_MPS = 2.0
    CREEP_SPEED_MPS = 3.0  # while pulling out around a stationary obstacle
    MAX_COMMAND_STEERING_RAD = np.pi / 3
    MAX_COMMAND_ACC_MPS2 = 6.0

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
        if (ego_vehicle is self and front_vehicle is not None and abs(front_vehicle.speed) < 0.5
                and self.lane_index != self.target_lane_index):
            v_mps = max(self.speed, 0.0)
            centres_m = self.lane_distance_to(front_vehicle) if gap_m is None else gap_m
            bumpers_m = centres_m - (self.LENGTH + front_vehicle.LENGTH) / 2
            return min(self._free_acceleration(v_mps, self.CREEP_SPEED_MPS),
                       self._stop_acceleration(bumpers_m, v_mps), self._rules_acc_mps2)
        return super().acceleration(ego_vehicle, front_vehicle, rear_vehicle, gap_m)

    def desired_gap(self, ego_vehicle, front_vehicle=None, projected: bool = True) -> float:
        gap_m = super().desired_gap(ego_vehicle, front_vehicle, projected)
        if ego_vehicle is self and front_vehicle is not None and abs(front_vehicle.speed) < 0.5:
            gap_m += self.STATIC_STANDOFF_M
        return gap_m

    def change_lane_policy(self) -> None:
        """Stock MOBIL, except that a stationary obstacle ahead allows changing at low speed."""
        if self.lane_index != self.target_lane_index:
            super().change_lane_policy()  # stock handling of an ongoing change
            return
        front, _ = self.road.neighbour_vehicles(self, self.lane_index)
        blocked = front is not None and abs(front.speed) < 0.5 and self.lane_distance_to(front) < 40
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

    def _lane_change_due(self) -> bool:
        if self.timer < self.LANE_CHANGE_DELAY:
            return False
        self.timer = 0
        return True
