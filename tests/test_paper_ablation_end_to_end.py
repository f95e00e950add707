"""The study command for real, at toy size: train with snapshots, pick in closed loop, open and
closed loop on the picked checkpoint, report; then a rerun that finds nothing left to do."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import driving_episode

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_a_toy_study_runs_every_stage_on_the_picked_checkpoint(tmp_path):
    data = tmp_path / "episodes"
    data.mkdir()
    for seed in range(4):
        driving_episode(frames=40, seed=seed).save(data / f"test_{seed:06d}.npz")
    (data / "manifest.json").write_text(json.dumps({"episodes_total": 4, "missing": []}))
    study = tmp_path / "study"
    command = [
        sys.executable, "-m", "experiments.paper_ablation.run", f"study_dir={study}",
        f"data_dir={data}", "models=[m4]", "study.episodes=4", "study.steps=4",
        "study.val_every=2", "study.snapshot_every=2", "study.val_batches=1",
        "study.batch_size=2", "study.train_jobs=1", "study.data_workers=0", "study.pick_last=2",
        "study.pick_episodes=1", "study.eval_episodes=1", "study.rest_episodes=0",
        "study.eval_workers=1", "study.videos=0",
        'study.train_overrides=["raster=tiny","model=tiny","data.val_fraction=0.25"]']
    subprocess.run(command, cwd=REPO, check=True, capture_output=True, text=True)

    with (study / "pick" / "m4" / "pick.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert sorted(Path(r["checkpoint"]).name for r in rows) == ["step_000002.pt",
                                                                 "step_000004.pt"]
    [picked] = [r["checkpoint"] for r in rows if r["picked"] == "True"]
    with (study / "closed_loop" / "m4" / "paper" / "episodes.csv").open() as f:
        episodes = list(csv.DictReader(f))
    assert {r["planner"] for r in episodes} == {picked}  # the pick, not best.pt, was evaluated
    assert sorted(r["scenario"] for r in episodes) == ["nudge", "recovery", "slow-car"]
    assert json.loads((study / "open_loop" / "m4.json").read_text())["checkpoint"] == picked
    report = (study / "report" / "report.md").read_text()
    assert "[picked](../pick/m4/pick.csv)" in report

    subprocess.run(command, cwd=REPO, check=True, capture_output=True, text=True)
    stages = json.loads((study / "study.json").read_text())["stages"]
    assert {name: [a["status"] for a in attempts] for name, attempts in stages.items()
            if name != "report"} == {name: ["ran", "skipped"] for name in
                                     ("train", "pick", "open_loop", "closed_loop")} | {
        "collect": ["skipped", "skipped"]}
