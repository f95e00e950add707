"""The common gym env of every chauffeurnet scenario: ego modes, clock, lights, info flags.

Interface (external checks rely on it):
- ``config["ego"] == "expert"``: ``env.step(None)`` advances one policy step, the expert drives;
- ``config["ego"] == "external"``: ``env.step({"steering": rad, "acceleration": mps2})`` holds
  that command on the ego's kinematic bicycle for one policy step. Steering follows
  highway-env's sign: positive turns to the driver's right (clockwise seen from above).
- ``info`` of reset and every step: ``crashed``, ``offroad``, ``red_light_violation`` (this
  step: the ego's front bumper crossed a stop line while its light was red), ``arrived``.
- Terminates on crash or arrival, truncates at ``duration_s + event_delay_s``.
- ``event_delay_s`` (default 0): seconds of ordinary driving before the scenario's event (the
  parked car, the slow leader, the perturbation, the light). The closed-loop evaluation sets it
  to its expert warm-up, so the event meets the planner, not the expert.
- ``simulation_frequency`` (Hz) must be a multiple of ``policy_frequency`` (Hz); defaults 10
  and 5 (0.2 s policy steps).

Variation: ``reset(seed=k)`` with k in 0..19 gives the scenario's 20 standard variations
(the grid each scenario documents); any other seed, or none, draws a new one. All randomness
comes from the env's ``np_random``, so the same seed gives the same episode.
"""

from __future__ import annotations

import cv2
import numpy as np
from gymnasium import spaces
from highway_env.envs.common.abstract import AbstractEnv

from chauffeurnet.sim.expert import EgoVehicle
from chauffeurnet.sim.lights import SignalController
from chauffeurnet.sim.road import LaneIndex, SignalRoad, is_offroad, reached
from chauffeurnet.sim.vehicles import TrafficTruck, TrafficVehicle
from rasterizer.scene import LightState

STANDARD_VARIATIONS = 20
LIGHT_COLOURS_RGB = {
    LightState.UNKNOWN: (128, 128, 128),
    LightState.GREEN: (0, 200, 0),
    LightState.YELLOW: (240, 200, 0),
    LightState.RED: (230, 0, 0),
}


class ChauffeurEnv(AbstractEnv):
    """Subclasses build ``self.road`` in ``_make_road`` and the vehicles in ``_make_vehicles``."""

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update(
            {
                "observation": {"type": "Kinematics", "vehicles_count": 5},
                "action": {"type": "ContinuousAction"},  # only for highway-env's plumbing
                "simulation_frequency": 10,  # [Hz]
                "policy_frequency": 5,  # [Hz]
                "duration_s": 40.0,
                "event_delay_s": 0.0,
                "ego": "expert",
                "screen_width": 600,
                "screen_height": 600,
                "scaling": 8.0,  # [px/m]: 75 m across, about the raster's 80 m
                "centering_position": [0.4, 0.5],
                "neighbour_vehicles_connected_lanes": True,
            }
        )
        return config

    # ---- spaces --------------------------------------------------------------------------
    def define_spaces(self) -> None:
        super().define_spaces()
        self.action_space = spaces.Dict(
            {
                "steering": spaces.Box(-np.pi / 3, np.pi / 3, shape=(), dtype=np.float64),
                "acceleration": spaces.Box(-6.0, 6.0, shape=(), dtype=np.float64),
            }
        )

    # ---- reset ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self._requested_seed = seed
        return super().reset(seed=seed, options=options)

    def _reset(self) -> None:
        if self.config["simulation_frequency"] % self.config["policy_frequency"]:
            raise ValueError("simulation_frequency must be a multiple of policy_frequency")
        seed = getattr(self, "_requested_seed", None)
        if seed is None:
            seed = int(self.np_random.integers(STANDARD_VARIATIONS, 2**31 - 1))
        self.scenario_seed = int(seed)
        self._next_vehicle_id = 1  # 0 is the ego
        self.red_light_violation = False
        self.destination: tuple[str, str, float] | None = None
        self.road = self._make_road()
        self.road.dt_s = 1.0 / self.config["simulation_frequency"]
        self._make_vehicles()

    def _make_road(self) -> SignalRoad:
        raise NotImplementedError

    def _make_vehicles(self) -> None:
        raise NotImplementedError

    def is_standard_variation(self) -> bool:
        return 0 <= self.scenario_seed < STANDARD_VARIATIONS

    # ---- building blocks for scenarios ---------------------------------------------------
    def _new_road(self, network, signals: SignalController | None = None) -> SignalRoad:
        return SignalRoad(network, self.np_random, signals,
                          record_history=self.config["show_trajectories"])

    def _add_ego(self, lane_index: LaneIndex, s_m: float, speed_mps: float,
                 destination_node: str, lateral_m: float = 0.0,
                 heading_error_rad: float = 0.0) -> EgoVehicle:
        lane = self.road.network.get_lane(lane_index)
        ego = EgoVehicle(self.road, lane.position(s_m, lateral_m),
                         lane.heading_at(s_m) + heading_error_rad, speed_mps,
                         mode=self.config["ego"])
        ego.plan_route_to(destination_node)
        self.road.vehicles.append(ego)
        self.vehicle = ego
        return ego

    def _add_traffic(self, lane_index: LaneIndex, s_m: float, speed_mps: float,
                     destination_node: str | None = None, target_speed_mps: float | None = None,
                     truck: bool = False, lane_change: bool = True,
                     min_gap_m: float = 12.0) -> TrafficVehicle | None:
        """A traffic vehicle, unless it would start within ``min_gap_m`` of someone."""
        cls = TrafficTruck if truck else TrafficVehicle
        lane = self.road.network.get_lane(lane_index)
        position = lane.position(s_m, 0.0)
        for other in self.road.vehicles + self.road.objects:
            if np.linalg.norm(other.position - position) < min_gap_m + (cls.LENGTH - 5.0):
                return None
        vehicle = cls(self.road, position, lane.heading_at(s_m), speed_mps,
                      target_lane_index=tuple(lane_index),
                      target_speed=target_speed_mps or speed_mps,
                      enable_lane_change=lane_change)
        if destination_node is not None:
            vehicle.plan_route_to(destination_node)
        vehicle.randomize_behavior()
        self._register(vehicle)
        self.road.vehicles.append(vehicle)
        return vehicle

    def _register(self, vehicle) -> None:
        vehicle.vehicle_id = self._next_vehicle_id
        self._next_vehicle_id += 1

    # ---- stepping ------------------------------------------------------------------------
    def step(self, action: dict | None):
        ego: EgoVehicle = self.vehicle
        if self.config["ego"] == "external":
            if not isinstance(action, dict) or not {"steering", "acceleration"} <= set(action):
                raise ValueError(
                    "external ego: action must be {'steering': rad, 'acceleration': mps2}")
            ego.set_controls(float(action["steering"]), float(action["acceleration"]))
        elif action is not None:
            raise ValueError("the expert drives: call env.step(None)")
        self.red_light_violation = False
        ticks = int(self.config["simulation_frequency"] // self.config["policy_frequency"])
        dt_s = 1.0 / self.config["simulation_frequency"]
        for _ in range(ticks):
            position_before = ego.position.copy()
            lane_before = ego.lane_index
            self.road.act()
            self.road.step(dt_s)
            self.steps += 1
            self.red_light_violation |= self._crossed_red(lane_before, position_before)
            self._after_tick()
        self.time = self.road.time_s
        self._after_policy_step()
        obs = self.observation_type.observe()
        terminated = bool(ego.crashed or self.has_arrived())
        truncated = self._is_truncated()
        info = self._info(obs, action)
        if self.render_mode == "human":
            self.render()
        return obs, 0.0, terminated, truncated, info

    def _after_tick(self) -> None:
        """Scenario hook run after every simulation tick."""

    def _after_policy_step(self) -> None:
        """Scenario hook run after every policy step (spawning, clearing)."""

    def _crossed_red(self, lane_before: LaneIndex, position_before: np.ndarray) -> bool:
        ego = self.vehicle
        signals = self.road.signals
        stop = signals.stop_on(lane_before) if lane_before is not None else None
        if stop is None:
            return False
        lane = self.road.network.get_lane(stop.lane_index)
        s0_m, lat_m = lane.local_coordinates(position_before)
        s1_m, _ = lane.local_coordinates(ego.position)
        half_length_m = ego.LENGTH / 2
        crossed = s0_m + half_length_m < stop.s_m <= s1_m + half_length_m
        on_lane = abs(lat_m) <= lane.width_at(s0_m) / 2 + 1.0
        state = signals.lane_state(stop.lane_index, self.road.time_s)
        return bool(crossed and on_lane and state == LightState.RED)

    def has_arrived(self) -> bool:
        return reached(self.vehicle, self.destination)

    def _info(self, obs, action=None) -> dict:
        ego = self.vehicle
        return {
            "speed": float(ego.speed),
            "crashed": bool(ego.crashed),
            "offroad": bool(is_offroad(self.road, ego)),
            "red_light_violation": bool(self.red_light_violation),
            "arrived": bool(self.has_arrived()),
            "scenario_seed": self.scenario_seed,
        }

    def render(self) -> np.ndarray | None:
        """highway-env's picture, with each stop line painted in its light's colour."""
        image = super().render()
        if image is None or self.viewer is None or not self.road.signals.heads:
            return image
        image = np.ascontiguousarray(image)
        surface = self.viewer.sim_surface
        for head, stop in self.road.signals.stop_points():
            state = self.road.signals.light_state(head, self.road.time_s)
            lane = self.road.network.get_lane(stop.lane_index)
            half_m = lane.width_at(stop.s_m) / 2
            ends = [surface.pos2pix(*lane.position(stop.s_m, side * half_m)) for side in (-1, 1)]
            cv2.line(image, ends[0], ends[1], LIGHT_COLOURS_RGB[state], max(2, surface.pix(0.6)))
        return image

    def _reward(self, action) -> float:
        return 0.0

    def _is_terminated(self) -> bool:
        return bool(self.vehicle.crashed or self.has_arrived())

    def _is_truncated(self) -> bool:
        limit_s = self.config["duration_s"] + self.config["event_delay_s"]
        return bool(self.time >= limit_s - 1e-9)
