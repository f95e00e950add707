"""The highway-env half of the behavioural-cloning baseline: labels, frames, training, loop."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from chauffeurnet.baselines.actions import (
    ACCELERATE,
    BRAKE,
    CLASS_NAMES,
    COAST,
    LEFT,
    LEFT_BRAKE,
    NUM_CLASSES,
    RIGHT,
    RIGHT_BRAKE,
)
from chauffeurnet.baselines.highway_frames import (
    FRAME_PX,
    episode_frames,
    make_rasterizer,
    network_input,
)
from chauffeurnet.baselines.highway_labels import (
    LabelConfig,
    class_command,
    classify,
    curvature_of_steering,
    motion_labels,
    steering_of_curvature,
)
from chauffeurnet.baselines.highway_pipeline import collection_order, train_from_episodes
from chauffeurnet.baselines.highway_policy import BCPolicy
from chauffeurnet.baselines.trainer import load_checkpoint
from chauffeurnet.data.episode import Episode, Frame
from chauffeurnet.evaluation.planners import absolute_spec, bc_checkpoint, make_planner
from chauffeurnet.evaluation.rollout import RolloutConfig, run_rollout
from rasterizer.scene import LightState
from tests.helpers import driving_episode, straight_map

torch.set_num_threads(1)
CFG = LabelConfig()


def _bicycle_frame(steering_left_rad: float, accel_mps2: float, speed_mps: float,
                   length_m: float = 5.0, dt_s: float = 0.2, ticks: int = 2) -> np.ndarray:
    """ego [2, 6] of one frame of highway-env's kinematic bicycle holding a command."""
    x = y = heading = 0.0
    v = speed_mps
    start = np.array([x, y, heading, v, length_m, 2.0])
    beta = np.arctan(np.tan(steering_left_rad) / 2)
    for _ in range(ticks):
        h = dt_s / ticks
        x += v * np.cos(heading + beta) * h
        y += v * np.sin(heading + beta) * h
        heading += v * np.sin(beta) / (length_m / 2) * h
        v += accel_mps2 * h
    return np.stack([start, [x, y, heading, v, length_m, 2.0]])


@pytest.mark.parametrize("label", range(NUM_CLASSES))
@pytest.mark.parametrize("speed_mps", [3.0, 12.0, 28.0])
def test_class_played_one_frame_reads_back_as_itself(label: int, speed_mps: float) -> None:
    steer, accel = class_command(label, CFG)
    assert motion_labels(_bicycle_frame(steer, accel, speed_mps), 0.2, CFG)[0] == label


def test_commands_signs_and_brake_power() -> None:
    assert class_command(COAST, CFG) == (0.0, 0.0)
    assert class_command(ACCELERATE, CFG) == (0.0, 1.5)
    assert class_command(BRAKE, CFG) == pytest.approx((0.0, -1.8))
    assert class_command(LEFT, CFG) == (0.05, 0.0)  # right-handed: + steers left
    assert class_command(RIGHT_BRAKE, CFG) == pytest.approx((-0.05, -1.8))
    with pytest.raises(ValueError):
        class_command(NUM_CLASSES, CFG)


def test_thresholds_and_priorities() -> None:
    steer = np.array([0.0, 0.0, 0.0, 0.024, 0.026, -0.026, 0.03, -0.03, 0.03])
    accel = np.array([0.74, 0.76, -0.91, 0.0, 0.0, 0.0, -1.0, -1.0, 1.0])
    expected = [COAST, ACCELERATE, BRAKE, COAST, LEFT, RIGHT, LEFT_BRAKE, RIGHT_BRAKE, LEFT]
    assert classify(steer, accel, CFG).tolist() == expected
    with pytest.raises(ValueError):
        LabelConfig(steer_rad=0.05, steer_threshold_rad=0.06)


def test_curvature_steering_inverse_and_standing_car() -> None:
    steer = np.linspace(-0.5, 0.5, 11)
    np.testing.assert_allclose(steering_of_curvature(curvature_of_steering(steer, 5.0), 5.0),
                               steer, atol=1e-12)
    # Full lock while standing (nudge's expert does it) turns nothing: no steering class.
    ego = np.array([[0.0, 0.0, 0.0, 0.0, 5.0, 2.0], [0.0, 0.0, 0.02, 0.0, 5.0, 2.0]])
    assert motion_labels(ego, 0.2, CFG)[0] == COAST


def test_frames_from_a_hand_built_episode() -> None:
    episode = driving_episode(frames=12)
    frames = episode_frames(make_rasterizer(), episode, np.arange(0, 12, 3))
    assert frames.shape == (4, FRAME_PX, FRAME_PX) and frames.dtype == np.uint8
    assert frames.max() > 0  # road and cars are drawn
    assert not np.array_equal(frames[0], frames[-1])  # a car appears, the lights change
    x = network_input(frames)
    assert x.shape == (4, 1, 84, 84) and x.dtype == np.float32 and 0 < x.max() <= 1.0


def test_collection_order_interleaves_scenarios() -> None:
    paths = ["b_001001.npz", "a_001001.npz", "b_001000.npz", "a_001000.npz"]
    assert [p.name for p in collection_order(paths)] == [
        "a_001000.npz", "b_001000.npz", "a_001001.npz", "b_001001.npz"]


def test_bc_spec_paths_are_made_absolute_by_the_cli() -> None:
    assert bc_checkpoint("bc:x/bc.pt") == Path("x/bc.pt")
    assert bc_checkpoint("constant-velocity") is None
    assert bc_checkpoint("runs/m4/best.pt") is None

    def to_absolute(path: str) -> str:
        return path if path.startswith("/") else f"/work/{path}"

    assert absolute_spec("bc:x/bc.pt", to_absolute) == "bc:/work/x/bc.pt"
    assert absolute_spec("runs/best.pt", to_absolute) == "/work/runs/best.pt"
    assert absolute_spec("expert", to_absolute) == "expert"


def _braking_episode(seed: int, frames: int = 30) -> Episode:
    """The ego brakes at 2 m/s2 from 10 m/s for 3 s, then holds 4 m/s: two classes to learn."""
    episode = Episode(straight_map(), np.array([[0.0, 0.0], [200.0, 0.0]]), 0.2, "test", seed)
    x_m, v_mps = 0.0, 10.0
    for i in range(frames):
        agent = np.array([[30.0 + 2.0 * seed, -4.0, 0.0, 0.0, 5.0, 2.0]])
        episode.append(Frame(0.2 * i, np.array([x_m, 0.0, 0.0, v_mps, 5.0, 2.0]),
                             np.zeros(2), np.array([7]), ["car"], agent,
                             np.array([LightState.GREEN], np.uint8)))
        accel = -2.0 if i < 15 else 0.0
        x_m += v_mps * 0.2 + 0.5 * accel * 0.04
        v_mps += accel * 0.2
    return episode


def test_tiny_training_lowers_the_loss_and_the_policy_drives(tmp_path: Path) -> None:
    for seed in range(2):
        _braking_episode(seed).save(tmp_path / f"test_{1000 + seed:06d}.npz")
    checkpoint = tmp_path / "bc.pt"
    summary = train_from_episodes(tmp_path, checkpoint, labels=CFG, accelerate_drop=0.0,
                                  braking_repeat=2, train_fraction=0.8, epochs=4,
                                  batch_size=16, seed=0, progress=False)
    counts = dict(zip(CLASS_NAMES, summary["class_counts"], strict=True))
    assert counts["brake"] > 0 and counts["coast"] > 0
    losses = [h["train_loss"] for h in summary["history"]]
    assert losses[-1] < losses[0]
    _, meta = load_checkpoint(checkpoint)
    assert meta["labels"]["steer_rad"] == CFG.steer_rad

    policy = make_planner(f"bc:{checkpoint}")
    assert isinstance(policy, BCPolicy)
    policy.reset("nudge", 0)
    rollout = run_rollout("nudge", 0, policy, RolloutConfig(warmup_s=2.0,
                                                            env_config={"duration_s": 3.0}))
    assert rollout.plans == []  # no Plan: the clone commands the car itself
    steps = len(rollout.episode) - rollout.takeover_frame - 1
    assert steps >= 10
    # Every command after the hand-over is one of the clone's: its steering is one of the three.
    played = rollout.episode.controls[rollout.takeover_frame + 1:, 0]  # highway-env's sign
    allowed = [-CFG.steer_rad, 0.0, CFG.steer_rad]
    assert np.isin(np.round(-played, 6), np.round(allowed, 6)).all()
