"""Judge a finished evaluation's episodes again under the outcome rules of this checkout.

The episodes are driven again with the planner and rollout settings their ``evaluation.json``
recorded; each one's trajectory must come out as recorded (its progress and closed-loop time),
so that only the rules' verdict can change. A record whose planner file or simulator no longer
gives the same drive is refused before anything is written.
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from chauffeurnet.atomic import file_sha256, write_json_atomic, write_text_atomic
from chauffeurnet.evaluation.merge import read_rows
from chauffeurnet.evaluation.parts import (
    PART_RECORD,
    RECORD_FIELDS,
    planner_file,
    record_keys,
    record_rollout,
)
from chauffeurnet.evaluation.planners import BC_PREFIX
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.evaluation.suite import (
    SuiteJob,
    run_job,
    summarise,
    summary_markdown,
    write_csv,
)
from chauffeurnet.parallel import map_unordered

REJUDGED = "rejudged.json"  # beside episodes.csv: which episodes were judged again, and how
# A drive is the recorded one when these agree: progress along the route to this many metres,
# the closed-loop time to this many seconds.
PROGRESS_TOLERANCE_M = 1e-6
TIME_TOLERANCE_S = 1e-6


class RejudgeError(ValueError):
    """A record that cannot be judged again as it is; the message names the file or episode."""


@dataclass
class Rejudged:
    rows: list[dict[str, Any]]
    summary: list[dict[str, Any]]
    changed: list[dict[str, Any]] = field(default_factory=list)  # scenario, seed, before, after
    rerun: int = 0  # episodes driven again


def _records(folder: Path) -> list[tuple[Path, dict[str, Any]]]:
    """The evaluation records of ``folder``: its own ``evaluation.json``, else those under
    ``parts/`` (a record folder's copies, any name), else every ``evaluation.json`` below it
    (a split run's root)."""
    own = folder / PART_RECORD
    paths = ([own] if own.exists() else sorted((folder / "parts").glob("*.json"))
             or sorted(folder.rglob(PART_RECORD)))
    if not paths:
        raise RejudgeError(f"{folder}: no {PART_RECORD} beside episodes.csv, in parts/ or "
                           "below it: nothing says how its episodes were driven")
    records = []
    for path in paths:
        try:
            record = json.loads(path.read_text())
        except json.JSONDecodeError as e:
            raise RejudgeError(f"{path}: not JSON ({e})") from e
        missing = ([k for k in RECORD_FIELDS if k not in record] if isinstance(record, dict)
                   else list(RECORD_FIELDS))
        if missing:
            raise RejudgeError(f"{path}: not an evaluation record (lacks {', '.join(missing)})")
        records.append((path, record))
    return records


def _planner_spec(record: dict[str, Any], record_path: Path, planner: str | None) -> str:
    """The planner spec to drive with: ``planner`` when given (a file, or ``bc:FILE`` for a
    clone), else the recorded one; its file's bytes must be those the record hashed."""
    chosen = planner or record["planner"]
    if planner_file(record["planner"]) is None:
        return record["planner"]
    if record["planner"].startswith(BC_PREFIX) and not chosen.startswith(BC_PREFIX):
        chosen = BC_PREFIX + chosen  # the clone's file, given bare
    path = planner_file(chosen)
    if not path.exists():
        raise RejudgeError(f"{record_path}: planner {str(path)!r} does not exist; pass the file "
                           "it names as planner (its bytes are checked)")
    if file_sha256(path) != record["planner_sha256"]:
        raise RejudgeError(f"{record_path}: planner {path} is not the file it evaluated "
                           f"(sha256 {record['planner_sha256']})")
    return chosen


def _expert_progress_m(row: dict[str, Any]) -> float | None:
    """The expert's progress on the row's seed, from the row's own ratio to it."""
    ratio, progress = row.get("progress_vs_expert"), row.get("progress_m")
    if isinstance(ratio, float) and math.isfinite(ratio) and ratio > 0:
        return float(progress) / ratio
    return None


def _same_drive(old: dict[str, Any], new: dict[str, Any]) -> bool:
    return (abs(float(new["progress_m"]) - float(old["progress_m"])) <= PROGRESS_TOLERANCE_M
            and abs(float(new["closed_loop_s"]) - float(old["closed_loop_s"]))
            <= TIME_TOLERANCE_S)


def rejudge(folder: str | os.PathLike, outcomes: list[str] | None = None,
            scenarios: list[str] | None = None, planner: str | None = None,
            workers: int = 1, out_dir: str | os.PathLike | None = None) -> Rejudged:
    """Drive again the episodes of the evaluation in ``folder`` whose outcome is one of
    ``outcomes`` (all when None), of ``scenarios`` (all when None), and write episodes.csv,
    summary.csv, summary.md and ``rejudged.json`` with their new verdicts into ``out_dir``
    (default ``folder``). Raises RejudgeError, writing nothing, when an episode's drive differs
    from the recorded one or ends in error."""
    folder = Path(folder)
    rows = read_rows(folder / "episodes.csv")
    settings: dict[tuple[str, int], tuple[Path, dict[str, Any]]] = {}
    for path, record in _records(folder):
        for key in record_keys(record):
            settings[key] = (path, record)
    # Per record that drives a picked episode: its planner (the file checked once) and rollout.
    driven: dict[Path, tuple[str, RolloutConfig]] = {}
    picked = [n for n, row in enumerate(rows)
              if (outcomes is None or row["outcome"] in outcomes)
              and (scenarios is None or row["scenario"] in scenarios)]
    jobs = []
    for n in picked:
        row = rows[n]
        key = (row["scenario"], row["seed"])
        if key not in settings:
            raise RejudgeError(f"{folder / 'episodes.csv'}: scenario {key[0]} seed {key[1]} is "
                               "in no evaluation record of the folder")
        if row["outcome"] == "error":
            raise RejudgeError(f"{folder / 'episodes.csv'}: scenario {key[0]} seed {key[1]} "
                               "ended in error: evaluate it again instead")
        path, record = settings[key]
        if path not in driven:
            driven[path] = (_planner_spec(record, path, planner), record_rollout(record))
        spec, rollout = driven[path]
        expert_m = _expert_progress_m(row)
        jobs.append(SuiteJob(key[0], key[1], spec, rollout, None,
                             compare_to_expert=bool(record["compare_to_expert"])
                             and expert_m is None, expert_progress_m=expert_m))
    index = {(rows[n]["scenario"], rows[n]["seed"]): n for n in picked}
    new_rows = list(rows)
    changed = []
    for new in map_unordered(run_job, jobs, workers):
        n = index[(new["scenario"], new["seed"])]
        old = rows[n]
        if new["outcome"] == "error" or not _same_drive(old, new):
            what = (new["error"] if new["outcome"] == "error" else
                    f"progress {old['progress_m']} -> {new['progress_m']} m, closed loop "
                    f"{old['closed_loop_s']} -> {new['closed_loop_s']} s")
            raise RejudgeError(f"scenario {new['scenario']} seed {new['seed']} of {folder}: "
                               f"not the recorded drive ({what}); nothing was written")
        new["planner"] = old["planner"]  # as recorded, whichever path drove it again
        new_rows[n] = new
        if new["outcome"] != old["outcome"]:
            changed.append({"scenario": new["scenario"], "seed": new["seed"],
                            "before": old["outcome"], "after": new["outcome"]})
    changed.sort(key=lambda c: index[(c["scenario"], c["seed"])])
    out = Path(out_dir) if out_dir is not None else folder
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "episodes.csv", new_rows)
    summary = summarise(new_rows)
    write_csv(out / "summary.csv", summary)
    write_text_atomic(out / "summary.md", summary_markdown(summary, str(rows[0]["planner"])))
    write_json_atomic(out / REJUDGED, {
        "outcomes": outcomes, "scenarios": scenarios, "rerun": len(jobs),
        "changed": changed,
        "counts": {f"{b} -> {a}": k for (b, a), k in
                   Counter((c["before"], c["after"]) for c in changed).items()}})
    return Rejudged(new_rows, summary, changed, len(jobs))
