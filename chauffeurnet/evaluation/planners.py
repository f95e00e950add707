"""Planner specs as the evaluation CLI names them: ``expert``, ``constant-velocity``, a
ChauffeurNet checkpoint path, or ``bc:PATH`` for the behavioural-cloning baseline's clone."""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import fields, replace
from pathlib import Path

from chauffeurnet.config_checks import ConfigError
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.planning.constant_velocity import ConstantVelocityPlanner
from chauffeurnet.planning.controller import ControllerConfig
from chauffeurnet.planning.driver import Driver, Expert

EXPERT = "expert"
BC_PREFIX = "bc:"


def bc_checkpoint(spec: str) -> Path | None:
    """The clone checkpoint of a ``bc:PATH`` spec, else None."""
    return Path(spec.removeprefix(BC_PREFIX)) if spec.startswith(BC_PREFIX) else None


def absolute_spec(spec: str, to_absolute) -> str:
    """The spec with its file path (if any) made absolute by ``to_absolute`` (Hydra's, in the
    CLI, since a run may change the working directory)."""
    if spec in (EXPERT, "constant-velocity"):
        return spec
    if spec.startswith(BC_PREFIX):
        return BC_PREFIX + str(to_absolute(spec.removeprefix(BC_PREFIX)))
    return str(to_absolute(spec))


def make_planner(spec: str, device: str = "cpu") -> Driver:
    """The Driver of ``spec`` (chauffeurnet.planning.driver): the Expert, a planner, or a clone
    (``bc:``), whose decisions are Commands: it commands the car directly.

    A missing file raises FileNotFoundError; a file that does not load as a checkpoint of the
    kind the spec names (a README, a clone's checkpoint given without ``bc:``) ConfigError, both
    naming ``planner=`` and the spec."""
    if spec == EXPERT:
        return Expert()
    if spec == "constant-velocity":
        return ConstantVelocityPlanner()
    bc_path = bc_checkpoint(spec)
    path = bc_path or Path(spec)
    if not path.exists():
        raise FileNotFoundError(
            f"planner={spec!r} is neither 'expert', 'constant-velocity', 'bc:PATH' nor an "
            "existing checkpoint file")
    kind = "behavioural-cloning" if bc_path is not None else "ChauffeurNet"
    try:
        if bc_path is not None:
            from chauffeurnet.baselines.highway_policy import BCPolicy

            return BCPolicy.from_checkpoint(bc_path)
        from chauffeurnet.planning.chauffeurnet_planner import ChauffeurNetPlanner

        return ChauffeurNetPlanner(path, device)
    except Exception as e:  # unreadable, other fields, other weights: not a planner of this kind
        raise ConfigError(f"planner={spec!r} does not load as a {kind} checkpoint "
                          f"({type(e).__name__}: {e})") from e


_PLANNERS: dict[tuple[str, str], Driver] = {}


def cached_planner(spec: str, device: str = "cpu", threads: int = 1) -> Driver:
    """``make_planner(spec, device)``, loaded once per process (a worker's many rollouts)."""
    key = (spec, device)
    if key not in _PLANNERS:
        # One thread by default: at batch 1 a second one only adds overhead (18 ms -> 40 ms a
        # planning step, experiments/benchmarks/planning_step.py), and beside other jobs
        # torch's default of one thread per core made planning 5-10 times slower.
        import torch

        torch.set_num_threads(threads)
        _PLANNERS[key] = make_planner(spec, device)
    return _PLANNERS[key]


def planner_rollout(spec: str, rollout: RolloutConfig | None = None,
                    given: Collection[str] = ()) -> RolloutConfig:
    """``rollout`` with the controller settings that the ChauffeurNet checkpoint of ``spec``
    carries (``chauffeurnet.training.checkpoint.evaluation_settings``), except the fields in
    ``given``: those the command line set, which win. Other planners keep ``rollout``."""
    rollout = rollout or RolloutConfig()
    if spec in (EXPERT, "constant-velocity") or spec.startswith(BC_PREFIX):
        return rollout
    from chauffeurnet.training.checkpoint import evaluation_settings, load_checkpoint

    carried = evaluation_settings(load_checkpoint(spec)).get("controller") or {}
    known = {f.name for f in fields(ControllerConfig)}
    unknown = sorted(set(carried) - known)
    if unknown:
        raise ConfigError(f"planner={spec!r} carries unknown controller setting(s) {unknown}; "
                          f"the fields are {', '.join(sorted(known))}")
    taken = {k: v for k, v in carried.items() if k not in given}
    return replace(rollout, controller=replace(rollout.controller, **taken)) if taken else rollout
