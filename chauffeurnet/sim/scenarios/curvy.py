"""Curved roads: lane following through curves of varying radius and limit, and recovery from
a perturbed start (lateral offset and heading error)."""

from __future__ import annotations

import numpy as np

from chauffeurnet.sim.base_env import ChauffeurEnv
from chauffeurnet.sim.geometry import Segment, chained_road
from chauffeurnet.sim.road import SignalRoad

LATERAL_ACC_MPS2 = 2.0  # our choice: curve limits keep lateral acceleration at about 2 m/s2
STRAIGHT_LIMIT_MPS = 16.7


def curve_limit_mps(radius_m: float) -> float:
    """Speed limit of a curve, rounded down to 0.5 m/s."""
    return float(np.floor(min(STRAIGHT_LIMIT_MPS, np.sqrt(LATERAL_ACC_MPS2 * radius_m)) * 2) / 2)


def curvy_segments(
    rng: np.random.Generator, curves: int, first_radius_m: float | None = None
) -> list[Segment]:
    """Straight, then ``curves`` arcs (radius 30-150 m, 30-90 deg, alternating sides), each
    followed by a short straight."""
    segments = [Segment(60.0, speed_limits_mps=(STRAIGHT_LIMIT_MPS,))]
    side = 1.0 if rng.uniform() < 0.5 else -1.0
    for k in range(curves):
        radius_m = float(rng.uniform(30.0, 150.0))
        if k == 0 and first_radius_m:
            radius_m = first_radius_m
        angle_rad = side * float(np.deg2rad(rng.uniform(30.0, 90.0)))
        segments.append(Segment(radius_m=radius_m, angle_rad=angle_rad,
                                speed_limits_mps=(curve_limit_mps(radius_m),)))
        segments.append(Segment(float(rng.uniform(30.0, 80.0)),
                                speed_limits_mps=(STRAIGHT_LIMIT_MPS,)))
        side = -side
    return segments


class CurvyRoadEnv(ChauffeurEnv):
    """Two lanes through alternating curves; light traffic. Standard variations: the first
    curve's radius is ``FIRST_RADII_M[seed % 5]``, the ego's lane seed // 5 % 2."""

    FIRST_RADII_M = (30.0, 50.0, 80.0, 110.0, 150.0)

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"curves": 6, "lanes": 2, "vehicles_count": 4, "duration_s": 40.0,
                       "destination_m": 400.0})
        return config

    def _first_radius_m(self) -> float | None:
        return self.FIRST_RADII_M[self.scenario_seed % 5] if self.is_standard_variation() else None

    def _make_road(self) -> SignalRoad:
        segments = curvy_segments(self.np_random, self.config["curves"], self._first_radius_m())
        return self._new_road(chained_road(segments, self.config["lanes"], prefix="c"))

    def _ego_lane(self) -> int:
        if self.is_standard_variation():
            return self.scenario_seed // 5 % self.config["lanes"]
        return int(self.np_random.integers(self.config["lanes"]))

    def _make_vehicles(self) -> None:
        last = 2 * self.config["curves"] + 1
        ego_lane = self._ego_lane()
        self._add_ego(("c0", "c1", ego_lane), 10.0, STRAIGHT_LIMIT_MPS * 0.8, f"c{last}")
        self.destination = self._point_along(ego_lane, self.config["destination_m"])
        rng = self.np_random
        for _ in range(self.config["vehicles_count"]):
            segment = int(rng.integers(0, 4))
            lane = int(rng.integers(self.config["lanes"]))
            index = (f"c{segment}", f"c{segment + 1}", lane)
            length_m = self.road.network.get_lane(index).length
            limit = self.road.network.get_lane(index).speed_limit
            self._add_traffic(index, float(rng.uniform(0.0, length_m)), 0.8 * limit, f"c{last}",
                              target_speed_mps=float(rng.uniform(0.8, 1.0)) * STRAIGHT_LIMIT_MPS,
                              min_gap_m=25.0)


    def _point_along(self, lane: int, distance_m: float) -> tuple[str, str, float]:
        """(from, to, s_m): ``distance_m`` along lane ``lane`` from the road's start."""
        network = self.road.network
        k = 0
        while f"c{k + 1}" in network.graph.get(f"c{k}", {}):
            length_m = network.get_lane((f"c{k}", f"c{k + 1}", lane)).length
            if distance_m <= length_m or f"c{k + 2}" not in network.graph.get(f"c{k + 1}", {}):
                return f"c{k}", f"c{k + 1}", min(distance_m, length_m - 1.0)
            distance_m -= length_m
            k += 1
        raise ValueError("empty road")


class RecoveryEnv(CurvyRoadEnv):
    """The ego on a curve, off its lane centre with a heading error.

    ``perturbation``: ``lateral_m`` (positive = to the driver's left), ``heading_rad``
    (positive = rotated to the left, counter-clockwise in the world frame) and ``speed_mps``;
    None entries come from the seed. ``perturbation_time_s``: when it is applied. At 0 the ego
    starts perturbed; later (the paper replays the log for 8 s before the model takes over),
    the expert drives until then and the ego is displaced at that instant, so whoever drives
    from there (expert or external planner) starts from the perturbed state.
    Standard variations: lateral ``LATERALS_M[seed % 4]``, heading ``HEADINGS_RAD[seed // 4]``.
    """

    LATERALS_M = (-0.8, -0.4, 0.4, 0.8)
    HEADINGS_RAD = (-0.15, -0.08, 0.0, 0.08, 0.15)

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"vehicles_count": 0, "duration_s": 30.0, "destination_m": 250.0,
                       "perturbation": {"lateral_m": None, "heading_rad": None, "speed_mps": None},
                       "perturbation_time_s": 0.0})
        return config

    def _first_radius_m(self) -> float | None:
        return 60.0 if self.is_standard_variation() else None

    def _ego_lane(self) -> int:
        # the offset points towards the other lane, which leaves room to recover on either side
        return 0 if self.config["lanes"] == 1 else int(self._perturbation()["lateral_m"] > 0)

    def _perturbation(self) -> dict:
        if not hasattr(self, "_drawn_perturbation"):
            if self.is_standard_variation():
                drawn = {"lateral_m": self.LATERALS_M[self.scenario_seed % 4],
                         "heading_rad": self.HEADINGS_RAD[self.scenario_seed // 4],
                         "speed_mps": 10.0}
            else:
                drawn = self._draw_perturbation()
            given = self.config["perturbation"] or {}
            self._drawn_perturbation = {k: given.get(k) if given.get(k) is not None else v
                                        for k, v in drawn.items()}
        return self._drawn_perturbation

    def _draw_perturbation(self) -> dict:
        """The perturbation of a seed outside the standard variations."""
        rng = self.np_random
        return {"lateral_m": float(rng.uniform(-0.8, 0.8)),
                "heading_rad": float(rng.uniform(-0.15, 0.15)),
                "speed_mps": float(rng.uniform(8.0, 13.0))}

    def _reset(self) -> None:
        self.__dict__.pop("_drawn_perturbation", None)
        self._perturbed = False
        super()._reset()

    def _make_vehicles(self) -> None:
        super()._make_vehicles()
        # start on the first curve rather than on the lead-in straight
        ego = self.vehicle
        index = ("c1", "c2", ego.lane_index[2])
        lane = self.road.network.get_lane(index)
        ego.position = lane.position(10.0, 0.0)
        ego.heading = lane.heading_at(10.0)
        ego.speed = self._perturbation()["speed_mps"]
        ego.on_state_update()
        ego.target_lane_index = index
        ego.plan_route_to(ego.route[-1][1])
        if self._perturbation_time_s() <= 0:
            self._apply_perturbation()

    def _perturbation_time_s(self) -> float:
        return self.config["perturbation_time_s"] + self.config["event_delay_s"]

    def _after_tick(self) -> None:
        if not self._perturbed and self.road.time_s >= self._perturbation_time_s() - 1e-9:
            self._apply_perturbation()

    def _apply_perturbation(self) -> None:
        ego = self.vehicle
        p = self._perturbation()
        lane = ego.lane
        s_m, _ = lane.local_coordinates(ego.position)
        # highway-env's lateral and heading grow to the driver's right; ours grow to the left
        ego.position = lane.position(s_m, -p["lateral_m"])
        ego.heading = float(lane.heading_at(s_m) - p["heading_rad"])
        ego.on_state_update()
        self._perturbed = True
