"""Harder variants of our scenarios, for the generalization suite: the same roads and rules with
denser or more demanding traffic, or larger perturbations. Each keeps its parent's 20 standard
variations (the same grid) and differs only in its config or in the drawn values."""

from __future__ import annotations

from chauffeurnet.sim.scenarios.curvy import RecoveryEnv
from chauffeurnet.sim.scenarios.intersection import SignalizedIntersectionEnv
from chauffeurnet.sim.scenarios.straight import HighwayEnv, NudgeEnv


class DenseHighwayEnv(HighwayEnv):
    """The highway at more than highway-v0's density around the ego: 15-18 vehicles per km and
    lane over the first 600 m (highway-v0: 12 over its first km, ``highway``: 7), with
    traffic changing lanes around it."""

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"vehicles_count": 60, "traffic_min_gap_m": 12.0})
        return config


class NudgeTwoOncomingEnv(NudgeEnv):
    """Nudge on the undivided street with two oncoming cars, always: the pass around the parked
    car has to fit between them or wait for both."""

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"oncoming_probabilities": [1.0, 1.0]})
        return config


class BusyIntersectionEnv(SignalizedIntersectionEnv):
    """The signalized intersection with twice the traffic at the start and about three times
    the arrivals, each car turning right or left or going straight at random."""

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"initial_vehicles": 16, "spawn_probability": 0.09})
        return config


class HardRecoveryEnv(RecoveryEnv):
    """Recovery from 1.5-2.5 m off the lane centre (into the other lane) with heading errors up
    to 0.35 rad. Standard variations: lateral ``LATERALS_M[seed % 4]``, heading
    ``HEADINGS_RAD[seed // 4]``; other seeds draw the offset's size in 1.5..2.5 m, its side,
    and the heading in -0.35..0.35 rad."""

    LATERALS_M = (-2.5, -1.5, 1.5, 2.5)
    HEADINGS_RAD = (-0.35, -0.17, 0.0, 0.17, 0.35)
    LATERAL_RANGE_M = (1.5, 2.5)
    HEADING_LIMIT_RAD = 0.35

    def _draw_perturbation(self) -> dict:
        rng = self.np_random
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        return {"lateral_m": side * float(rng.uniform(*self.LATERAL_RANGE_M)),
                "heading_rad": float(rng.uniform(-self.HEADING_LIMIT_RAD,
                                                 self.HEADING_LIMIT_RAD)),
                "speed_mps": float(rng.uniform(8.0, 13.0))}
