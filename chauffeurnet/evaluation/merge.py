"""Join the parts of one evaluation (the shards or hand-split jobs of a sweep, each in its own
folder with its ``evaluation.json``) into the episodes.csv, summary.csv, summary.md and videos
that one run of the whole suite writes."""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
from collections import defaultdict
from pathlib import Path
from typing import Any

from chauffeurnet.atomic import atomic_path, write_text_atomic
from chauffeurnet.evaluation.parts import PART_RECORD, SETTINGS, record_keys
from chauffeurnet.evaluation.suite import SuiteResult, summarise, summary_markdown, write_csv


class MergeError(ValueError):
    """Parts that do not form one evaluation; the message names the folder."""


def _natural(path: Path) -> list[Any]:
    """Sort key under which job folder 2 comes before 10."""
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.as_posix())]


def _cell(text: str) -> Any:
    """A CSV cell as the row held it: bool, int, float or text (str() of a float reads back to
    the same float, so rewritten rows are byte for byte the part's)."""
    if text in ("True", "False"):
        return text == "True"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def read_rows(path: Path) -> list[dict[str, Any]]:
    # An empty cell is a column the row did not have (an error row has no metrics); dropping it
    # gives the merged file the columns, in the order, of one run's.
    with path.open(newline="") as f:
        return [{k: _cell(v) for k, v in row.items() if v != "" or k == "error"}
                for row in csv.DictReader(f)]


def _parts(root: Path) -> list[tuple[Path, dict[str, Any]]]:
    """Every finished part under ``root``, in folder order; refuses a job folder without a
    record and a part that did not finish."""
    for hydra_dir in sorted(root.rglob(".hydra"), key=_natural):
        if not (hydra_dir.parent / PART_RECORD).exists():
            raise MergeError(f"{hydra_dir.parent}: a job without {PART_RECORD}: it stopped before "
                             "evaluating (its log is beside .hydra)")
    parts = []
    for record_path in sorted(root.rglob(PART_RECORD), key=_natural):
        folder = record_path.parent
        if not (folder / "summary.csv").exists():
            raise MergeError(f"{folder}: the part did not finish (no summary.csv); run it again")
        parts.append((folder, json.loads(record_path.read_text())))
    if not parts:
        raise MergeError(f"{root}: no evaluation parts ({PART_RECORD}) under it")
    return parts


def _check_settings(parts: list[tuple[Path, dict[str, Any]]]) -> None:
    first_folder, first = parts[0]
    for folder, record in parts[1:]:
        for key in SETTINGS:
            if record[key] != first[key]:
                raise MergeError(f"{folder}: evaluated with {key}={record[key]!r}, but "
                                 f"{first_folder} with {key}={first[key]!r}")


def _check_shards(parts: list[tuple[Path, dict[str, Any]]]) -> None:
    """Every shard of each sharded suite is there."""
    found: dict[tuple[Any, ...], set[int]] = defaultdict(set)
    for _, record in parts:
        if record["shards"] > 1:
            suite = (tuple(record["scenarios"]), record["episodes"], record["seed_offset"],
                     record["shards"])
            found[suite].add(record["shard"])
    for (scenarios, episodes, seed_offset, shards), present in found.items():
        missing = sorted(set(range(shards)) - present)
        if missing:
            raise MergeError(f"shard(s) {missing} of {shards} (scenarios={list(scenarios)} "
                             f"episodes={episodes} seed_offset={seed_offset}) have no finished "
                             "folder under the root")


def _check_coverage(rows: list[dict[str, Any]]) -> None:
    """The rows are those of one run: every scenario over the same unbroken range of seeds."""
    seeds: dict[str, set[int]] = defaultdict(set)
    for row in rows:
        seeds[row["scenario"]].add(row["seed"])
    every = set().union(*seeds.values())
    expected = set(range(min(every), max(every) + 1))
    for scenario, mine in seeds.items():
        missing = sorted(expected - mine)
        if missing:
            raise MergeError(f"scenario {scenario} lacks seed(s) {_ranges(missing)} of "
                             f"{min(every)}..{max(every)}: a part is missing")


def _ranges(seeds: list[int]) -> str:
    spans: list[list[int]] = []
    for seed in seeds:
        if spans and seed == spans[-1][1] + 1:
            spans[-1][1] = seed
        else:
            spans.append([seed, seed])
    return ", ".join(f"{a}..{b}" if a != b else f"{a}" for a, b in spans)


def merge(root: str | os.PathLike, out_dir: str | os.PathLike | None = None) -> SuiteResult:
    """Check the parts under ``root`` and write their rows, ordered as one run orders them, with
    the summary and videos into ``out_dir`` (default ``root``). Raises MergeError, naming the
    folder, for parts with other planners or rollout settings, a (scenario, seed) in two parts,
    a missing shard or seed range, and a part that did not finish."""
    root = Path(root)
    parts = _parts(root)
    _check_settings(parts)
    _check_shards(parts)
    owner: dict[tuple[str, int], Path] = {}
    rows: list[dict[str, Any]] = []
    for folder, record in parts:
        expected = record_keys(record)
        # A shard beyond the suite's job count ran nothing and wrote no episodes.csv.
        mine = read_rows(folder / "episodes.csv") if expected else []
        keys = [(r["scenario"], r["seed"]) for r in mine]
        if sorted(keys) != sorted(expected):
            raise MergeError(f"{folder}: episodes.csv holds {len(keys)} rows, not the "
                             f"{len(expected)} episodes its {PART_RECORD} lists")
        for key in keys:
            if key in owner:
                raise MergeError(f"{folder}: scenario {key[0]} seed {key[1]} is also in "
                                 f"{owner[key]}")
            owner[key] = folder
        rows.extend(mine)
    _check_coverage(rows)
    scenario_order = {name: n for n, name in enumerate(
        dict.fromkeys(name for _, record in parts for name in record["scenarios"]))}
    rows.sort(key=lambda r: (scenario_order[r["scenario"]], r["seed"]))
    out = Path(out_dir) if out_dir is not None else root
    out.mkdir(parents=True, exist_ok=True)
    for stale in ("summary.csv", "summary.md"):  # an interrupted merge must not look finished
        (out / stale).unlink(missing_ok=True)
    for folder, _ in parts:
        for gif in sorted((folder / "videos").glob("*.gif")):
            target = out / "videos" / gif.name
            if target.resolve() != gif.resolve():
                with atomic_path(target, suffix=".gif") as tmp:
                    shutil.copyfile(gif, tmp)
    write_csv(out / "episodes.csv", rows)
    summary = summarise(rows)
    write_csv(out / "summary.csv", summary)
    planner = parts[0][1]["planner"]
    write_text_atomic(out / "summary.md", summary_markdown(summary, planner))
    return SuiteResult(rows, summary, out)
