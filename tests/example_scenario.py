"""The example of the README's "Add a scenario": one straight lane whose speed limit drops.

tests/test_add_scenario.py registers it the way the README says and runs it through collection,
rasterization and the closed loop.
"""

from __future__ import annotations

from chauffeurnet.sim.base_env import ChauffeurEnv
from chauffeurnet.sim.geometry import Segment, chained_road
from chauffeurnet.sim.road import SignalRoad


class SpeedDropEnv(ChauffeurEnv):
    """One lane at 20 m/s that drops to a lower limit, a leader far ahead. Standard variations
    (seeds 0..19): the drop ``DROP_AHEAD_M[seed % 4]`` past where the event starts, the new limit
    ``LOW_LIMITS_MPS[seed // 4]``; other seeds draw both."""

    DROP_AHEAD_M = (40.0, 60.0, 80.0, 100.0)
    LOW_LIMITS_MPS = (8.0, 10.0, 12.0, 14.0, 16.0)
    HIGH_LIMIT_MPS = 20.0
    START_M = 20.0

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"duration_s": 20.0, "after_drop_m": 120.0})
        return config

    def _variation(self) -> tuple[float, float]:
        """(drop ahead of the event start [m], limit after the drop [m/s])."""
        if self.is_standard_variation():
            return (self.DROP_AHEAD_M[self.scenario_seed % 4],
                    self.LOW_LIMITS_MPS[self.scenario_seed // 4])
        return float(self.np_random.uniform(40.0, 100.0)), float(self.np_random.uniform(8.0, 16.0))

    def _make_road(self) -> SignalRoad:
        drop_ahead_m, low_mps = self._variation()
        # The event (the drop) must meet whoever drives after event_delay_s: the closed loop
        # sets it to the expert's warm-up, so the planner, not the expert, meets the drop.
        self.drop_m = (self.START_M + self.HIGH_LIMIT_MPS * self.config["event_delay_s"]
                       + drop_ahead_m)
        segments = [Segment(self.drop_m, speed_limits_mps=(self.HIGH_LIMIT_MPS,)),
                    Segment(self.config["after_drop_m"] + 100.0, speed_limits_mps=(low_mps,))]
        return self._new_road(chained_road(segments, lanes=1, prefix="d"))

    def _make_vehicles(self) -> None:
        lane = ("d0", "d1", 0)
        self._add_ego(lane, self.START_M, 0.9 * self.HIGH_LIMIT_MPS, destination_node="d2")
        self._add_traffic(lane, self.START_M + 80.0, 0.8 * self.HIGH_LIMIT_MPS, "d2",
                          lane_change=False)
        # Arrived (the episode ends) this far past the drop, on the second segment.
        self.destination = ("d1", "d2", self.config["after_drop_m"])
