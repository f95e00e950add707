"""The CarRacing behavioural-cloning baseline: mapping, reading, preprocessing, net, training."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from chauffeurnet.baselines.actions import (
    ACCELERATE,
    BRAKE,
    BRAKING_CLASSES,
    CLASS_ACTIONS,
    COAST,
    LEFT,
    LEFT_BRAKE,
    NUM_CLASSES,
    PLAY_BRAKE_POWER,
    RIGHT,
    RIGHT_BRAKE,
    action_to_class,
    class_to_action,
)
from chauffeurnet.baselines.dataset import balance_classes, split_in_time
from chauffeurnet.baselines.demo_file import load_demonstrations, save_demonstrations
from chauffeurnet.baselines.network import BCNet
from chauffeurnet.baselines.preprocess import preprocess_frames
from chauffeurnet.baselines.trainer import load_checkpoint, train_classifier

CONF_DIR = Path(__file__).resolve().parents[1] / "conf"


def test_classes_round_trip_at_full_and_play_brake_power():
    labels = np.arange(NUM_CLASSES)
    np.testing.assert_array_equal(action_to_class(class_to_action(labels, 1.0)), labels)
    np.testing.assert_array_equal(action_to_class(class_to_action(labels)), labels)
    assert class_to_action(BRAKE)[2] == pytest.approx(PLAY_BRAKE_POWER)
    np.testing.assert_array_equal(class_to_action(labels, 1.0), CLASS_ACTIONS)


@pytest.mark.parametrize(
    ("action", "label"),
    [
        ([0.0, 0.0, 0.0], COAST),
        ([0.2, 0.3, 0.05], COAST),  # light touches are no key
        ([0.3, 0.9, 0.0], ACCELERATE),
        ([0.0, 1.0, 0.5], BRAKE),  # brake wins over throttle
        ([-0.7, 0.8, 0.0], LEFT),  # steering wins over throttle
        ([-1.0, 0.0, 0.3], LEFT_BRAKE),
        ([0.6, 0.0, 0.0], RIGHT),
        ([0.5, 0.0, 0.2], RIGHT_BRAKE),
    ],
)
def test_continuous_actions_map_to_the_nearest_key(action, label):
    assert int(action_to_class(np.array([action]))[0]) == label


def test_mapping_rejects_bad_input():
    with pytest.raises(ValueError, match="last axis of 3"):
        action_to_class(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="class labels"):
        class_to_action(np.array([7]))


def test_balancing_drops_accelerate_and_repeats_braking():
    labels = np.array(
        [ACCELERATE] * 1000 + [BRAKE] * 10 + [LEFT_BRAKE] * 5 + [RIGHT] * 20 + [COAST] * 7
    )
    rng = np.random.default_rng(0)
    idx = balance_classes(labels, accelerate_drop=0.75, braking_repeat=3, rng=rng)
    counts = np.bincount(labels[idx], minlength=NUM_CLASSES)
    assert 200 < counts[ACCELERATE] < 300  # about a quarter kept
    assert counts[BRAKE] == 30 and counts[LEFT_BRAKE] == 15
    assert counts[RIGHT] == 20 and counts[COAST] == 7
    assert np.all(np.diff(idx) >= 0), "time order must survive balancing"
    # Deterministic given the generator's seed.
    again = balance_classes(labels, 0.75, 3, np.random.default_rng(0))
    np.testing.assert_array_equal(idx, again)
    np.testing.assert_array_equal(balance_classes(labels, 0.0, 1, rng), np.arange(len(labels)))
    with pytest.raises(ValueError, match="accelerate_drop"):
        balance_classes(labels, 1.0, 2, rng)
    with pytest.raises(ValueError, match="braking_repeat"):
        balance_classes(labels, 0.5, 0, rng)


def test_split_is_in_time_order():
    train, val = split_in_time(10, 0.8)
    np.testing.assert_array_equal(train, np.arange(8))
    np.testing.assert_array_equal(val, [8, 9])
    with pytest.raises(ValueError, match="empty"):
        split_in_time(3, 0.9)


def test_preprocessing_pads_crops_and_scales():
    frames = np.zeros((2, 96, 96, 3), dtype=np.uint8)
    frames[:, 84:, :] = 255  # status bar: must be cropped away
    frames[:, :, :6] = 255  # left margin lost to the centred crop
    frames[:, :, 90:] = 255  # right margin likewise
    frames[0, 0, 6] = (255, 0, 0)  # red: the top-left corner that is kept
    frames[0, 83, 89] = 128  # grey: the bottom-right corner that is kept
    out = preprocess_frames(frames)
    assert out.shape == (2, 1, 84, 84) and out.dtype == np.float32
    assert out[0, 0, 0, 0] == pytest.approx(0.299, abs=0.01)  # red's luma
    assert out[0, 0, 83, 83] == pytest.approx(128 / 255, abs=0.01)
    out[0, 0, 0, 0] = out[0, 0, 83, 83] = 0.0
    assert out.max() == 0.0, "status bar or side margins leaked into the crop"
    with pytest.raises(ValueError, match=r"\[T, H, W, 3\]"):
        preprocess_frames(np.zeros((96, 96, 3), dtype=np.uint8))


def test_status_bar_experiment_crops_from_the_bottom():
    frames = np.zeros((1, 96, 96, 3), dtype=np.uint8)
    frames[0, 90, 10] = 255  # in the status bar (rows 84..95): the speed bar's place
    frames[0, 5, 10] = 255  # far ahead, in the 12 top rows the experiment gives up
    baseline = preprocess_frames(frames)
    kept = preprocess_frames(frames, keep_status_bar=True)
    assert baseline[0, 0, 5, 4] == 1.0 and baseline.sum() == 1.0
    assert kept[0, 0, 90 - 12, 4] == 1.0 and kept.sum() == 1.0


def test_network_shapes_and_layers():
    net = BCNet().eval()
    assert net(torch.zeros(5, 1, 84, 84)).shape == (5, NUM_CLASSES)
    assert net.features[:-2](torch.zeros(1, 1, 84, 84)).shape == (1, 64 * 7 * 7)
    convs = [m for m in net.modules() if isinstance(m, torch.nn.Conv2d)]
    assert [(c.out_channels, c.kernel_size, c.stride) for c in convs] == [
        (32, (8, 8), (4, 4)),
        (64, (4, 4), (2, 2)),
        (64, (3, 3), (1, 1)),
    ]


def test_demonstration_file_round_trip_and_bad_files(tmp_path):
    rng = np.random.default_rng(1)
    frames = rng.integers(0, 256, (6, 96, 96, 3), dtype=np.uint8)
    actions = CLASS_ACTIONS[rng.integers(0, NUM_CLASSES, 6)]
    path = tmp_path / "demo.pkl.gz"
    save_demonstrations(path, frames, actions)
    assert not (tmp_path / "demo.pkl.gz.tmp").exists()
    f2, a2 = load_demonstrations(path)
    np.testing.assert_array_equal(f2, frames)
    np.testing.assert_array_equal(a2, actions)
    assert a2.dtype == np.float32

    corrupt = tmp_path / "corrupt.pkl.gz"
    corrupt.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ValueError, match=r"corrupt\.pkl\.gz"):
        load_demonstrations(corrupt)
    with pytest.raises(FileNotFoundError, match=r"missing\.pkl\.gz"):
        load_demonstrations(tmp_path / "missing.pkl.gz")
    with pytest.raises(ValueError, match="5 actions"):
        save_demonstrations(path, frames, actions[:5])


def _synthetic_set(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Frames whose class is written as a bright block at a class-specific column."""
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, NUM_CLASSES, n)
    frames = rng.uniform(0.0, 0.2, (n, 1, 84, 84)).astype(np.float32)
    for i, c in enumerate(labels):
        frames[i, 0, 30:54, 12 * c : 12 * c + 12] = 1.0
    return frames, labels


def test_tiny_training_lowers_the_loss(tmp_path):
    torch.set_num_threads(1)
    xt, yt = _synthetic_set(256, 0)
    xv, yv = _synthetic_set(64, 1)
    result = train_classifier(xt, yt, xv, yv, epochs=4, batch_size=32, seed=0)
    first, last = result.history[0], result.history[-1]
    assert last.train_loss < 0.7 * first.train_loss
    assert last.val_accuracy > 0.5  # chance is 1/7
    again = train_classifier(xt, yt, xv, yv, epochs=1, batch_size=32, seed=0)
    assert again.history[0].train_loss == pytest.approx(first.train_loss)


def test_train_command_writes_a_loadable_checkpoint(tmp_path):
    from hydra import compose, initialize_config_dir

    from chauffeurnet.baselines.carracing import run

    rng = np.random.default_rng(2)
    labels = np.r_[np.arange(NUM_CLASSES), rng.integers(0, NUM_CLASSES, 33)]
    frames = rng.integers(0, 256, (len(labels), 96, 96, 3), dtype=np.uint8)
    data = tmp_path / "demo.pkl.gz"
    save_demonstrations(data, frames, CLASS_ACTIONS[labels])
    ckpt = tmp_path / "bc.pt"
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        cfg = compose(
            "baseline_carracing",
            overrides=[
                "command=train",
                f"train.data={data}",
                f"train.checkpoint={ckpt}",
                "train.epochs=1",
                "train.batch_size=8",
                "progress=false",
            ],
        )
        summary = run(cfg)
        warm = tmp_path / "warm.pt"
        run(
            compose(
                "baseline_carracing",
                overrides=[
                    "command=train",
                    f"train.data={data}",
                    f"train.checkpoint={warm}",
                    f"train.init_checkpoint={ckpt}",
                    "train.epochs=1",
                    "train.batch_size=8",
                    "progress=false",
                ],
            )
        )
        missing = compose("baseline_carracing")
    assert summary["train_samples"] + summary["val_samples"] >= len(labels)
    model, meta = load_checkpoint(ckpt)
    assert meta["braking_repeat"] == cfg.train.braking_repeat
    assert meta["init_checkpoint"] is None
    assert load_checkpoint(warm)[1]["init_checkpoint"] == str(ckpt)
    assert meta["keep_status_bar"] is False
    assert model(torch.zeros(2, 1, 84, 84)).shape == (2, NUM_CLASSES)
    from omegaconf.errors import MissingMandatoryValue

    with pytest.raises(MissingMandatoryValue, match="command"):
        run(missing)


def test_expert_drives_along_the_track_and_records_keys():
    pytest.importorskip("Box2D")
    from chauffeurnet.baselines.carracing_play import expert_driver, make_env, run_episode

    env = make_env(max_steps=150)
    r = run_episode(env, expert_driver(), seed=3, record=True)
    env.close()
    assert r.steps == 150
    assert r.frames.shape == (150, 96, 96, 3) and r.frames.dtype == np.uint8
    # Every recorded action is one of the 7 key combinations.
    assert np.all((r.actions[:, None, :] == CLASS_ACTIONS[None]).all(-1).any(-1))
    assert r.tiles_visited >= 25, "the expert should cover ground in 3 s"
    assert r.reward > 0


def test_key_noise_holds_random_keys_for_bounded_spells():
    from chauffeurnet.baselines.carracing_play import KeyNoise

    assert [KeyNoise(0.0, 5, 0)(c) for c in range(NUM_CLASSES)] == list(range(NUM_CLASSES))
    noise = KeyNoise(0.2, 4, 7)
    played = np.array([noise(COAST) for _ in range(2000)])
    changed = played != COAST
    assert 0.1 < changed.mean() < 0.6
    assert set(played[changed]) <= {LEFT, RIGHT, ACCELERATE}
    again = KeyNoise(0.2, 4, 7)
    np.testing.assert_array_equal(played, [again(COAST) for _ in range(2000)])
    with pytest.raises(ValueError, match="noise rate"):
        KeyNoise(1.0, 4, 0)


def test_diagnosis_measures_curvature_duty_and_runs():
    from chauffeurnet.baselines.carracing_diagnose import duty_toward, run_lengths, steer_sign
    from chauffeurnet.baselines.carracing_expert import signed_curvature_inv_m

    angle = np.linspace(0.0, 2 * np.pi, 200, endpoint=False)
    circle_m = 50.0 * np.stack([np.cos(angle), np.sin(angle)], axis=1)  # counter-clockwise
    np.testing.assert_allclose(signed_curvature_inv_m(circle_m, 5), 1 / 50.0, rtol=1e-3)
    np.testing.assert_allclose(signed_curvature_inv_m(circle_m[::-1], 5), -1 / 50.0, rtol=1e-3)
    labels = np.array([LEFT, LEFT, ACCELERATE, RIGHT_BRAKE, LEFT_BRAKE, LEFT, LEFT, COAST])
    np.testing.assert_array_equal(steer_sign(labels), [1, 1, 0, -1, 1, 1, 1, 0])
    np.testing.assert_array_equal(run_lengths(steer_sign(labels) > 0), [2, 3])
    # In a left bend only the left keys count toward it; the window is centred.
    duty = duty_toward(np.array([LEFT] * 100), np.ones(100))
    assert duty[50] == pytest.approx(1.0) and duty[0] < 1.0
    assert duty_toward(np.array([RIGHT] * 100), np.ones(100)).max() == 0.0



def test_speed_profile_averages_per_tile_and_fills_the_loop():
    from chauffeurnet.baselines.carracing_speed_blind import speed_profile_by_tile

    tiles = np.array([0, 0, 1, 4, 4])
    speeds = np.array([10.0, 20.0, 30.0, 50.0, 70.0])
    # Tiles 2 and 3 lie between 30 and 60; tile 5 between 60 and tile 0's 15 (the loop closes).
    np.testing.assert_allclose(speed_profile_by_tile(tiles, speeds, 6),
                               [15.0, 30.0, 40.0, 50.0, 60.0, 37.5])
    with pytest.raises(ValueError, match="non-empty"):
        speed_profile_by_tile(np.array([], dtype=int), np.array([]), 6)


def test_assumed_speed_drives_the_pedals_not_the_speedometer():
    from chauffeurnet.baselines.carracing_expert import TrackExpert

    angle = np.linspace(0.0, 2 * np.pi, 200, endpoint=False)
    track = [(a, a, 60.0 * np.cos(a), 60.0 * np.sin(a)) for a in angle]  # radius 60 m, left
    expert = TrackExpert()
    expert.reset(track)
    pos, heading = np.array([60.0, 0.0]), 0.0  # on the line, facing up (counter-clockwise)
    vel = np.array([0.0, 30.0])
    measured = expert.act(pos, heading, vel, 0.5)
    assert measured == expert.act(pos, heading, vel, 0.5, assumed_speed_mps=30.0)
    # Believing it is far too fast for a 60 m bend, the same car brakes; believing it stands
    # still, it does not.
    assert expert.act(pos, heading, vel, 0.5, assumed_speed_mps=300.0) in BRAKING_CLASSES
    assert expert.act(pos, heading, vel, 0.5, assumed_speed_mps=0.0) not in BRAKING_CLASSES
    assert expert.tile_index == 0


@pytest.mark.slow
def test_speed_blind_expert_drives_a_recorded_profile():
    pytest.importorskip("Box2D")
    from chauffeurnet.baselines.carracing_play import make_env, run_episode
    from chauffeurnet.baselines.carracing_speed_blind import (
        record_speed_profile,
        speed_blind_driver,
    )

    env = make_env(max_steps=200)
    expert_run, profile = record_speed_profile(env, seed=3)
    blind = run_episode(env, speed_blind_driver(profile), seed=3)
    stopped = run_episode(env, speed_blind_driver(np.full_like(profile, 500.0)), seed=3)
    env.close()
    assert profile.shape == (expert_run.tiles_total,) and profile.max() > 20.0
    assert blind.tiles_visited >= 0.8 * expert_run.tiles_visited
    # A driver that believes it is always far too fast brakes throughout and gets nowhere.
    assert stopped.tiles_visited < 0.2 * expert_run.tiles_visited


def test_checkpoint_driver_preprocesses_as_the_clone_was_trained(tmp_path, monkeypatch):
    from chauffeurnet.baselines import carracing_play
    from chauffeurnet.baselines.trainer import save_checkpoint

    seen = []
    real = carracing_play.preprocess_frames
    monkeypatch.setattr(
        carracing_play, "preprocess_frames", lambda f, keep: seen.append(keep) or real(f, keep)
    )
    frame = np.zeros((96, 96, 3), dtype=np.uint8)
    for keep in (True, False):
        save_checkpoint(tmp_path / "c.pt", BCNet(), {"keep_status_bar": keep})
        label = carracing_play.checkpoint_driver(tmp_path / "c.pt")(None, frame)
        assert 0 <= label < NUM_CLASSES
    save_checkpoint(tmp_path / "old.pt", BCNet(), {})  # written before the experiment existed
    carracing_play.checkpoint_driver(tmp_path / "old.pt")(None, frame)
    assert seen == [True, False, False]
