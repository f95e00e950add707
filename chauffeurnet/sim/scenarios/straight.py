"""Straight-road scenarios: a highway with speed-limit zones, nudging around a parked car on
an undivided street, and a slow leader that cannot be passed."""

from __future__ import annotations

from highway_env.road.lane import LineType, StraightLane

from chauffeurnet.sim.base_env import ChauffeurEnv
from chauffeurnet.sim.geometry import Segment, chained_road
from chauffeurnet.sim.road import SignalRoad
from chauffeurnet.sim.vehicles import ParkedVehicle

# Highway zone limits to draw from [m/s]: 80, 90, 100, 110 km/h.
HIGHWAY_LIMITS_MPS = (22.2, 25.0, 27.8, 30.6)


class HighwayEnv(ChauffeurEnv):
    """Multi-lane highway; every ``zone_length_m`` the limit changes, the right lane is slower
    in odd zones. Variation: zone limits, ego lane and traffic placement; seeds 0..19 also fix
    the ego's lane (seed % lanes) and the first zone's limit (seed // lanes % 4)."""

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"lanes": 3, "zones": 6, "zone_length_m": 250.0, "vehicles_count": 24,
                       "truck_fraction": 0.15, "destination_m": 700.0, "duration_s": 40.0,
                       "traffic_min_gap_m": 20.0})
        return config

    def _make_road(self) -> SignalRoad:
        lanes = self.config["lanes"]
        rng = self.np_random
        zone_limits = rng.choice(HIGHWAY_LIMITS_MPS, size=self.config["zones"])
        if self.is_standard_variation():
            zone_limits[0] = HIGHWAY_LIMITS_MPS[self.scenario_seed // lanes % 4]
        segments = []
        for k, limit in enumerate(zone_limits):
            per_lane = [limit] * lanes
            if k % 2 and lanes > 1:
                per_lane[-1] = limit - 2.8  # the slow (truck) lane: 10 km/h less
            segments.append(Segment(self.config["zone_length_m"], speed_limits_mps=tuple(per_lane)))
        return self._new_road(chained_road(segments, lanes, prefix="h"))

    def _make_vehicles(self) -> None:
        lanes = self.config["lanes"]
        zones = self.config["zones"]
        rng = self.np_random
        ego_lane = (self.scenario_seed % lanes if self.is_standard_variation()
                    else int(rng.integers(lanes)))
        first = ("h0", "h1", ego_lane)
        limit = self.road.network.get_lane(first).speed_limit
        start_m = 100.0
        self._add_ego(first, start_m, 0.9 * limit, f"h{zones}")
        total_m = zones * self.config["zone_length_m"]
        self.destination = self._destination_on_chain("h", start_m + self.config["destination_m"])
        for _ in range(self.config["vehicles_count"]):
            s_m = float(rng.uniform(0.0, min(total_m - 50.0, start_m + 500.0)))
            zone = int(s_m // self.config["zone_length_m"])
            lane = int(rng.integers(lanes))
            index = (f"h{zone}", f"h{zone + 1}", lane)
            local_m = s_m - zone * self.config["zone_length_m"]
            zone_limit = self.road.network.get_lane(index).speed_limit
            target = float(rng.uniform(0.8, 1.0)) * max(HIGHWAY_LIMITS_MPS)
            self._add_traffic(index, local_m, min(target, zone_limit) * 0.95, f"h{zones}",
                              target_speed_mps=target,
                              truck=bool(rng.uniform() < self.config["truck_fraction"]),
                              min_gap_m=self.config["traffic_min_gap_m"])

    def _destination_on_chain(self, prefix: str, s_m: float) -> tuple[str, str, float]:
        length_m = self.config["zone_length_m"]
        zone = int(s_m // length_m)
        return f"{prefix}{zone}", f"{prefix}{zone + 1}", s_m - zone * length_m


class NudgeEnv(ChauffeurEnv):
    """A car parked on the right, in the ego's lane. ``street="undivided"`` (the paper's
    scene, default): one lane each way, and the way around is through the oncoming lane,
    where oncoming cars may come; the expert waits until the pass is clear. ``"one_way"``:
    two lanes our way, the left one free or with one car.
    Standard variations: parked car ``PARKED_AHEAD_M[seed % 4]`` ahead of the ego, ego speed
    ``START_SPEEDS_MPS[seed // 4]`` (the paper's 4 positions x 5 speeds); the traffic is drawn
    from the seed."""

    PARKED_AHEAD_M = (30.0, 45.0, 60.0, 75.0)
    START_SPEEDS_MPS = (4.0, 6.0, 8.0, 10.0, 12.0)
    STREETS = ("undivided", "one_way")

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"speed_limit_mps": 13.9, "road_length_m": 500.0, "duration_s": 40.0,
                       "street": "undivided", "parked_lateral_m": 0.4,
                       # one_way: the chance of a car in the left lane
                       "left_lane_traffic_probability": 0.5,
                       # undivided: the chance of each oncoming car, and when the first one
                       # reaches the parked car (seconds after the event)
                       "oncoming_probabilities": [0.75, 0.5],
                       "oncoming_meet_s": [-2.0, 10.0],
                       "oncoming_speed_mps": [9.0, 13.0],
                       "oncoming_spacing_m": [30.0, 80.0],
                       # how far ahead the expert's pass decisions see oncoming cars [m]
                       # (EgoVehicle.oncoming_sight_m); None: the whole street
                       "expert_sight_m": None})
        return config

    def _street(self) -> str:
        street = self.config["street"]
        if street not in self.STREETS:
            raise ValueError(f"nudge: config 'street' must be one of {self.STREETS}, "
                             f"not {street!r}")
        return street

    def _make_road(self) -> SignalRoad:
        limit = self.config["speed_limit_mps"]
        length_m = self.config["road_length_m"]
        network = chained_road([Segment(length_m, speed_limits_mps=(limit,))], 2, prefix="u")
        if self._street() == "undivided":
            # The oncoming lane lies on our left lane (our way to overtake), on nodes of its
            # own so that no route turns back onto it.
            left = network.get_lane(("u0", "u1", 0))
            network.add_lane("o0", "o1", StraightLane(
                left.position(length_m, 0.0), left.position(0.0, 0.0), width=left.width,
                line_types=(LineType.NONE, LineType.NONE), speed_limit=limit))
        return self._new_road(network)

    def _make_vehicles(self) -> None:
        rng = self.np_random
        if self.is_standard_variation():
            ahead_m = self.PARKED_AHEAD_M[self.scenario_seed % 4]
            speed_mps = self.START_SPEEDS_MPS[self.scenario_seed // 4]
        else:
            ahead_m = float(rng.uniform(30.0, 75.0))
            speed_mps = float(rng.uniform(4.0, 12.0))
        start_m = 30.0
        ego_lane = ("u0", "u1", 1)
        self._add_ego(ego_lane, start_m, speed_mps, "u1")
        sight_m = self.config["expert_sight_m"]
        if sight_m is not None and not (isinstance(sight_m, int | float) and sight_m > 0):
            raise ValueError(f"nudge: config 'expert_sight_m' must be a positive number of "
                             f"metres or None, not {sight_m!r}")
        self.vehicle.oncoming_sight_m = sight_m
        lane = self.road.network.get_lane(ego_lane)
        # With an event delay the parked car is as far ahead as the ego gets by then.
        delay_s = self.config["event_delay_s"]
        parked_s_m = start_m + ahead_m + speed_mps * delay_s
        parked_xy = lane.position(parked_s_m, self.config["parked_lateral_m"])
        parked = ParkedVehicle(self.road, parked_xy, lane.heading_at(parked_s_m))
        self._register(parked)
        self.road.vehicles.append(parked)
        self.destination = ("u0", "u1", parked_s_m + 60.0)
        # Until the event the expert keeps its lane (it may slow down): the way around the
        # parked car is for whoever drives after the delay to find.
        self.vehicle.enable_lane_change = delay_s <= 0
        if self._street() == "one_way":
            if rng.uniform() < self.config["left_lane_traffic_probability"]:
                behind_m = float(rng.uniform(0.0, 40.0))
                self._add_traffic(("u0", "u1", 0), max(start_m - behind_m, 0.0),
                                  float(rng.uniform(9.0, 13.0)), "u1", lane_change=False)
            return
        self._add_oncoming(parked_s_m, delay_s)

    def _add_oncoming(self, parked_s_m: float, delay_s: float) -> None:
        """Oncoming cars; the first reaches the parked car ``oncoming_meet_s`` after the event."""
        rng = self.np_random
        oncoming = self.road.network.get_lane(("o0", "o1", 0))
        meet_s = delay_s + float(rng.uniform(*self.config["oncoming_meet_s"]))
        s_m = None
        for probability in self.config["oncoming_probabilities"]:
            speed_mps = float(rng.uniform(*self.config["oncoming_speed_mps"]))
            if s_m is None:  # the parked car's station on the oncoming lane, minus the way
                s_m = oncoming.length - parked_s_m - speed_mps * meet_s
            else:
                s_m -= float(rng.uniform(*self.config["oncoming_spacing_m"]))
            if rng.uniform() < probability and 0.0 <= s_m < oncoming.length - 20.0:
                self._add_traffic(("o0", "o1", 0), s_m, speed_mps, "o1", lane_change=False)

    def _after_tick(self) -> None:
        if self.road.time_s >= self.config["event_delay_s"] - 1e-9:
            self.vehicle.enable_lane_change = True


class SlowCarEnv(ChauffeurEnv):
    """A single-lane road (no passing) with a leader at constant speed. Standard variations:
    gap ``GAPS_M[seed % 4]``, leader speed ``LEADER_SPEEDS_MPS[seed // 4]``; the ego starts at
    the limit."""

    GAPS_M = (20.0, 35.0, 50.0, 65.0)
    LEADER_SPEEDS_MPS = (4.0, 6.0, 8.0, 10.0, 12.0)

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"speed_limit_mps": 16.7, "road_length_m": 600.0, "duration_s": 30.0,
                       "destination_ahead_m": 100.0})
        return config

    def _make_road(self) -> SignalRoad:
        limit = self.config["speed_limit_mps"]
        return self._new_road(chained_road(
            [Segment(self.config["road_length_m"], speed_limits_mps=(limit,))], 1, prefix="w"))

    def _make_vehicles(self) -> None:
        rng = self.np_random
        if self.is_standard_variation():
            gap_m = self.GAPS_M[self.scenario_seed % 4]
            leader_mps = self.LEADER_SPEEDS_MPS[self.scenario_seed // 4]
        else:
            gap_m = float(rng.uniform(20.0, 65.0))
            leader_mps = float(rng.uniform(4.0, 12.0))
        start_m = 20.0
        index = ("w0", "w1", 0)
        self._add_ego(index, start_m, self.config["speed_limit_mps"], "w1")
        # With an event delay the ego closes in on the leader meanwhile: start it further ahead.
        delay_s = self.config["event_delay_s"]
        leader_s_m = start_m + gap_m + 5.0 + (self.config["speed_limit_mps"] - leader_mps) * delay_s
        # at v == v0 with nobody ahead IDM's acceleration is 0: the leader keeps its speed
        self._add_traffic(index, leader_s_m, leader_mps, "w1",
                          target_speed_mps=leader_mps, lane_change=False, min_gap_m=0.0)
        self.destination = ("w0", "w1", start_m + self.config["destination_ahead_m"]
                            + self.config["speed_limit_mps"] * delay_s)

