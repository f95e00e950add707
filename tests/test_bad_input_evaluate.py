"""``python -m chauffeurnet.evaluate`` with bad configuration: refused before any work, and a run
whose episodes fail exits non-zero with the errors printed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

import chauffeurnet.evaluate as evaluate_cli
from chauffeurnet.config_checks import ConfigError
from chauffeurnet.training.checkpoint import save_checkpoint

REPO = Path(__file__).resolve().parents[1]


def run_cli(tmp_path, *overrides: str) -> subprocess.CompletedProcess:
    return subprocess.run([
        sys.executable, "-m", "chauffeurnet.evaluate", "scenarios=[slow-car]", "episodes=1",
        "workers=1", "videos=0", "compare_to_expert=false", "progress=false",
        f"out_dir={tmp_path / 'out'}", *overrides],
        capture_output=True, text=True, cwd=REPO, timeout=120)


def test_a_file_that_is_not_a_checkpoint_stops_evaluate_before_any_episode(tmp_path):
    done = run_cli(tmp_path, f"planner={REPO / 'README.md'}")
    assert done.returncode != 0
    assert f"planner='{REPO / 'README.md'}' does not load as a ChauffeurNet checkpoint" in \
        done.stderr
    assert not (tmp_path / "out" / "episodes.csv").exists()


def compose_evaluate(*overrides: str):
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base=None):
        return compose("evaluate", overrides=["planner=expert", *overrides])


@pytest.mark.parametrize("override,named", [
    ("rollout.plan_dt_s=0", r"rollout\.plan_dt_s=0: expected a number above 0"),
    ("rollout.plan_dt_s=0.25", r"rollout\.plan_dt_s=0\.25: expected a whole number of "
                               r"simulation steps at rollout\.simulation_hz=10"),
    ("rollout.simulation_hz=0", r"rollout\.simulation_hz=0: expected an integer >= 1"),
    ("rollout.t_scene_s=-1.0", r"rollout\.t_scene_s=-1\.0: expected a number above 0"),
    ("episodes=2.5", r"episodes=2\.5: expected an integer >= 1"),
    ("seed_offset=-3", r"seed_offset=-3: expected an integer >= 0"),
    ("scenarios=[nudgee]", r"scenarios: unknown scenario 'nudgee'"),
    ("scenarios=[stock/parking-v0]", r"scenarios: stock/parking-v0: a goal-conditioned task"),
])
def test_bad_options_are_named_before_any_work(override, named):
    cfg = compose_evaluate(override)
    with pytest.raises(ConfigError, match=named):
        evaluate_cli.check_config(cfg, cfg.planner, evaluate_cli.rollout_config(cfg.rollout))


def test_a_checkpoint_without_a_chauffeurnet_model_is_refused(tmp_path):
    path = tmp_path / "weights.pt"  # a checkpoint's fields, but no model config in them
    save_checkpoint(path, {"model": {}, "config": {}, "step": 0})
    cfg = compose_evaluate()
    with pytest.raises(ConfigError, match=rf"planner='{path}' does not load as a ChauffeurNet "
                                          r"checkpoint \(KeyError"):
        evaluate_cli.check_config(cfg, str(path), evaluate_cli.rollout_config(cfg.rollout))


def error_row(scenario: str, seed: int, error: str) -> dict:
    return {"scenario": scenario, "seed": seed, "outcome": "error",
            "error": f"{error} | Traceback (most recent call last): ..."}


def test_every_episode_in_error_is_a_failed_run_and_its_errors_are_printed(capsys):
    rows = [error_row("slow-car", 0, "RuntimeError: simulator exploded"),
            error_row("slow-car", 1, "RuntimeError: simulator exploded")]
    assert evaluate_cli.report_errors(rows) == 1
    err = capsys.readouterr().err
    assert "2 of 2 episodes ended in error" in err
    assert "slow-car seed(s) 0, 1: RuntimeError: simulator exploded" in err


def test_an_episode_failed_on_its_configuration_is_a_failed_run(capsys):
    fine = {"scenario": "slow-car", "seed": 0, "outcome": "slow", "error": ""}
    assert evaluate_cli.report_errors(
        [fine, error_row("slow-car", 1, "ConfigError: planner='x.pt' ...")]) == 1
    assert "slow-car seed(s) 1: ConfigError: planner='x.pt'" in capsys.readouterr().err
    # a rare failure among good episodes is printed, and the run still counts
    assert evaluate_cli.report_errors([fine, error_row("slow-car", 1, "RuntimeError: x")]) == 0
    assert "1 of 2 episodes ended in error" in capsys.readouterr().err
    # a scenario whose every episode fails beside one that ran
    other = error_row("nudge", 0, "KeyError: 'lane'")
    assert evaluate_cli.report_errors([fine, other]) == 1
