"""Reading what the evaluation tools wrote: closed-loop episodes.csv rows and open-loop JSON."""

from __future__ import annotations

import csv
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from chauffeurnet.evaluation.suite import summarise

# Columns of episodes.csv that summarise() averages; csv hands them over as text.
_NUMERIC = ("score", "route_completion")


def read_episodes(dirs: Iterable[Path]) -> list[dict[str, Any]]:
    """The rows of every ``episodes.csv`` in ``dirs`` (folders without one are skipped); the
    same (scenario, seed) in two folders is an error, since it would count twice."""
    rows: list[dict[str, Any]] = []
    seen: dict[tuple[str, str], Path] = {}
    for folder in dirs:
        path = Path(folder) / "episodes.csv"
        if not path.exists():
            continue
        with path.open() as f:
            for row in csv.DictReader(f):
                key = (row["scenario"], row["seed"])
                if key in seen:
                    raise ValueError(f"{key[0]} seed {key[1]} is in both {seen[key]} and {path}")
                seen[key] = path
                for column in _NUMERIC:
                    row[column] = float(row.get(column) or "nan")
                rows.append(row)
    return rows


def summaries(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per scenario: episodes and percent of each outcome label (the suite's own summary)."""
    return {s["scenario"]: s for s in summarise(rows)}


def read_open_loop(path: Path) -> dict[str, dict[str, float]] | None:
    """open_loop_metrics' output ({clean, perturbed} -> metric -> value), None if absent."""
    return json.loads(path.read_text()) if path.exists() else None
