"""What drives in closed loop: one protocol for the learned planner, the baselines, the expert and
the end-to-end clone.

Every frame (0.2 s) from the take-over on, the rollout shows the Driver the Scene the Recorder
built and gets back its decision: a Plan, tracked by the controller at the simulation rate; a
Command, held for the frame's ticks; or None, which leaves the wheel to the simulator's expert.
A Planner (chauffeurnet.planning.plan) is a Driver whose decisions are all Plans.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from chauffeurnet.planning.plan import Plan
from rasterizer.scene import Scene


@dataclass(frozen=True)
class Command:
    """Controls held until the next frame, in the agent frame's sign (positive steers left)."""

    steering_left_rad: float
    acceleration_mps2: float


class Driver(Protocol):
    name: str

    def reset(self, scenario: str, seed: int) -> None:
        """Called once before each episode."""

    def plan(self, scene: Scene) -> Plan | Command | None:
        """The decision for the scene's present; None keeps the simulator's expert driving."""


class Expert:
    """highway-env's expert (chauffeurnet.sim.expert) drives the whole episode: the upper
    baseline, judged on the same window as the others, from the end of the warm-up on."""

    name = "expert"

    def reset(self, scenario: str, seed: int) -> None:
        pass

    def plan(self, scene: Scene) -> None:
        return None
