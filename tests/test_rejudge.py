"""Judging an evaluation again: the recorded drives come out the same, only verdicts change,
and a record that no longer drives the same is refused with nothing written."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from chauffeurnet.evaluation.rejudge import REJUDGED, RejudgeError, rejudge

REPO = Path(__file__).resolve().parents[1]
def rows_of(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:  # without the seconds spent, which differ run to run
        return [{k: v for k, v in r.items() if not k.startswith("wall_")}
                for r in csv.DictReader(f)]


def relabel(folder: Path, seed: int, **cells: str) -> None:
    """Rewrite one nudge row's cells, as an older rule or a changed drive would have left it."""
    path = folder / "episodes.csv"
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        if row["scenario"] == "nudge" and int(row["seed"]) == seed:
            row.update(cells)
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def test_an_old_verdict_is_judged_again_and_the_rest_is_kept(short_evaluation, tmp_path):
    folder = shutil.copytree(short_evaluation, tmp_path / "record")
    original = rows_of(short_evaluation / "episodes.csv")
    verdict = next(r["outcome"] for r in original if r["scenario"] == "nudge" and r["seed"] == "1")
    relabel(folder, 1, outcome="stuck")
    result = rejudge(folder, outcomes=["stuck"])
    assert result.rerun == 1
    assert result.changed == [{"scenario": "nudge", "seed": 1, "before": "stuck",
                               "after": verdict}]
    assert rows_of(folder / "episodes.csv") == original
    assert (folder / "summary.md").read_text() == (short_evaluation / "summary.md").read_text()
    written = json.loads((folder / REJUDGED).read_text())
    assert written["counts"] == {f"stuck -> {verdict}": 1} and written["rerun"] == 1


def test_a_drive_that_differs_from_the_record_is_refused_and_nothing_is_written(short_evaluation,
                                                                                tmp_path):
    folder = shutil.copytree(short_evaluation, tmp_path / "record")
    relabel(folder, 0, progress_m="123.0")
    before = (folder / "episodes.csv").read_bytes()
    with pytest.raises(RejudgeError, match=r"scenario nudge seed 0 .*not the recorded drive"):
        rejudge(folder, scenarios=["nudge"])
    assert (folder / "episodes.csv").read_bytes() == before
    assert not (folder / REJUDGED).exists()


def test_a_planner_file_other_than_the_evaluated_one_is_refused(short_evaluation, tmp_path):
    folder = shutil.copytree(short_evaluation, tmp_path / "record")
    record_path = folder / "evaluation.json"
    record = json.loads(record_path.read_text())
    other = tmp_path / "model.pt"
    other.write_bytes(b"other weights")
    record.update(planner=str(other), planner_sha256="0" * 64)
    record_path.write_text(json.dumps(record))
    with pytest.raises(RejudgeError, match=r"evaluation.json: planner .*model.pt is not the file"):
        rejudge(folder)
    with pytest.raises(RejudgeError, match=r"planner .*gone.pt' does not exist"):
        rejudge(folder, planner=str(tmp_path / "gone.pt"))
    record.update(planner=f"bc:{other}")  # a clone: its file is hashed, not the spec
    record_path.write_text(json.dumps(record))
    with pytest.raises(RejudgeError, match=r"evaluation.json: planner .*model.pt is not the file"):
        rejudge(folder)


def test_a_folder_without_a_record_is_refused_naming_it(short_evaluation, tmp_path):
    folder = tmp_path / "bare"
    folder.mkdir()
    shutil.copy(short_evaluation / "episodes.csv", folder / "episodes.csv")
    with pytest.raises(RejudgeError, match=r"bare: no evaluation.json"):
        rejudge(folder)
    result = subprocess.run([sys.executable, "-m", "chauffeurnet.rejudge", str(folder)],
                            capture_output=True, text=True, cwd=REPO, timeout=120)
    assert result.returncode != 0 and "rejudge: " in result.stderr and "bare" in result.stderr
