"""The lower baseline: keep the current speed and heading."""

from __future__ import annotations

import numpy as np

from chauffeurnet.planning.plan import Plan
from rasterizer.scene import Scene


class ConstantVelocityPlanner:
    name = "constant-velocity"

    def __init__(self, steps: int = 10, dt_s: float = 0.2) -> None:
        self.steps = steps
        self.dt_s = dt_s

    def reset(self, scenario: str, seed: int) -> None:
        pass

    def plan(self, scene: Scene) -> Plan:
        t_s = self.dt_s * np.arange(1, self.steps + 1)
        ahead_m = scene.ego_speed_mps * t_s
        return Plan(np.stack([ahead_m, np.zeros_like(ahead_m)], 1), np.zeros(self.steps),
                    np.full(self.steps, scene.ego_speed_mps), self.dt_s)
