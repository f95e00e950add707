"""Carrying a study to another machine (experiments/paper_ablation/handover.py): the data
fingerprint that guards a resumed run, and export / import of the study's small files."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from experiments.paper_ablation import handover
from experiments.paper_ablation.run import Given, Study
from experiments.paper_ablation.stages import StudyOptions


def episode(path, speed_mps: float = 10.0) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, ego=np.full((3, 6), speed_mps), flags=np.zeros((3, 3), bool))


def run(run_dir, step: int, snapshots: tuple[int, ...] = ()) -> None:
    (run_dir / "snapshots").mkdir(parents=True, exist_ok=True)
    for name in ("last.pt", "best.pt"):
        torch.save({"model": {}, "config": {}, "step": step}, run_dir / name)
    (run_dir / "metrics.csv").write_text("step,loss\n500,1.0\n")
    for k in snapshots:
        torch.save({"model": {}, "step": k}, run_dir / "snapshots" / f"step_{k:06d}.pt")


def test_an_episode_digest_follows_its_arrays_not_the_file(tmp_path):
    episode(tmp_path / "a.npz")
    episode(tmp_path / "b.npz")  # written again: other zip timestamps, same arrays
    episode(tmp_path / "c.npz", speed_mps=10.5)
    digest = {p: handover.episode_digest(tmp_path / p) for p in ("a.npz", "b.npz", "c.npz")}
    assert digest["a.npz"] == digest["b.npz"] != digest["c.npz"]


def test_training_records_the_data_then_refuses_other_data(tmp_path):
    opts = StudyOptions(tmp_path / "study", models=("m4",), steps=4)
    for seed in (1000, 1001):
        episode(opts.data / f"nudge_00{seed}.npz")
    trained = []

    def train(command, env):
        trained.append(command)
        run(opts.layout.run_dir("m4"), 2)  # interrupted halfway: resumed next time

    study = Study(opts, Given(), run_command=train)
    with pytest.raises(RuntimeError, match="did not reach"):
        study.run(("train",), ["test"])
    recorded = json.loads((opts.root / handover.FINGERPRINT_NAME).read_text())
    assert sorted(recorded) == ["nudge_001000.npz", "nudge_001001.npz"]

    episode(opts.data / "nudge_001001.npz")  # collected again alike: the run resumes
    with pytest.raises(RuntimeError, match="did not reach"):
        study.run(("train",), ["test"])
    assert len(trained) == 2

    episode(opts.data / "nudge_001001.npz", speed_mps=11.0)
    with pytest.raises(RuntimeError, match=r"1 episode\(s\) .*nudge_001001.npz"):
        study.run(("train",), ["test"])
    assert len(trained) == 2  # nothing trained on the other data


def test_export_carries_what_resumes_the_study_and_import_overwrites_nothing(tmp_path):
    opts = StudyOptions(tmp_path / "study", steps=4500, snapshot_every=1500, pick_last=2)
    layout = opts.layout
    layout.root.mkdir(parents=True)
    layout.record.write_text(json.dumps({"options": {"steps": 4500, "snapshot_every": 1500,
                                                     "pick_last": 2}}))
    episode(opts.data / "nudge_001000.npz")
    run(layout.run_dir("m4"), 3500, snapshots=(1500, 3000))
    gif = layout.closed_loop("m4", "paper") / "videos" / "nudge_000.gif"
    gif.parent.mkdir(parents=True)
    gif.write_bytes(b"GIF89a")
    (gif.parents[1] / "summary.csv").write_text("scenario,episodes\nnudge,20\n")

    carry = tmp_path / "carry"
    handover.export(layout.root, carry)
    carried = sorted(str(p.relative_to(carry)) for p in carry.rglob("*") if p.is_file())
    # the pick of a 4,500-step run compares steps 3,000 and 4,500: step 1,500 stays behind,
    # and so do the episodes and the GIF
    assert carried == ["closed_loop/m4/paper/summary.csv", "runs/m4/best.pt", "runs/m4/last.pt",
                       "runs/m4/metrics.csv", "runs/m4/snapshots/step_003000.pt", "study.json"]
    with pytest.raises(FileExistsError, match="new folder"):
        handover.export(layout.root, carry)

    new = tmp_path / "next_machine"
    handover.import_(carry, new)
    assert torch.load(new / "runs/m4/last.pt")["step"] == 3500
    (carry / "runs/m4/best.pt").write_bytes(b"other")
    (new / "runs/m4/best.pt").unlink()
    with pytest.raises(FileExistsError, match=r"study\.json"):
        handover.import_(carry, new)
    assert not (new / "runs/m4/best.pt").exists()  # refused before copying anything
