"""Planner specs as the evaluation CLI names them: ``expert``, ``constant-velocity`` or a path."""

from __future__ import annotations

from pathlib import Path

from chauffeurnet.planning.constant_velocity import ConstantVelocityPlanner
from chauffeurnet.planning.plan import Planner

EXPERT = "expert"


def make_planner(spec: str, device: str = "cpu") -> Planner | None:
    """The planner of ``spec``; None for the expert, which drives itself (no controller)."""
    if spec == EXPERT:
        return None
    if spec == "constant-velocity":
        return ConstantVelocityPlanner()
    path = Path(spec)
    if not path.exists():
        raise FileNotFoundError(
            f"planner={spec!r} is neither 'expert', 'constant-velocity' nor an existing "
            "checkpoint file")
    from chauffeurnet.planning.chauffeurnet_planner import ChauffeurNetPlanner

    return ChauffeurNetPlanner(path, device)
