"""Merge and roundabout on highway-env's own road geometry, with our traffic and limits.

Only the stock ``_make_road`` methods are reused (they build a RoadNetwork and touch no class
attributes); vehicles, limits, priorities and routes are ours.
"""

from __future__ import annotations

from highway_env.envs.merge_env import MergeEnv as StockMergeEnv
from highway_env.envs.roundabout_env import RoundaboutEnv as StockRoundaboutEnv

from chauffeurnet.sim.base_env import ChauffeurEnv
from chauffeurnet.sim.road import SignalRoad
from chauffeurnet.sim.wrecks import clear_wrecks


class MergeEnv(ChauffeurEnv):
    """A two-lane highway joined by an on-ramp whose cars merge in front of or behind the ego.
    Standard variations: ego lane seed % 2, ego start ``EGO_STARTS_M[seed // 2 % 5]`` metres
    along the road, with traffic positions and speeds from the seed."""

    EGO_STARTS_M = (10.0, 25.0, 40.0, 55.0, 70.0)

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"main_limit_mps": 25.0, "ramp_limit_mps": 20.0, "main_vehicles": 5,
                       "ramp_vehicles": 2, "duration_s": 30.0, "show_trajectories": False})
        return config

    def _make_road(self) -> SignalRoad:
        StockMergeEnv._make_road(self)  # sets self.road to a stock Road
        stock = self.road
        road = self._new_road(stock.network)
        for obstacle in stock.objects:
            obstacle.road = road
            road.objects.append(obstacle)
        for (_from, _to, _), lane in stock.network.lanes_dict().items():
            ramp = _from in ("j", "k") or lane.forbidden
            lane.speed_limit = self.config["ramp_limit_mps" if ramp else "main_limit_mps"]
        return road

    def _make_vehicles(self) -> None:
        rng = self.np_random
        if self.is_standard_variation():
            lane = self.scenario_seed % 2
            start_m = self.EGO_STARTS_M[self.scenario_seed // 2 % 5]
        else:
            lane = int(rng.integers(2))
            start_m = float(rng.uniform(10.0, 70.0))
        main = self.config["main_limit_mps"]
        self._add_ego(("a", "b", lane), start_m, 0.9 * main, "d")
        self.destination = ("c", "d", 100.0)
        for _ in range(self.config["main_vehicles"]):
            self._add_traffic(("a", "b", int(rng.integers(2))), float(rng.uniform(0.0, 200.0)),
                              float(rng.uniform(0.75, 0.9)) * main, "d",
                              target_speed_mps=float(rng.uniform(0.85, 1.0)) * main,
                              min_gap_m=20.0)
        ramp = self.config["ramp_limit_mps"]
        for _ in range(self.config["ramp_vehicles"]):
            self._add_traffic(("j", "k", 0), float(rng.uniform(20.0, 140.0)),
                              float(rng.uniform(0.8, 1.0)) * ramp, "d",
                              target_speed_mps=main, min_gap_m=20.0)


RING_ROADS = (("se", "ex"), ("ex", "ee"), ("ee", "nx"), ("nx", "ne"), ("ne", "wx"), ("wx", "we"),
              ("we", "sx"), ("sx", "se"))
EXITS = {"east": "exr", "north": "nxr", "west": "wxr", "south": "sxr"}


class RoundaboutEnv(ChauffeurEnv):
    """Highway-env's two-lane roundabout; the ring has priority, entering traffic yields.
    Standard variations: ego exit ``EGO_EXITS[seed % 3]``, entry distance seed // 3 (seven
    steps of 5 m), with other traffic from the seed."""

    EGO_EXITS = ("east", "north", "west")

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"ring_limit_mps": 8.0, "link_limit_mps": 10.0, "access_limit_mps": 12.0,
                       "vehicles_count": 8, "duration_s": 50.0, "show_trajectories": False})
        return config

    def _make_road(self) -> SignalRoad:
        StockRoundaboutEnv._make_road(self)
        network = self.road.network
        for (_from, _to, _), lane in network.lanes_dict().items():
            if (_from, _to) in RING_ROADS:
                lane.speed_limit, lane.priority = self.config["ring_limit_mps"], 1
            elif _to.endswith("r") or _from.endswith("r"):  # straight accesses
                lane.speed_limit, lane.priority = self.config["access_limit_mps"], 0
            else:  # the sine links between access and ring
                lane.speed_limit, lane.priority = self.config["link_limit_mps"], 0
        return self._new_road(network)

    def _after_policy_step(self) -> None:
        clear_wrecks(self.road, self.vehicle, self.time, self.__dict__.setdefault(
            "_wreck_since_s", {}))

    def _make_vehicles(self) -> None:
        self._wreck_since_s = {}
        rng = self.np_random
        if self.is_standard_variation():
            exit_name = self.EGO_EXITS[self.scenario_seed % 3]
            start_m = 60.0 + 5.0 * (self.scenario_seed // 3)
        else:
            exit_name = self.EGO_EXITS[int(rng.integers(3))]
            start_m = float(rng.uniform(60.0, 95.0))
        destination = EXITS[exit_name]
        ego = self._add_ego(("ser", "ses", 0), start_m, self.config["access_limit_mps"] * 0.8,
                            destination)
        # MOBIL would move the ego to the other ring lane, from which its exit cannot be taken
        # (the exits leave from one lane); a roundabout is driven in the lane one entered.
        ego.enable_lane_change = False
        self.destination = (destination.replace("r", "s"), destination, 15.0)
        destinations = list(EXITS.values())
        for _ in range(self.config["vehicles_count"]):
            where = rng.uniform()
            if where < 0.5:
                road = RING_ROADS[int(rng.integers(len(RING_ROADS)))]
                index = (*road, 1)  # the outer lane: see the lane-change note below
                speed = self.config["ring_limit_mps"]
            else:
                entry = ("eer", "ees") if where < 0.7 else ("ner", "nes")
                if where >= 0.85:
                    entry = ("wer", "wes")
                index = (*entry, 0)
                speed = self.config["access_limit_mps"] * 0.8
            length_m = self.road.network.get_lane(index).length
            # Everyone keeps the outer ring lane, from which the exits leave: a car on the
            # inner lane that heads for an exit cuts across the outer one and can deadlock
            # with the car beside it (seen in 36 % of the episodes before).
            self._add_traffic(index, float(rng.uniform(0.0, length_m)), speed,
                              destinations[int(rng.integers(len(destinations)))],
                              target_speed_mps=self.config["access_limit_mps"], min_gap_m=12.0,
                              lane_change=False)
