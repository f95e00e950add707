from __future__ import annotations

import numpy as np
import pytest
import torch

from chauffeurnet.data.dataset import EpisodeDataset, SampleConfig, split_episodes
from rasterizer.frame import RasterConfig
from tests.helpers import driving_episode


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ds")
    out = []
    for seed in range(3):
        out.append(driving_episode(frames=40, seed=seed).save(folder / f"e_{seed}.npz"))
    return out


def test_samples_have_a_full_future_and_the_contract_shapes(files):
    raster = RasterConfig.tiny()
    ds = EpisodeDataset(files, raster, SampleConfig(past_dropout_prob=0.0))
    assert len(ds) == 3 * (40 - 10)  # every frame with 10 future steps, none standing
    sample = ds[0]
    assert sample["inputs"].shape == (17, 64, 64) and sample["inputs"].dtype == torch.uint8
    assert sample["ego_boxes"].shape == (10, 16, 16)
    assert sample["waypoints_px"].shape == (10, 2) and bool(sample["valid"].all())


def test_same_key_same_sample_other_epoch_other_augmentation(files):
    cfg = SampleConfig(perturb_prob=0.5, rotation_max_deg=25.0)
    a = EpisodeDataset(files, RasterConfig.tiny(), cfg, seed=3)
    b = EpisodeDataset(files, RasterConfig.tiny(), cfg, seed=3)
    for key in (0, 17, 45):
        torch.testing.assert_close(a[key]["inputs"], b[key]["inputs"])
    n = len(a)
    assert not torch.equal(a[5]["waypoints_px"], a[5 + n]["waypoints_px"])  # epoch 1


def test_past_motion_dropout_and_perturbation_rates(files):
    cfg = SampleConfig(perturb_prob=0.5, past_dropout_prob=0.5, rotation_max_deg=0.0)
    ds = EpisodeDataset(files, RasterConfig.tiny(), cfg, seed=0)
    poses = ds.rasterizer.channel_index("past_poses")
    dropped, perturbed = [], []
    for key in range(len(ds)):
        s = ds[key]
        dropped.append(int((s["inputs"][poses] > 0).sum()) <= 4)  # the current pose only
        perturbed.append(bool(s["perturbed"]))
        expected_weight = 0.1 if s["perturbed"] else 1.0
        assert float(s["imitation_weight"]) == pytest.approx(expected_weight)
    assert 0.35 < np.mean(dropped) < 0.65
    assert 0.35 < np.mean(perturbed) < 0.65


def test_standing_frames_are_thinned(tmp_path):
    episode = driving_episode(frames=40)
    episode._ego[:40, 3] = 0.0
    episode._ego[:40, 0] = 5.0  # parked for the whole log
    path = episode.save(tmp_path / "standing.npz")
    raster = RasterConfig.tiny()
    kept = EpisodeDataset([path], raster, SampleConfig(stationary_keep_fraction=0.1))
    everything = EpisodeDataset([path], raster, SampleConfig(stationary_keep_fraction=1))
    assert len(everything) == 30 and len(kept) < 10


def test_split_is_by_episode_and_reproducible(files):
    train, val = split_episodes(files * 4, 0.25, seed=1)
    assert split_episodes(files * 4, 0.25, seed=1) == (train, val)
    assert len(val) == 3 and len(train) == 9
    with pytest.raises(ValueError, match="val_fraction"):
        split_episodes(files, 1.0, 0)


def test_with_sample_shares_the_samples_and_changes_only_augmentation(files):
    clean = EpisodeDataset(files, RasterConfig.tiny(), SampleConfig(past_dropout_prob=0.0))
    perturbed = clean.with_sample(SampleConfig(perturb_prob=1.0, past_dropout_prob=0.0))
    np.testing.assert_array_equal(clean.index, perturbed.index)
    assert bool(perturbed[3]["perturbed"]) and not bool(clean[3]["perturbed"])
    with pytest.raises(ValueError, match="stationary"):
        clean.with_sample(SampleConfig(stationary_keep_fraction=0.5))


def test_a_batch_holds_every_loss_target_by_its_field_name(files):
    from torch.utils.data import default_collate

    from chauffeurnet.losses import Targets

    ds = EpisodeDataset(files, RasterConfig.tiny(), SampleConfig(past_dropout_prob=0.0))
    batch = default_collate([ds[0], ds[1]])
    targets = Targets.from_batch(batch)
    assert targets.waypoints_px is batch["waypoints_px"] and targets.valid is batch["valid"]
    assert targets.ego_boxes.shape == (2, 10, 16, 16)
