"""Planner specs as the evaluation CLI names them: ``expert``, ``constant-velocity``, a
ChauffeurNet checkpoint path, or ``bc:PATH`` for the behavioural-cloning baseline's clone."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from chauffeurnet.planning.constant_velocity import ConstantVelocityPlanner
from chauffeurnet.planning.plan import Planner

if TYPE_CHECKING:
    from chauffeurnet.baselines.highway_policy import BCPolicy

EXPERT = "expert"
BC_PREFIX = "bc:"


def bc_checkpoint(spec: str) -> Path | None:
    """The clone checkpoint of a ``bc:PATH`` spec, else None.

    The CLI makes every planner spec absolute, turning ``bc:x.pt`` into ``/cwd/bc:x.pt``, so
    the marker is looked for at the start of any path component; PATH is relative to what
    precedes it unless absolute.
    """
    head, marker, tail = spec.partition(BC_PREFIX)
    if not marker or not (head == "" or head.endswith("/")):
        return None
    return Path(tail) if Path(tail).is_absolute() or head == "" else Path(head) / tail


def make_planner(spec: str, device: str = "cpu") -> Planner | BCPolicy | None:
    """The planner of ``spec``; None for the expert, which drives itself (no controller). A
    clone (``bc:``) has ``act(scene)`` instead of ``plan``: it commands the car directly."""
    if spec == EXPERT:
        return None
    if spec == "constant-velocity":
        return ConstantVelocityPlanner()
    bc_path = bc_checkpoint(spec)
    if bc_path is not None:
        from chauffeurnet.baselines.highway_policy import BCPolicy

        return BCPolicy.from_checkpoint(bc_path)
    path = Path(spec)
    if not path.exists():
        raise FileNotFoundError(
            f"planner={spec!r} is neither 'expert', 'constant-velocity', 'bc:PATH' nor an "
            "existing checkpoint file")
    from chauffeurnet.planning.chauffeurnet_planner import ChauffeurNetPlanner

    return ChauffeurNetPlanner(path, device)
