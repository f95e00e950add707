"""A Plan: the future the planner wants, in the agent frame at the moment it was made."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from rasterizer.scene import Scene


@dataclass(frozen=True)
class Plan:
    """Waypoints k = 1..N, ``dt_s`` apart, in the agent frame (x forward, y left, metres)."""

    waypoints_m: np.ndarray  # [N, 2] agent frame
    headings_rad: np.ndarray  # [N] agent frame (relative to the heading at planning time)
    speeds_mps: np.ndarray  # [N]
    dt_s: float = 0.2

    def __post_init__(self) -> None:
        n = len(self.waypoints_m)
        if self.waypoints_m.shape != (n, 2) or self.headings_rad.shape != (n,) or \
                self.speeds_mps.shape != (n,):
            raise ValueError(
                f"plan arrays disagree: waypoints {self.waypoints_m.shape}, headings "
                f"{self.headings_rad.shape}, speeds {self.speeds_mps.shape}")
        if not (np.isfinite(self.waypoints_m).all() and np.isfinite(self.speeds_mps).all()):
            raise ValueError("plan holds NaN or infinite waypoints or speeds")


class Planner(Protocol):
    """What the closed loop drives with (nuPlan's initialise / compute-trajectory split)."""

    name: str

    def reset(self, scenario: str, seed: int) -> None:
        """Called once before each episode."""

    def plan(self, scene: Scene) -> Plan:
        """The plan for the scene's present (the Scene the Recorder built, as in training)."""
