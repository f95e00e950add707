"""The generalization table from evaluation folders."""

from __future__ import annotations

import csv

import pytest

from experiments.generalization.report import read_rows, soundness_table, table

FIELDS = ["scenario", "seed", "outcome", "ego_caused_collision", "progress_m",
          "route_completion"]


def _write(folder, rows):
    folder.mkdir()
    with (folder / "episodes.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, FIELDS)
        writer.writeheader()
        writer.writerows(dict(zip(FIELDS, row, strict=True)) for row in rows)
    return folder


def test_table_gives_rates_intervals_blame_and_progress(tmp_path) -> None:
    expert = _write(tmp_path / "expert", [("nudge", k, "pass", "False", "50.0", "1.0")
                                          for k in range(10)])
    planner = _write(tmp_path / "m4", [("nudge", k, "pass" if k < 5 else "collide",
                                        "True" if k == 9 else "False", "40.0", "0.5")
                                       for k in range(10)])
    text = table([("expert", expert), ("m4", planner)])
    row = next(line for line in text.splitlines() if line.startswith("| nudge"))
    assert "nudge (pass, 10)" in row
    assert "100 [72, 100] · 0 (0) · 1.00" in row  # Wilson 10/10: [0.722, 1]
    assert "50 [24, 76] · 50 (1) · 0.80" in row
    assert "| stock" not in text
    assert "1.00 / 1.00" in soundness_table(read_rows(expert))


def test_table_refuses_planners_on_other_seeds(tmp_path) -> None:
    expert = _write(tmp_path / "expert", [("nudge", k, "pass", "False", "9", "1")
                                          for k in range(3)])
    other = _write(tmp_path / "other", [("nudge", k + 1, "pass", "False", "9", "1")
                                        for k in range(3)])
    with pytest.raises(SystemExit, match="not the same episodes"):
        table([("expert", expert), ("other", other)])
    fewer = _write(tmp_path / "fewer", [("nudge", 0, "pass", "False", "9", "1")])
    assert "(n=1)" in table([("expert", expert), ("fewer", fewer)])
