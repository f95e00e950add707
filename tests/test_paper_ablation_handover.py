"""Carrying a study to another machine (experiments/paper_ablation/handover.py): the data
fingerprint that guards a resumed run, and export / import of the study's small files."""

from __future__ import annotations

import csv
import filecmp
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from experiments.paper_ablation import handover
from experiments.paper_ablation.run import Given, Study
from experiments.paper_ablation.stages import StudyOptions, pick_inputs
from experiments.pick_checkpoint import INPUTS_NAME


def episode(path: Path, speed_mps: float = 10.0, compressed: bool = True) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    save = np.savez_compressed if compressed else np.savez
    save(path, ego=np.full((3, 6), speed_mps), flags=np.zeros((3, 3), bool))


def fake_run(run_dir: Path, step: int, snapshots: tuple[int, ...] = (),
             config: dict | None = None) -> None:
    (run_dir / "snapshots").mkdir(parents=True, exist_ok=True)
    for name in ("last.pt", "best.pt"):
        torch.save({"model": {}, "optimizer": {}, "config": config or {}, "step": step},
                   run_dir / name)
    (run_dir / "metrics.csv").write_text("step,loss\n500,1.0\n")
    for k in snapshots:
        torch.save({"model": {}, "step": k}, run_dir / "snapshots" / f"step_{k:06d}.pt")


def files_under(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


def never(*args):
    raise AssertionError(f"nothing should run, got {args}")


def test_an_episode_digest_follows_its_arrays_not_the_file(tmp_path):
    episode(tmp_path / "a.npz")
    episode(tmp_path / "b.npz", compressed=False)  # other bytes, the same arrays
    episode(tmp_path / "c.npz", speed_mps=10.5)
    assert (tmp_path / "a.npz").read_bytes() != (tmp_path / "b.npz").read_bytes()
    digest = {p: handover.episode_digest(tmp_path / p) for p in ("a.npz", "b.npz", "c.npz")}
    assert digest["a.npz"] == digest["b.npz"] != digest["c.npz"]


def test_training_records_the_data_then_refuses_other_data(tmp_path):
    opts = StudyOptions(tmp_path / "study", models=("m4",), steps=4)
    with pytest.raises(FileNotFoundError, match=r"no episodes in .*collect stage"):
        handover.check_data(opts.layout, opts.data, record=True)
    for seed in (1000, 1001):
        episode(opts.data / f"nudge_00{seed}.npz")
    trained = []

    def train(command, env):
        trained.append(command)
        fake_run(opts.layout.run_dir("m4"), 2)  # interrupted halfway: resumed next time

    study = Study(opts, Given(), run_command=train)
    with pytest.raises(RuntimeError, match="did not reach"):
        study.run(("train",), ["test"])
    recorded = json.loads((opts.root / handover.FINGERPRINT_NAME).read_text())
    assert sorted(recorded) == ["nudge_001000.npz", "nudge_001001.npz"]

    episode(opts.data / "nudge_001001.npz", compressed=False)  # collected again alike
    with pytest.raises(RuntimeError, match="did not reach"):
        study.run(("train",), ["test"])
    assert len(trained) == 2

    episode(opts.data / "nudge_001001.npz", speed_mps=11.0)
    episode(opts.data / "nudge_001002.npz")
    with pytest.raises(RuntimeError, match=r"1 extra \(nudge_001002.npz\); "
                                           r"1 different \(nudge_001001.npz\)"):
        study.run(("train",), ["test"])
    assert len(trained) == 2  # nothing trained on the other data


def test_export_carries_what_resumes_the_study_and_import_overwrites_nothing(tmp_path):
    layout = StudyOptions(tmp_path / "study").layout
    layout.root.mkdir(parents=True)
    # steps 4,000 at a snapshot every 1,500: the pick of the last 2 compares 1,500 and 3,000
    layout.record.write_text(json.dumps({"options": {
        "root": str(layout.root), "steps": 4000, "snapshot_every": 1500, "pick_last": 2}}))
    episode(layout.data / "nudge_001000.npz")
    fake_run(layout.run_dir("m4"), 3500, snapshots=(1500, 3000))
    fake_run(layout.run_dir("m0"), 500, snapshots=())
    fake_run(layout.run_dir("m1"), 4000, snapshots=(1500, 3000))  # finished
    # at the study's --steps, but trained toward more by an earlier invocation: resumable
    fake_run(layout.run_dir("m2"), 4000, config={"steps": 8000})
    (layout.run_dir("m0") / "snapshots" / "notes.txt").write_text("not carried")
    gif = layout.closed_loop("m4", "paper") / "videos" / "nudge_000.gif"
    gif.parent.mkdir(parents=True)
    gif.write_bytes(b"GIF89a")
    (gif.parents[1] / "summary.csv").write_text("scenario,episodes\nnudge,20\n")
    (gif.parents[1] / "study_source.json").write_text('{"step": 3500}')

    carry = tmp_path / "carry"
    handover.export(layout.root, carry)
    # the episodes and the GIF stay behind; a study older than fingerprints gets one
    assert files_under(carry) == [
        "closed_loop/m4/paper/study_source.json", "closed_loop/m4/paper/summary.csv",
        "data_fingerprint.json",
        "runs/m0/best.pt", "runs/m0/last.pt", "runs/m0/metrics.csv",
        "runs/m1/best.pt", "runs/m1/last.pt", "runs/m1/metrics.csv",
        "runs/m1/snapshots/step_001500.pt", "runs/m1/snapshots/step_003000.pt",
        "runs/m2/best.pt", "runs/m2/last.pt", "runs/m2/metrics.csv",
        "runs/m4/best.pt", "runs/m4/last.pt", "runs/m4/metrics.csv",
        "runs/m4/snapshots/step_001500.pt", "runs/m4/snapshots/step_003000.pt", "study.json"]
    with pytest.raises(FileExistsError, match="new folder"):
        handover.export(layout.root, carry)
    # a second export of the same study has the same bytes, slimmed checkpoints included, so
    # replacing a committed export shows unchanged weights as unchanged in git
    again = tmp_path / "carry_again"
    handover.export(layout.root, again)
    assert files_under(again) == files_under(carry)
    assert all(filecmp.cmp(carry / f, again / f, shallow=False) for f in files_under(carry))

    new = tmp_path / "next_machine"
    _, note = handover.import_(carry, new)
    assert torch.load(new / "runs/m4/last.pt")["step"] == 3500
    assert "optimizer" in torch.load(new / "runs/m4/last.pt")  # resumable
    # a finished run's last.pt only tells the study it is trained: planning weights only
    finished = torch.load(new / "runs/m1/last.pt", weights_only=False)
    assert finished["step"] == 4000 and "optimizer" not in finished
    assert "optimizer" in torch.load(new / "runs/m2/last.pt")
    assert "optimizer" not in torch.load(new / "runs/m4/best.pt", weights_only=False)
    assert f"exported from {layout.root}" in note  # another path: picks are made again
    (new / "runs/m4/best.pt").unlink()
    handover.import_(carry, new)  # an interrupted import is run again: it completes
    assert (new / "runs/m4/best.pt").exists()

    (carry / "runs/m4/metrics.csv").write_text("other")
    (new / "runs/m4/best.pt").unlink()
    with pytest.raises(FileExistsError, match=r"other runs/m4/metrics\.csv"):
        handover.import_(carry, new)
    assert not (new / "runs/m4/best.pt").exists()  # refused before copying anything


def test_a_finished_study_imported_at_its_path_runs_nothing_again(tmp_path):
    opts = StudyOptions(tmp_path / "study", models=("m4",), steps=3000, snapshot_every=1500,
                        pick_last=2, eval_episodes=2, rest_episodes=1)
    layout = opts.layout
    episode(opts.data / "nudge_001000.npz")
    (opts.data / "manifest.json").write_text(json.dumps({"episodes_total": 448, "missing": []}))
    fake_run(layout.run_dir("m4"), 3000, snapshots=(1500, 3000))
    picked = layout.run_dir("m4") / "snapshots" / "step_003000.pt"

    def pick_and_evaluate(command, env):
        if "pick_checkpoint.py" in " ".join(command):
            layout.pick("m4").mkdir(parents=True)
            with (layout.pick("m4") / "pick.csv").open("w", newline="") as f:
                writer = csv.DictWriter(f, ["checkpoint", "picked"])
                writer.writeheader()
                writer.writerow({"checkpoint": str(picked.parent / "step_001500.pt"),
                                 "picked": False})
                writer.writerow({"checkpoint": str(picked), "picked": True})
            # as pick_checkpoint.py records what it was asked
            (layout.pick("m4") / INPUTS_NAME).write_text(json.dumps(pick_inputs(
                opts, "m4", [picked.parent / "step_001500.pt", picked])))
            return
        out_dir = Path(next(a for a in command if a.startswith("out_dir=")).split("=", 1)[1])
        scenarios = next(a for a in command if a.startswith("scenarios="))[11:-1].split(",")
        episodes = int(next(a for a in command if a.startswith("episodes=")).split("=")[1])
        out_dir.mkdir(parents=True)
        (out_dir / "episodes.csv").write_text(
            "scenario,planner\n" + "".join(f"{s},{picked}\n" for s in scenarios))
        (out_dir / "summary.csv").write_text(
            "scenario,episodes\n" + "".join(f"{s},{episodes}\n" for s in scenarios))

    stages_ = ("collect", "train", "pick", "open_loop", "closed_loop")
    Study(opts, Given(), run_command=pick_and_evaluate,
          open_loop=lambda checkpoint, data: {"clean": {}, "perturbed": {}}).run(stages_, ["a"])
    handover.export(layout.root, tmp_path / "carry")
    moved = tmp_path / "moved"
    layout.root.rename(moved)  # the old machine is gone; the new one has the same path
    handover.import_(tmp_path / "carry", layout.root)
    # the pick's record came along: a changed look-ahead would still make it again
    assert (layout.pick("m4") / INPUTS_NAME).read_text() == (
        moved / "pick" / "m4" / INPUTS_NAME).read_text()
    (moved / "data").rename(opts.data)  # as its collect stage would make them again
    Study(opts, Given(), run_command=never, open_loop=never).run(stages_, ["b"])
    attempts = json.loads(layout.record.read_text())["stages"]
    assert [a["status"] for a in attempts["closed_loop"]] == ["ran", "skipped"]
    assert all(attempts[s][-1]["status"] == "skipped" for s in stages_)
