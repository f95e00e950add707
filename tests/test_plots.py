"""Training curves of a model trained in stages (init_from): one continuous step axis."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from chauffeurnet.training.plots import join_stages, plot_training_curves, read_stages


def write_metrics(path: Path, steps: list[int]) -> Path:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, ["step", "train/waypoint", "val_clean/model_l2_m_mean"])
        writer.writeheader()
        for s in steps:
            writer.writerow({"step": s, "train/waypoint": 1.0 / s,
                             "val_clean/model_l2_m_mean": 2.0})
    return path


def test_later_stages_continue_the_step_count(tmp_path: Path) -> None:
    first = write_metrics(tmp_path / "a.csv", [20, 40, 100])
    second = write_metrics(tmp_path / "b.csv", [20, 60])
    rows, starts = read_stages([first, second])
    assert [int(r["step"]) for r in rows] == [20, 40, 100, 120, 160]
    assert starts == [100]
    png = plot_training_curves([first, second], tmp_path / "curves.png", "two stages")
    assert png.stat().st_size > 0
    assert not list(tmp_path.glob(".*tmp*"))


def test_joined_stages_read_as_the_stages_do(tmp_path: Path) -> None:
    stages = [write_metrics(tmp_path / "a.csv", [20, 40, 100]),
              write_metrics(tmp_path / "b.csv", [20, 60]), write_metrics(tmp_path / "c.csv", [20])]
    joined = join_stages(stages, tmp_path / "joined.csv")
    rows, starts = read_stages([joined])
    assert [int(r["step"]) for r in rows] == [20, 40, 100, 120, 160, 180]
    assert [r["stage"] for r in rows] == ["1", "1", "1", "2", "2", "3"]
    assert starts == read_stages(stages)[1] == [100, 160]
    # a model fine-tuned once more: its joined CSV and the new stage's keep all four stages
    more = join_stages([joined, write_metrics(tmp_path / "d.csv", [20])], tmp_path / "more.csv")
    rows, starts = read_stages([more])
    assert [r["stage"] for r in rows] == ["1", "1", "1", "2", "2", "3", "4"]
    assert starts == [100, 160, 180]


def test_an_empty_stage_is_named(tmp_path: Path) -> None:
    first = write_metrics(tmp_path / "a.csv", [20])
    empty = write_metrics(tmp_path / "empty.csv", [])
    with pytest.raises(ValueError, match=r"empty\.csv"):
        read_stages([first, empty])
