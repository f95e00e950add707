from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir

from chauffeurnet.config_checks import ConfigError
from chauffeurnet.data.episode import EpisodeFormatError
from chauffeurnet.locking import FolderBusyError, folder_lock
from chauffeurnet.training.checkpoint import load_checkpoint
from chauffeurnet.training.ema import WeightAverage
from chauffeurnet.training.export import export_for_planning
from chauffeurnet.training.loop import NonFiniteLossError, run_training
from tests.helpers import driving_episode

CONF = Path(__file__).resolve().parents[1] / "conf"


@pytest.fixture(scope="module")
def episodes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("episodes")
    for seed in range(4):
        driving_episode(frames=60, seed=seed).save(folder / f"test_{seed:06d}.npz")
    return folder


def tiny_cfg(episodes, out_dir, *overrides):
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        return compose("train", overrides=[
            "raster=tiny", "model=tiny", f"data.dir={episodes}", f"out_dir={out_dir}",
            "data.workers=0", "data.val_fraction=0.25", "batch_size=4", "steps=6",
            "val_every=3", "val_batches=2", "log_every=1", "progress=false", "threads=1",
            "optim.warmup_steps=2", *overrides])


@pytest.mark.parametrize("experiment", ["m0", "m1", "m2", "m3", "m4"])
def test_every_experiment_composes(experiment):
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        cfg = compose("train", overrides=[f"experiment={experiment}"])
    expected = {"m0": (1.0, 0.0, 0.0, 0.0), "m1": (1.0, 0.0, 0.0, 0.5),
                "m2": (1.0, 1.0, 0.0, 0.5), "m3": (0.5, 1.0, 0.0, 0.5),
                "m4": (1.0, 1.0, 0.5, 0.5)}[experiment]
    got = (cfg.loss.w_imit, cfg.loss.w_env, cfg.loss.imitation_dropout_p, cfg.data.perturb_prob)
    assert got == expected
    assert cfg.experiment_name == experiment and cfg.data.past_dropout_prob == 0.5


def test_training_logs_and_checkpoints(episodes, tmp_path):
    final = run_training(tiny_cfg(episodes, tmp_path, "experiment=m4"))
    assert final["step"] == 6
    written = {p.name for p in tmp_path.iterdir()}
    assert {"last.pt", "best.pt", "metrics.csv", "tensorboard"} <= written
    with (tmp_path / "metrics.csv").open() as f:
        rows = list(csv.DictReader(f))
    columns = set(rows[0])
    for term in ("waypoint", "subpixel", "heading", "speed", "box", "collision", "on_road",
                 "geometry", "road_mask", "perception"):
        assert f"train/{term}" in columns
    assert "val_perturbed/model_l2_px_w9" in columns and "val_clean/cv_l2_m_mean" in columns
    state = load_checkpoint(tmp_path / "last.pt")
    assert state["step"] == 6 and {"optimizer", "scheduler", "rng", "config"} <= set(state)


@pytest.mark.parametrize("stop_at", [3, 2])  # at a validation step, and between two
def test_resume_reproduces_an_uninterrupted_run(episodes, tmp_path, stop_at):
    run_training(tiny_cfg(episodes, tmp_path / "a", "experiment=m2"))
    run_training(tiny_cfg(episodes, tmp_path / "b", "experiment=m2", f"stop_at_step={stop_at}"))
    assert load_checkpoint(tmp_path / "b" / "last.pt")["step"] == stop_at
    run_training(tiny_cfg(episodes, tmp_path / "b", "experiment=m2", "resume=true"))
    a = load_checkpoint(tmp_path / "a" / "last.pt")["model"]
    b = load_checkpoint(tmp_path / "b" / "last.pt")["model"]
    for name in a:
        torch.testing.assert_close(a[name], b[name], rtol=0, atol=0, msg=name)
    # the log too: every row, the validation at the step it stopped at included
    def logged(run: str) -> list[tuple[str, str]]:
        with (tmp_path / run / "metrics.csv").open() as f:
            return [(r["step"], r["val_clean/model_l2_px_mean"]) for r in csv.DictReader(f)]

    assert ("3", "") in logged("a") and logged("b") == logged("a")
    best = [load_checkpoint(tmp_path / run / "best.pt")["step"] for run in ("a", "b")]
    assert best[0] == best[1]


def test_weight_average_moves_by_one_minus_decay_and_copies_counters():
    model = torch.nn.Sequential(torch.nn.Linear(2, 1), torch.nn.BatchNorm1d(1))
    average = WeightAverage(model, decay=0.75)
    before = average.model[0].weight.clone()
    with torch.no_grad():
        model[0].weight.add_(4.0)
    model[1].num_batches_tracked.fill_(7)
    average.update(model)
    torch.testing.assert_close(average.model[0].weight, before + 1.0)  # 0.25 of the step
    assert int(average.model[1].num_batches_tracked) == 7
    with pytest.raises(ValueError, match=r"ema_decay=1\.0"):
        WeightAverage(model, decay=1.0)


def test_weight_average_is_saved_resumed_and_snapshotted(episodes, tmp_path):
    options = ("experiment=m2", "ema_decay=0.5", "snapshot_every=3")
    run_training(tiny_cfg(episodes, tmp_path / "a", *options))
    run_training(tiny_cfg(episodes, tmp_path / "b", *options, "stop_at_step=3"))
    run_training(tiny_cfg(episodes, tmp_path / "b", *options, "resume=true"))
    a, b = (load_checkpoint(tmp_path / run / "last.pt") for run in ("a", "b"))
    for field in ("model", "train_model"):
        for name in a[field]:
            torch.testing.assert_close(a[field][name], b[field][name], rtol=0, atol=0,
                                       msg=f"{field}.{name}")
    weights = [k for k, v in a["model"].items() if v.is_floating_point() and "running" not in k]
    assert any(not torch.equal(a["model"][k], a["train_model"][k]) for k in weights)  # it lags
    snapshots = sorted(p.name for p in (tmp_path / "a" / "snapshots").iterdir())
    assert snapshots == ["step_000003.pt", "step_000006.pt"]
    with pytest.raises(ValueError, match="ema_decay"):  # the average cannot be switched off
        run_training(tiny_cfg(episodes, tmp_path / "b", "experiment=m2", "resume=true"))
    with pytest.raises(ValueError, match="snapshot_every=2 must be a multiple of val_every=3"):
        run_training(tiny_cfg(episodes, tmp_path / "c", *options[:2], "snapshot_every=2"))
    last_snapshot = load_checkpoint(tmp_path / "a" / "snapshots" / "step_000006.pt")
    assert "optimizer" not in last_snapshot
    for key, value in a["model"].items():
        torch.testing.assert_close(last_snapshot["model"][key], value, rtol=0, atol=0)


def test_nonfinite_loss_stops_with_saved_state(episodes, tmp_path):
    with pytest.raises(NonFiniteLossError, match="step 0"):
        run_training(tiny_cfg(episodes, tmp_path, "+loss.terms.speed=nan"))
    assert (tmp_path / "nonfinite.pt").exists()


def test_missing_data_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"data\.dir"):
        run_training(tiny_cfg(tmp_path / "nothing", tmp_path))


def test_extra_data_folders_train_as_one_folder_holding_them_all(episodes, tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    first.mkdir(), second.mkdir()
    for k, path in enumerate(sorted(episodes.glob("*.npz"))):
        (first if k % 2 else second).joinpath(path.name).write_bytes(path.read_bytes())
    run_training(tiny_cfg(episodes, tmp_path / "one"))
    run_training(tiny_cfg(first, tmp_path / "two", f"data.extra_dirs=[{second}]"))
    one = load_checkpoint(tmp_path / "one" / "last.pt")["model"]
    two = load_checkpoint(tmp_path / "two" / "last.pt")["model"]
    assert all(torch.equal(one[name], two[name]) for name in one)


def test_extra_data_folders_refuse_a_missing_folder_and_a_name_twice(episodes, tmp_path):
    with pytest.raises(FileNotFoundError, match=r"data\.extra_dirs: .*nothing"):
        run_training(tiny_cfg(episodes, tmp_path / "a",
                              f"data.extra_dirs=[{tmp_path / 'nothing'}]"))
    with pytest.raises(ValueError, match=r"test_000000\.npz .*same name"):
        run_training(tiny_cfg(episodes, tmp_path / "b", f"data.extra_dirs=[{episodes}]"))


def test_a_second_trainer_of_one_out_dir_is_refused_and_changes_nothing(episodes, tmp_path):
    run_training(tiny_cfg(episodes, tmp_path, "stop_at_step=3"))
    before = {p.name: p.read_bytes() for p in tmp_path.glob("*.pt")}
    # as a trainer still running in another process holds it
    with folder_lock(tmp_path), \
            pytest.raises(FolderBusyError, match=f"{tmp_path}.*trains a model"):
        run_training(tiny_cfg(episodes, tmp_path, "resume=true"))
    assert {p.name: p.read_bytes() for p in tmp_path.glob("*.pt")} == before
    assert run_training(tiny_cfg(episodes, tmp_path, "resume=true"))["step"] == 6


def test_a_resume_toward_other_steps_warns_that_the_schedule_changes(episodes, tmp_path):
    run_training(tiny_cfg(episodes, tmp_path, "steps=4", "stop_at_step=3"))
    with pytest.warns(UserWarning, match=r"steps=4; resumed with steps=6.*from step 3"):
        run_training(tiny_cfg(episodes, tmp_path, "resume=true"))


def test_a_planning_export_is_not_resumed(episodes, tmp_path):
    run_training(tiny_cfg(episodes, tmp_path, "stop_at_step=3"))
    export_for_planning(tmp_path / "last.pt", tmp_path / "last.pt")
    with pytest.raises(ValueError, match=r"last\.pt holds planning weights only.*own last\.pt"):
        run_training(tiny_cfg(episodes, tmp_path, "resume=true"))


def _ddp_worker(rank, world_size, port, episodes, out_dir):
    import os

    os.environ.update(RANK=str(rank), WORLD_SIZE=str(world_size), LOCAL_RANK=str(rank),
                      MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))
    run_training(tiny_cfg(episodes, out_dir, "experiment=m2", "steps=2", "val_every=2",
                          "device=cpu"))


@pytest.mark.slow
def test_two_process_ddp_step_on_cpu(episodes, tmp_path):
    import socket

    import torch.multiprocessing as tmp

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    tmp.spawn(_ddp_worker, args=(2, port, episodes, tmp_path), nprocs=2, join=True)
    state = load_checkpoint(tmp_path / "last.pt")
    assert state["step"] == 2  # only rank 0 writes; both ranks stepped in lockstep


def test_gpu_hardware_preset_is_the_paper_resolution():
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        cfg = compose("train", overrides=["hardware=gpu", "experiment=m4"])
    assert (cfg.raster.preset, cfg.model.preset) == ("paper", "paper")
    assert cfg.precision == "auto" and cfg.device == "auto" and cfg.data.workers == 8
    assert cfg.loss.imitation_dropout_p == 0.5  # the experiment still applies


@pytest.mark.parametrize("launcher,target", [("local", "JoblibLauncher"),
                                             ("slurm", "SlurmLauncher")])
def test_sweep_launchers_compose(launcher, target):
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        cfg = compose("train", overrides=[f"hydra/launcher={launcher}", "experiment=m4"],
                      return_hydra_config=True)
    assert cfg.hydra.launcher._target_.endswith(target)
    assert cfg.hydra.sweep.subdir == "m4"


@pytest.mark.slow
def test_local_sweep_trains_with_data_loader_workers(episodes, tmp_path):
    """The joblib launcher runs each job in a loky worker, where DataLoader workers fail to start
    unless their start method is named (pytorch/pytorch#44687)."""
    import subprocess
    import sys

    command = [sys.executable, "-m", "chauffeurnet.train", "-m", "experiment=m0,m4",
               "hydra/launcher=local", "hydra.launcher.n_jobs=2", "raster=tiny", "model=tiny",
               f"data.dir={episodes}", "data.workers=1", "data.val_fraction=0.25",
               "batch_size=2", "steps=2", "val_every=2", "val_batches=1", "progress=false",
               "threads=1", f"out_dir={tmp_path}/${{experiment_name}}",
               f"hydra.sweep.dir={tmp_path}/multirun"]
    subprocess.run(command, check=True, capture_output=True, cwd=CONF.parent, timeout=300)
    for name in ("m0", "m4"):
        assert load_checkpoint(tmp_path / name / "last.pt")["step"] == 2


def test_bf16_training_runs_and_keeps_fp32_weights(episodes, tmp_path):
    final = run_training(tiny_cfg(episodes, tmp_path, "experiment=m2", "precision=bf16",
                                  "steps=2", "val_every=2"))
    assert final["step"] == 2
    weights = load_checkpoint(tmp_path / "last.pt")["model"]
    assert all(w.dtype in (torch.float32, torch.int64) for w in weights.values())


def test_init_from_starts_with_the_given_weights(episodes, tmp_path):
    run_training(tiny_cfg(episodes, tmp_path / "a", "experiment=m2", "steps=2", "val_every=2"))
    source = tmp_path / "a" / "last.pt"
    run_training(tiny_cfg(episodes, tmp_path / "b", "experiment=m2", "steps=1", "val_every=1",
                          f"init_from={source}", "optim.lr=0.0"))
    a = load_checkpoint(source)["model"]
    b = load_checkpoint(tmp_path / "b" / "last.pt")["model"]
    for name, value in a.items():
        if value.is_floating_point() and "running" not in name:
            torch.testing.assert_close(value, b[name], msg=name)


def test_fine_tuning_from_a_planning_export_starts_only_the_training_heads_afresh(
        episodes, tmp_path):
    from chauffeurnet.training.export import export_for_planning

    run_training(tiny_cfg(episodes, tmp_path / "a", "experiment=m4", "steps=2", "val_every=2"))
    slim = export_for_planning(tmp_path / "a" / "last.pt", tmp_path / "slim.pt")
    run_training(tiny_cfg(episodes, tmp_path / "b", "experiment=m4", "steps=1", "val_every=1",
                          f"init_from={slim}", "optim.lr=0.0"))
    a, b = load_checkpoint(slim)["model"], load_checkpoint(tmp_path / "b" / "last.pt")["model"]
    for name, value in a.items():
        if value.is_floating_point() and "running" not in name:
            torch.testing.assert_close(value, b[name], msg=name)
    planning_only = {k: v for k, v in a.items() if not k.startswith("feature_net.")}
    torch.save({**load_checkpoint(slim), "model": planning_only}, tmp_path / "partial.pt")
    with pytest.raises(ValueError, match="lacks weights"):
        run_training(tiny_cfg(episodes, tmp_path / "c", "experiment=m4", "steps=1",
                              f"init_from={tmp_path / 'partial.pt'}"))


def test_export_keeps_the_inference_path_only(episodes, tmp_path):
    from chauffeurnet.training.export import export_for_planning
    from chauffeurnet.training.loop import build_model

    run_training(tiny_cfg(episodes, tmp_path / "run", "experiment=m4", "steps=2",
                          "val_every=2"))
    slim_path = export_for_planning(tmp_path / "run" / "best.pt", tmp_path / "slim.pt")
    full, slim = load_checkpoint(tmp_path / "run" / "best.pt"), load_checkpoint(slim_path)
    assert "optimizer" not in slim and "rng" not in slim
    assert not any(k.startswith(("perception_rnn.", "road_mask_net.")) for k in slim["model"])
    models = []
    for state in (full, slim):
        model = build_model(state["config"]["model"], training_heads=False)
        model.load_state_dict(state["model"], strict=False)
        models.append(model.eval())
    raster = torch.randint(0, 255, (1, 17, 64, 64), dtype=torch.uint8)
    with torch.no_grad():
        a, b = (m(raster).waypoints_px for m in models)
    assert torch.equal(a, b)


def test_an_episode_with_nan_stops_training_before_a_step_naming_file_frame_and_slot(
        episodes, tmp_path):
    data = tmp_path / "episodes"
    data.mkdir()
    for path in episodes.glob("*.npz"):
        (data / path.name).write_bytes(path.read_bytes())
    bad = data / "test_000000.npz"
    with np.load(bad) as z:
        arrays = {k: z[k] for k in z.files}
    assert arrays["agents_valid"][33, 2]
    arrays["agents"][33, 2, 0] = np.nan  # as a recorder bug would leave it
    np.savez_compressed(bad, **arrays)
    with pytest.raises(EpisodeFormatError,
                       match=r"test_000000\.npz: field 'agents': frame 33, slot 2"):
        run_training(tiny_cfg(data, tmp_path / "run"))
    assert not (tmp_path / "run" / "last.pt").exists()


def test_a_run_in_out_dir_needs_resume_or_overwrite(episodes, tmp_path):
    run_training(tiny_cfg(episodes, tmp_path, "stop_at_step=3"))
    (tmp_path / "snapshots").mkdir()
    (tmp_path / "snapshots" / "step_000009.pt").write_bytes(b"of the earlier run")
    before = {p.name: p.read_bytes() for p in tmp_path.glob("*.pt")}
    with pytest.raises(FileExistsError, match=rf"out_dir={tmp_path} holds a run \(last\.pt, "
                                              r"best\.pt\): resume=true .* overwrite=true"):
        run_training(tiny_cfg(episodes, tmp_path))
    assert {p.name: p.read_bytes() for p in tmp_path.glob("*.pt")} == before
    with pytest.raises(ConfigError, match="resume=true and overwrite=true"):
        run_training(tiny_cfg(episodes, tmp_path, "resume=true", "overwrite=true"))
    assert run_training(tiny_cfg(episodes, tmp_path, "overwrite=true", "steps=2",
                                 "val_every=2"))["step"] == 2
    assert load_checkpoint(tmp_path / "last.pt")["step"] == 2  # afresh: not 3 + anything
    assert not (tmp_path / "snapshots").exists()
    with (tmp_path / "metrics.csv").open() as f:
        assert {r["step"] for r in csv.DictReader(f)} == {"1", "2"}  # the new run's alone


@pytest.mark.parametrize("option", ["steps=2.5", "batch_size=0", "val_every=1.5",
                                    "stop_at_step=2.5", "data.workers=-1"])
def test_a_bad_count_is_named_before_any_work(episodes, tmp_path, option):
    name, value = option.split("=")
    with pytest.raises(ConfigError, match=rf"{name}={value}: expected an integer"):
        run_training(tiny_cfg(episodes, tmp_path / "run", option))
    assert not (tmp_path / "run").exists()


def test_an_unknown_raster_override_is_refused_naming_it(episodes, tmp_path):
    with pytest.raises(ValueError, match=r"raster.overrides: unknown fields \['pixel_m'\]"):
        run_training(tiny_cfg(episodes, tmp_path, "+raster.overrides.pixel_m=0.5"))
