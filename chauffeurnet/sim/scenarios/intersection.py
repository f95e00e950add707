"""A signalised four-way intersection on highway-env's intersection geometry.

Each approach is one light group; the groups are served one after another (split phasing,
see ``lights.split_phase_timings``), so turning traffic never meets conflicting traffic.
Cross traffic keeps arriving on the other approaches. Node names are highway-env's:
``o{k}`` outer, ``ir{k}`` / ``il{k}`` inner in / out, k = 0 south, 1 west, 2 north, 3 east.
From the south (k = 0), right leads to o3, straight to o2, left to o1.
"""

from __future__ import annotations

from highway_env.envs.intersection_env import IntersectionEnv as StockIntersectionEnv

from chauffeurnet.sim.base_env import ChauffeurEnv
from chauffeurnet.sim.lights import (
    PhaseTiming,
    SignalController,
    SignalHead,
    StopPoint,
    split_phase_timings,
)
from chauffeurnet.sim.road import SignalRoad

MANEUVERS = {"right": "o3", "straight": "o2", "left": "o1"}


class SignalizedIntersectionEnv(ChauffeurEnv):
    """Config: ``lights`` {green_s, yellow_s, all_red_s} for the default split-phase plan, or
    ``light_groups`` {"approach0".."approach3": {green_s, yellow_s, red_s, offset_s}} to set each
    group's timing outright; ``maneuver`` None (from the seed) or right / straight / left.
    Standard variations: maneuver ``MANEUVER_ORDER[seed % 3]``, plan shifted by
    ``(seed // 3) / 7`` of a cycle (where the ego meets the cycle)."""

    MANEUVER_ORDER = ("right", "straight", "left")

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({
            "lights": {"green_s": 6.0, "yellow_s": 3.0, "all_red_s": 2.0},
            "light_groups": None,
            "maneuver": None,
            "approach_limit_mps": 12.0, "straight_limit_mps": 11.0,
            "right_turn_limit_mps": 5.0, "left_turn_limit_mps": 6.5,
            "initial_vehicles": 8, "spawn_probability": 0.03,
            # a 44 s signal cycle, and a queue can take two greens to clear: the expert needed
            # up to 86 s over seeds 0..59, with or without the closed-loop warm-up (which
            # starts it 40 m further back); 70 s cut the suite's seed 15 off at the stop line
            "duration_s": 90.0, "show_trajectories": False,
        })
        return config

    def _timings(self) -> dict[str, PhaseTiming]:
        names = [f"approach{k}" for k in range(4)]
        if self.config["light_groups"]:
            return {name: PhaseTiming(**self.config["light_groups"][name]) for name in names}
        lights = self.config["lights"]
        cycle_s = 4 * (lights["green_s"] + lights["yellow_s"] + lights["all_red_s"])
        if self.is_standard_variation():
            shift_s = cycle_s * (self.scenario_seed // 3) / 7
        else:
            shift_s = float(self.np_random.uniform(0.0, cycle_s))
        return split_phase_timings(names, lights["green_s"], lights["yellow_s"],
                                   lights["all_red_s"], shift_s=shift_s)

    def _make_road(self) -> SignalRoad:
        StockIntersectionEnv._make_road(self)
        network = self.road.network
        c = self.config
        for (_from, _to, _), lane in network.lanes_dict().items():
            lane.priority = 0  # the lights decide who goes, not highway-env's priorities
            if _from.startswith("o") or _to.startswith("o"):
                lane.speed_limit = c["approach_limit_mps"]
            else:
                k_in, k_out = int(_from[-1]), int(_to[-1])
                turn = (k_out - k_in) % 4
                lane.speed_limit = {3: c["right_turn_limit_mps"], 2: c["straight_limit_mps"],
                                    1: c["left_turn_limit_mps"]}[turn]
        heads = []
        for k in range(4):
            index = (f"o{k}", f"ir{k}", 0)
            lane = network.get_lane(index)
            heads.append(SignalHead(f"light{k}", f"approach{k}", (StopPoint(index, lane.length),)))
        return self._new_road(network, SignalController(self._timings(), heads))

    def _make_vehicles(self) -> None:
        rng = self.np_random
        maneuver = self.config["maneuver"]
        if maneuver is None:
            maneuver = (self.MANEUVER_ORDER[self.scenario_seed % 3] if self.is_standard_variation()
                        else self.MANEUVER_ORDER[int(rng.integers(3))])
        self.maneuver = maneuver
        destination = MANEUVERS[maneuver]
        start_m, speed_mps = float(rng.uniform(25.0, 40.0)), float(rng.uniform(7.0, 10.0))
        if self.config["event_delay_s"] > 0:  # reach the light after the delay, not before
            start_m, speed_mps = max(0.0, start_m - 40.0), min(speed_mps, 7.0)
        self._add_ego(("o0", "ir0", 0), start_m, speed_mps, destination)
        self.destination = (f"il{destination[-1]}", destination, 25.0)
        for _ in range(self.config["initial_vehicles"]):
            self._spawn(float(rng.uniform(0.0, 90.0)))

    def _spawn(self, s_m: float) -> None:
        rng = self.np_random
        k = int(rng.integers(4))
        out = (k + int(rng.integers(1, 4))) % 4
        self._add_traffic((f"o{k}", f"ir{k}", 0), s_m, float(rng.uniform(7.0, 10.0)), f"o{out}",
                          target_speed_mps=self.config["approach_limit_mps"], min_gap_m=15.0)

    def _after_policy_step(self) -> None:
        if self.np_random.uniform() < self.config["spawn_probability"] * 4:
            self._spawn(0.0)
        ego = self.vehicle
        kept = []
        for v in self.road.vehicles:
            leaving = (v is not ego and v.lane_index[0].startswith("il")
                       and v.lane.local_coordinates(v.position)[0] > v.lane.length - 10.0)
            if not leaving:
                kept.append(v)
        self.road.vehicles = kept
