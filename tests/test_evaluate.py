from __future__ import annotations

import csv
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir

from chauffeurnet.evaluation import planners, suite
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.evaluation.suite import SuiteJob, evaluate, run_job
from chauffeurnet.planning.controller import ControllerConfig

CONF = Path(__file__).resolve().parents[1] / "conf"


def test_evaluate_writes_rows_summary_and_video(tmp_path):
    result = evaluate("constant-velocity", ["slow-car"], episodes=1, out_dir=tmp_path,
                      workers=1, videos=1, compare_to_expert=False, progress=False,
                      rollout=RolloutConfig(env_config={"duration_s": 12.0}))
    with (tmp_path / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [(r["scenario"], r["seed"]) for r in rows] == [("slow-car", "0")]
    assert rows[0]["outcome"] in ("slow", "collide", "stuck")
    for column in ("collided", "offroad_time_s", "red_light_violations", "route_completion",
                   "progress_vs_expert", "speed_limit_compliance", "max_abs_jerk_mps3", "score"):
        assert column in rows[0]
    assert (tmp_path / "summary.md").read_text().startswith("Closed-loop results")
    assert (tmp_path / "videos" / "slow-car_000000.gif").stat().st_size > 10_000
    assert result.summary[0]["episodes"] == 1


def test_a_killed_rerun_leaves_no_summary_of_the_earlier_run(tmp_path, monkeypatch):
    """The study counts an evaluation done by its summary.csv: a rerun stopped part way (a new
    pick) must not leave the old one beside its partial episodes.csv."""
    for name in ("summary.csv", "summary.md"):
        (tmp_path / name).write_text("of an earlier planner")

    def killed(*args):
        raise KeyboardInterrupt
        yield

    monkeypatch.setattr(suite, "map_unordered", killed)
    with pytest.raises(KeyboardInterrupt):
        evaluate("constant-velocity", ["slow-car"], 2, tmp_path, progress=False)
    assert not any((tmp_path / name).exists() for name in ("summary.csv", "summary.md"))


class BrokenPlanner:
    name = "broken"

    def reset(self, scenario, seed):
        pass

    def plan(self, scene):
        raise RuntimeError("planner exploded")


def test_a_raising_episode_becomes_an_error_row(monkeypatch):
    monkeypatch.setitem(planners._PLANNERS, ("broken", "cpu"), BrokenPlanner())
    row = run_job(SuiteJob("nudge", 0, "broken", RolloutConfig(), compare_to_expert=False))
    assert row["outcome"] == "error" and "planner exploded" in row["error"]


def test_unknown_planner_and_scenario_are_named(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"no-such\.pt"):
        evaluate("no-such.pt", ["nudge"], 1, tmp_path, progress=False)
    with pytest.raises(ValueError, match="nudgee"):
        evaluate("expert", ["nudgee"], 1, tmp_path, progress=False)


def test_evaluate_config_has_the_documented_options():
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        cfg = compose("evaluate", overrides=["planner=constant-velocity", "scenarios=[nudge]",
                                             "episodes=3", "seed_offset=100", "workers=1"])
    assert (cfg.planner, list(cfg.scenarios), cfg.episodes, cfg.seed_offset, cfg.workers) == (
        "constant-velocity", ["nudge"], 3, 100, 1)


@pytest.mark.parametrize("planner", ["expert", "constant-velocity"])
def test_stock_highway_env_runs_with_any_planner(planner):
    row = run_job(SuiteJob("stock/highway-v0", 0, planner,
                           RolloutConfig(env_config={"duration": 12}), compare_to_expert=False))
    assert row["error"] == "" and row["outcome"] in ("pass", "collide", "offroad", "stuck")
    assert row["closed_loop_s"] > 3.0


def test_the_planning_process_uses_the_configured_torch_threads(monkeypatch):
    before = torch.get_num_threads()
    monkeypatch.setattr(planners, "make_planner", lambda spec, device: BrokenPlanner())
    monkeypatch.setattr(planners, "_PLANNERS", {})  # empty: run_job loads the planner itself
    try:
        run_job(SuiteJob("nudge", 0, "threads-probe", RolloutConfig(), compare_to_expert=False,
                         threads=1))
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        assert compose("evaluate", overrides=["planner=expert"]).threads == 1


def test_controller_settings_come_from_the_command_line():
    from chauffeurnet.evaluate import rollout_config

    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        default = compose("evaluate", overrides=["planner=expert"])
        tuned = compose("evaluate", overrides=["+rollout.controller.lookahead_time_s=0.6",
                                               "+rollout.controller.rear_axle_path=false"])
        typo = compose("evaluate", overrides=["+rollout.controller.lookahead_s=0.6"])
    assert rollout_config(default.rollout).controller == ControllerConfig()
    controller = rollout_config(tuned.rollout).controller
    assert (controller.lookahead_time_s, controller.rear_axle_path) == (0.6, False)
    assert controller.min_lookahead_m == ControllerConfig().min_lookahead_m
    with pytest.raises(ValueError, match="lookahead_s"):
        rollout_config(typo.rollout)


def test_rollout_defaults_live_in_rollout_config_only():
    from dataclasses import fields

    from chauffeurnet.evaluate import rollout_config

    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        default = compose("evaluate", overrides=["planner=expert"])
        warm = compose("evaluate", overrides=["rollout.warmup_s=6.0"])
    # every field can be set without '+', and the block itself holds no value to disagree with
    assert list(default.rollout) == [f.name for f in fields(RolloutConfig)]
    assert all(value in (None, {}) for value in default.rollout.values())
    assert rollout_config(default.rollout) == RolloutConfig()
    assert rollout_config(warm.rollout) == RolloutConfig(warmup_s=6.0)
