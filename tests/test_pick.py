"""chauffeurnet.pick: the ranking rule and a pick resumed from evaluations on disk."""

from __future__ import annotations

import csv
import json
import re
import sys

import pytest

from chauffeurnet import pick
from chauffeurnet.training.checkpoint import save_checkpoint

COLUMNS = ["scenario", "episodes", "pass_pct", "collide_pct", "stuck_pct", "recover_pct"]
DEFAULT_SETTINGS = {"scenarios": ["nudge", "recovery"], "episodes": 20, "seed_offset": 100,
                    "lookahead_time_s": 0.4}


def write_summary(folder, nudge_pass: float, recover: float, settings=DEFAULT_SETTINGS) -> None:
    folder.mkdir(parents=True)
    (folder / "pick_settings.json").write_text(json.dumps(settings))
    with (folder / "summary.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, COLUMNS)
        writer.writeheader()
        writer.writerow({"scenario": "nudge", "episodes": 20, "pass_pct": nudge_pass,
                         "collide_pct": 100 - nudge_pass, "stuck_pct": 0})
        writer.writerow({"scenario": "recovery", "episodes": 20, "recover_pct": recover,
                         "stuck_pct": 100 - recover})


def test_success_rates_read_each_scenarios_own_label(tmp_path):
    write_summary(tmp_path / "a", 85.0, 90.0)
    rates = pick.success_rates(tmp_path / "a" / "summary.csv", ["nudge", "recovery"])
    assert rates == {"nudge": 85.0, "recovery": 90.0}
    with pytest.raises(ValueError, match="slow-car"):
        pick.success_rates(tmp_path / "a" / "summary.csv", ["nudge", "slow-car"])


def test_pick_prefers_the_mean_then_the_weakest_scenario_then_the_later_step(
        tmp_path, monkeypatch, capsys):
    # (nudge, recovery) per step: 500 and 1000 tie on the mean, 1000 has the better minimum;
    # 1500 ties 1000 on both and is later, so it is the pick; 2000 has a lower mean.
    rates = {500: (100.0, 70.0), 1000: (90.0, 80.0), 1500: (80.0, 90.0), 2000: (95.0, 60.0)}
    checkpoints = []
    for step, (nudge, recover) in rates.items():
        path = tmp_path / "run" / "snapshots" / f"step_{step:06d}.pt"
        save_checkpoint(path, {"model": {}, "config": {}, "step": step})
        write_summary(tmp_path / "pick" / f"run_step_{step:06d}", nudge, recover)
        checkpoints.append(str(path))
    monkeypatch.setattr(pick, "evaluate", lambda *a, **k: pytest.fail("reran"))
    monkeypatch.setattr(sys, "argv", ["pick", *checkpoints, "--out", str(tmp_path / "pick")])
    pick.main()
    assert "picked " + checkpoints[2] in capsys.readouterr().out
    with (tmp_path / "pick" / "pick.csv").open() as f:
        picked = [row["step"] for row in csv.DictReader(f) if row["picked"] == "True"]
    assert picked == ["1500"]
    # the same folders under another look-ahead are not taken for this one's results
    monkeypatch.setattr(sys, "argv", ["pick", *checkpoints, "--out", str(tmp_path / "pick"),
                                      "--lookahead-s", "0.6"])
    with pytest.raises(ValueError, match="other settings"):
        pick.main()


def test_tuning_seeds_must_not_overlap_the_evaluation_seeds(tmp_path, monkeypatch):
    # seeds 20..39 are among the reported evaluation seeds 0..59
    monkeypatch.setattr(sys, "argv", ["pick", str(tmp_path / "x.pt"), "--seed-offset", "20"])
    with pytest.raises(SystemExit):
        pick.main()


def test_a_pick_runs_under_the_rollout_overrides_it_is_given(tmp_path, monkeypatch):
    checkpoint = tmp_path / "run" / "best.pt"
    save_checkpoint(checkpoint, {"model": {}, "config": {}, "step": 7})
    used = []

    def evaluate(planner, scenarios, episodes, out_dir, *args, rollout, **kwargs):
        used.append(rollout)
        write_summary(out_dir, 50.0, 50.0)  # as the suite writes it

    monkeypatch.setattr(pick, "evaluate", evaluate)
    monkeypatch.setattr(sys, "argv", [
        "pick", str(checkpoint), "--out", str(tmp_path / "pick"), "--lookahead-s", "0.6",
        "--rollout-override", "+rollout.controller.min_lookahead_m=2.0", "rollout.plan_dt_s=0.4"])
    pick.main()
    (rollout,) = used
    assert rollout.plan_dt_s == 0.4 and rollout.controller.min_lookahead_m == 2.0
    assert rollout.controller.lookahead_time_s == 0.6
    folder = tmp_path / "pick" / "run_best"
    settings = json.loads((folder / "pick_settings.json").read_text())
    assert settings["rollout_overrides"] == [
        "+rollout.controller.min_lookahead_m=2.0", "rollout.plan_dt_s=0.4"]
    inputs = json.loads((tmp_path / "pick" / pick.INPUTS_NAME).read_text())
    assert inputs["lookahead_s"] == 0.6 and inputs["checkpoints"] == [str(checkpoint)]
    # without --lookahead-s an override's look-ahead holds, as in the evaluation
    assert pick.rollout_settings(
        ["++rollout.controller.lookahead_time_s=0.5"]).controller.lookahead_time_s == 0.5
    with pytest.raises(ValueError, match="only rollout"):
        pick.rollout_settings(["episodes=3"], 0.4)

    # under other settings: stop, or with --redo-stale evaluate again and keep the old aside
    monkeypatch.setattr(sys, "argv", ["pick", str(checkpoint), "--out", str(tmp_path / "pick")])
    with pytest.raises(ValueError, match=r"other settings.*--redo-stale"):
        pick.main()
    assert len(used) == 1
    monkeypatch.setattr(sys, "argv", ["pick", str(checkpoint), "--out", str(tmp_path / "pick"),
                                      "--redo-stale"])
    pick.main()
    assert len(used) == 2 and used[1].controller.lookahead_time_s == 0.4
    assert json.loads((folder / "pick_settings.json").read_text())["lookahead_time_s"] == 0.4
    (aside,) = (tmp_path / "pick").glob("run_best.settings-*")
    assert json.loads((aside / "pick_settings.json").read_text()) == settings


@pytest.mark.parametrize("offset,episodes,named", [
    ("0", "20", "evaluation"), ("90", "20", "evaluation"), ("10000", "20", "held-out"),
    ("990", "20", "training")])
def test_a_pick_keeps_to_the_tuning_seeds(tmp_path, monkeypatch, capsys, offset, episodes, named):
    monkeypatch.setattr(pick, "evaluate", lambda *a, **k: pytest.fail("evaluated"))
    monkeypatch.setattr(sys, "argv", ["pick", str(tmp_path / "x.pt"), "--seed-offset", offset,
                                      "--episodes", episodes, "--evaluation-episodes", "20"])
    with pytest.raises(SystemExit):
        pick.main()
    assert re.search(rf"checkpoint pick: .*tuning seeds 100\.\.999 .*lies in the {named} range",
                     capsys.readouterr().err)
