"""A checkpoint's own evaluation settings: recorded by training or export, applied by evaluate
without a flag, and overridden field by field by the command line."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from chauffeurnet.config_checks import ConfigError
from chauffeurnet.evaluate import rollout_config
from chauffeurnet.evaluation.planners import planner_rollout
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.planning.controller import ControllerConfig
from chauffeurnet.training.checkpoint import evaluation_settings, load_checkpoint, save_checkpoint
from chauffeurnet.training.export import evaluation_argument, export_for_planning

REPO = Path(__file__).resolve().parents[1]
TUNED = {"controller": {"lookahead_time_s": 0.6}}


def checkpoint(path: Path, evaluation: dict | None = None) -> Path:
    """A state with the fields load_checkpoint requires; planner_rollout builds no model."""
    config = {"steps": 1} if evaluation is None else {"steps": 1, "evaluation": evaluation}
    return save_checkpoint(path, {"model": {}, "config": config, "step": 1})


def test_a_checkpoint_carries_settings_that_the_command_line_overrides(tmp_path):
    tuned, plain = checkpoint(tmp_path / "tuned.pt", TUNED), checkpoint(tmp_path / "plain.pt")
    base = RolloutConfig(controller=ControllerConfig(min_lookahead_m=2.0))
    applied = planner_rollout(str(tuned), base).controller
    assert (applied.lookahead_time_s, applied.min_lookahead_m) == (0.6, 2.0)
    given = RolloutConfig(controller=ControllerConfig(lookahead_time_s=0.5))
    assert planner_rollout(str(tuned), given, given=["lookahead_time_s"]) == given
    assert planner_rollout(str(plain), base) == base
    for spec in ("expert", "constant-velocity", f"bc:{tuned}"):
        assert planner_rollout(spec, base) == base


def test_an_unknown_carried_setting_is_refused_naming_it(tmp_path):
    typo = checkpoint(tmp_path / "typo.pt", {"controller": {"lookahead_s": 0.6}})
    with pytest.raises(ConfigError, match=r"lookahead_s"):
        planner_rollout(str(typo))


def test_export_records_the_settings_or_keeps_the_runs(tmp_path):
    source = checkpoint(tmp_path / "best.pt", {"controller": {"min_lookahead_m": 2.0}})
    kept = export_for_planning(source, tmp_path / "kept.pt")
    assert evaluation_settings(load_checkpoint(kept)) == {"controller": {"min_lookahead_m": 2.0}}
    tuned = export_for_planning(source, tmp_path / "tuned.pt", TUNED)
    assert evaluation_settings(load_checkpoint(tuned)) == TUNED
    assert evaluation_settings(load_checkpoint(checkpoint(tmp_path / "old.pt"))) == {}


def evaluated_rollout(planner: Path, *overrides: str) -> RolloutConfig:
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base=None):
        cfg = compose("evaluate", overrides=[f"planner={planner}", *overrides])
    return rollout_config(cfg.rollout, cfg.planner)


def test_evaluate_runs_the_committed_models_under_their_own_settings():
    demo = REPO / "models/chauffeurnet.pt"
    assert evaluated_rollout(demo).controller.lookahead_time_s == 0.6
    assert evaluated_rollout(REPO / "models/paper_ablation/m4.pt").controller.lookahead_time_s \
        == 0.6
    assert evaluated_rollout(REPO / "models/paper_ablation/m0.pt").controller == ControllerConfig()
    flagged = evaluated_rollout(demo, "+rollout.controller.lookahead_time_s=0.5")
    assert flagged.controller.lookahead_time_s == 0.5
    assert evaluated_rollout(demo).controller.stand_hold_motion_m == 0.5  # its standstill hold
    assert evaluated_rollout(demo).controller.beyond_plan_end == "heading"
    unheld = evaluated_rollout(demo, "+rollout.controller.stand_hold_motion_m=0")
    assert unheld.controller.stand_hold_motion_m == 0 and unheld.controller.lookahead_time_s == 0.6


def test_the_headline_settings_file_is_what_the_committed_models_carry(tmp_path):
    settings = evaluation_argument(str(REPO / "conf/evaluation/headline.yaml"))
    for name in ("chauffeurnet", "chauffeurnet_m5_far6", "chauffeurnet_m5_far4",
                 "chauffeurnet_m5_lights"):
        assert evaluation_settings(load_checkpoint(REPO / f"models/{name}.pt")) == settings, name
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base=None):
        run = compose("train", overrides=["experiment=m5_far_ring", "+evaluation=headline"])
    assert OmegaConf.to_container(run.evaluation) == settings
    source = checkpoint(tmp_path / "best.pt")
    exported = export_for_planning(source, tmp_path / "planner.pt", settings)
    assert evaluation_settings(load_checkpoint(exported)) == settings


def test_export_refuses_settings_it_cannot_read_naming_them(tmp_path):
    assert evaluation_argument('{"controller": {"lookahead_time_s": 0.6}}') == TUNED
    for bad, words in ((str(tmp_path / "missing.yaml"), "no settings file"),
                       ("{lookahead: 0.6", "neither a .yaml file nor JSON"), ("[0.6]", "mapping")):
        with pytest.raises(argparse.ArgumentTypeError, match=words):
            evaluation_argument(bad)
