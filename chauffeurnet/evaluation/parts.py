"""An evaluation in parts: the (scenario, seed) jobs a shard runs, and the record each part
leaves in its folder so that ``chauffeurnet.evaluation.merge`` can check and join the parts."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

from chauffeurnet.atomic import file_sha256
from chauffeurnet.evaluation.planners import EXPERT, bc_checkpoint
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.parallel import shard_of
from chauffeurnet.planning.controller import ControllerConfig

PART_RECORD = "evaluation.json"  # beside episodes.csv: what the part ran and with which settings
# The record's fields that must agree between parts for their rows to form one evaluation.
SETTINGS = ("planner", "planner_sha256", "rollout", "compare_to_expert")
# Every field of a record (``part_record``).
RECORD_FIELDS = (*SETTINGS, "scenarios", "episodes", "seed_offset", "shard", "shards")


def suite_keys(scenarios: list[str], episodes: int, seed_offset: int) -> list[tuple[str, int]]:
    """Every (scenario, seed) of a suite in the order of its rows: scenario by scenario, each
    over seeds seed_offset .. seed_offset + episodes - 1."""
    return [(name, seed_offset + k) for name in scenarios for k in range(episodes)]


def planner_file(planner: str) -> Path | None:
    """The file whose bytes a planner spec drives with: a checkpoint, or a clone's (``bc:``);
    None for the expert and constant velocity."""
    if planner in (EXPERT, "constant-velocity"):
        return None
    return bc_checkpoint(planner) or Path(planner)


def part_record(planner: str, rollout: RolloutConfig, compare_to_expert: bool,
                scenarios: list[str], episodes: int, seed_offset: int, shard: int,
                shards: int) -> dict[str, Any]:
    """What a run evaluates (the suite and its shard) and the settings its rows depend on. A
    checkpoint's hash tells apart parts that read one path before and after it was rewritten."""
    checkpoint = planner_file(planner)
    return {"planner": planner,
            "planner_sha256": file_sha256(checkpoint) if checkpoint is not None else None,
            "rollout": asdict(rollout), "compare_to_expert": compare_to_expert,
            "scenarios": list(scenarios), "episodes": episodes, "seed_offset": seed_offset,
            "shard": shard, "shards": shards}


def record_keys(record: dict[str, Any]) -> list[tuple[str, int]]:
    """The (scenario, seed) jobs of the run that wrote ``record``, in its rows' order."""
    keys = suite_keys(record["scenarios"], record["episodes"], record["seed_offset"])
    return shard_of(keys, record["shard"], record["shards"])


def record_rollout(record: dict[str, Any]) -> RolloutConfig:
    """The rollout settings a record holds (``part_record``'s ``asdict``), as a RolloutConfig."""
    settings = dict(record["rollout"])
    controller = ControllerConfig(**settings.pop("controller"))
    return RolloutConfig(**settings, controller=controller)
