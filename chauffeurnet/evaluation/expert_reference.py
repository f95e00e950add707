"""The expert's progress on each (scenario, seed), read from an earlier expert evaluation instead
of rolling the expert out again beside every planner (``expert_reference=DIR`` of
``python -m chauffeurnet.evaluate``): one expert run then serves every planner compared with it
on those seeds, and each of their evaluations takes about half the time."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import asdict
from pathlib import Path

from chauffeurnet.config_checks import ConfigError
from chauffeurnet.evaluation.parts import PART_RECORD
from chauffeurnet.evaluation.planners import EXPERT
from chauffeurnet.evaluation.rollout import RolloutConfig

# The rollout settings the expert's own episode depends on (it never uses the controller).
_EXPERT_SETTINGS = ("warmup_s", "simulation_hz", "plan_dt_s", "t_pose_s", "t_scene_s",
                    "env_config")


def load_expert_progress(folder: str | Path, rollout: RolloutConfig,
                         keys: list[tuple[str, int]]) -> dict[tuple[str, int], float]:
    """progress_m of the expert on each of ``keys`` from ``folder``'s episodes.csv. Refuses,
    naming the file, a folder that is not an expert evaluation, one run under other rollout
    settings, and one that lacks any of ``keys`` (or ended it in ``error``)."""
    folder = Path(folder)
    record_path, rows_path = folder / PART_RECORD, folder / "episodes.csv"
    for path in (record_path, rows_path):
        if not path.is_file():
            raise ConfigError(f"expert_reference={folder}: no {path.name} there (the folder of "
                              "an evaluation with planner=expert)")
    record = json.loads(record_path.read_text())
    if record.get("planner") != EXPERT:
        raise ConfigError(f"expert_reference={folder}: {record_path} is an evaluation of "
                          f"planner={record.get('planner')!r}, not of the expert")
    ours, theirs = asdict(rollout), record.get("rollout", {})
    differ = [k for k in _EXPERT_SETTINGS if ours[k] != theirs.get(k)]
    if differ:
        listed = ", ".join(f"{k}: {theirs.get(k)!r} there, {ours[k]!r} here" for k in differ)
        raise ConfigError(f"expert_reference={folder}: {record_path} ran with other rollout "
                          f"settings ({listed})")
    with rows_path.open(newline="") as f:
        progress = {(r["scenario"], int(r["seed"])): float(r["progress_m"])
                    for r in csv.DictReader(f) if r.get("outcome") != "error"}
    missing = [key for key in keys if key not in progress or math.isnan(progress[key])]
    if missing:
        shown = ", ".join(f"{name} {seed}" for name, seed in missing[:6])
        raise ConfigError(f"expert_reference={folder}: {rows_path} has no expert episode for "
                          f"{len(missing)} of the {len(keys)} (scenario, seed) jobs ({shown}"
                          f"{', ...' if len(missing) > 6 else ''})")
    return {key: progress[key] for key in keys}
