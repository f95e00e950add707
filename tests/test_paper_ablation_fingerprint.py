"""The data fingerprint that guards a resumed study (experiments/paper_ablation/fingerprint.py):
a run is never resumed on episodes other than those it started on."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from experiments.paper_ablation import fingerprint
from experiments.paper_ablation.run import Study
from experiments.paper_ablation.stages import data_dir, study_layout
from tests.test_paper_ablation_study import study_config


def episode(path: Path, speed_mps: float = 10.0, compressed: bool = True) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    save = np.savez_compressed if compressed else np.savez
    save(path, ego=np.full((3, 6), speed_mps), flags=np.zeros((3, 3), bool))


def fake_run(run_dir: Path, step: int) -> None:
    run_dir.mkdir(parents=True, exist_ok=True)
    for name in ("last.pt", "best.pt"):
        torch.save({"model": {}, "optimizer": {}, "config": {}, "step": step}, run_dir / name)


def test_an_episode_digest_follows_its_arrays_not_the_file(tmp_path):
    episode(tmp_path / "a.npz")
    episode(tmp_path / "b.npz", compressed=False)  # other bytes, the same arrays
    episode(tmp_path / "c.npz", speed_mps=10.5)
    assert (tmp_path / "a.npz").read_bytes() != (tmp_path / "b.npz").read_bytes()
    digest = {p: fingerprint.episode_digest(tmp_path / p) for p in ("a.npz", "b.npz", "c.npz")}
    assert digest["a.npz"] == digest["b.npz"] != digest["c.npz"]


def test_training_records_the_data_then_refuses_other_data(tmp_path):
    cfg = study_config(f"study_dir={tmp_path / 'study'}", "models=[m4]", "study.steps=4")
    layout, data = study_layout(cfg), data_dir(cfg)
    with pytest.raises(FileNotFoundError, match=r"no episodes in .*collect stage"):
        fingerprint.check_data(layout, data, record=True)
    for seed in (1000, 1001):
        episode(data / f"nudge_00{seed}.npz")
    trained = []

    def train(command, env):
        trained.append(command)
        fake_run(layout.run_dir("m4"), 2)  # interrupted halfway: resumed next time

    study = Study(cfg, run_command=train)
    with pytest.raises(RuntimeError, match="did not reach"):
        study.run(("train",), ["test"])
    recorded = json.loads((layout.root / fingerprint.FINGERPRINT_NAME).read_text())
    assert sorted(recorded) == ["nudge_001000.npz", "nudge_001001.npz"]

    episode(data / "nudge_001001.npz", compressed=False)  # collected again alike
    with pytest.raises(RuntimeError, match="did not reach"):
        study.run(("train",), ["test"])
    assert len(trained) == 2

    episode(data / "nudge_001001.npz", speed_mps=11.0)
    episode(data / "nudge_001002.npz")
    with pytest.raises(RuntimeError, match=r"1 extra \(nudge_001002.npz\); "
                                           r"1 different \(nudge_001001.npz\)"):
        study.run(("train",), ["test"])
    assert len(trained) == 2  # nothing trained on the other data
