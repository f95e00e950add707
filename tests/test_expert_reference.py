"""Progress against the expert from an earlier expert evaluation, instead of a second rollout."""

from __future__ import annotations

import csv

import pytest

from chauffeurnet.config_checks import ConfigError
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.evaluation.suite import evaluate

SCENARIOS = ["slow-car"]


def _rows(path):
    with (path / "episodes.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def test_expert_reference_gives_the_same_rows_as_rolling_the_expert_out(tmp_path) -> None:
    expert = tmp_path / "expert"
    evaluate("expert", SCENARIOS, 2, expert, videos=0, progress=False)
    again = evaluate("constant-velocity", SCENARIOS, 2, tmp_path / "again", videos=0,
                     progress=False)
    reused = evaluate("constant-velocity", SCENARIOS, 2, tmp_path / "reused", videos=0,
                      progress=False, expert_reference=expert)
    keys = ("outcome", "progress_vs_expert", "score")
    assert [[r[k] for k in keys] for r in again.rows] == [[r[k] for k in keys]
                                                         for r in reused.rows]


def test_expert_reference_refuses_missing_seeds_other_settings_and_other_planners(
        tmp_path) -> None:
    expert = tmp_path / "expert"
    evaluate("expert", SCENARIOS, 1, expert, videos=0, progress=False)
    with pytest.raises(ConfigError, match="slow-car 1"):
        evaluate("constant-velocity", SCENARIOS, 2, tmp_path / "a", videos=0, progress=False,
                 expert_reference=expert)
    with pytest.raises(ConfigError, match="warmup_s"):
        evaluate("constant-velocity", SCENARIOS, 1, tmp_path / "b", videos=0, progress=False,
                 rollout=RolloutConfig(warmup_s=6.0), expert_reference=expert)
    cv = tmp_path / "cv"
    evaluate("constant-velocity", SCENARIOS, 1, cv, videos=0, progress=False,
             compare_to_expert=False)
    with pytest.raises(ConfigError, match="not of the expert"):
        evaluate("constant-velocity", SCENARIOS, 1, tmp_path / "c", videos=0, progress=False,
                 expert_reference=cv)
    assert _rows(expert)[0]["planner"] == "expert"
