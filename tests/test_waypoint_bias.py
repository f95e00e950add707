"""experiments/diagnostics/waypoint_bias.py: the signed errors per bend, the offset line, and a
measured run."""

from __future__ import annotations

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from chauffeurnet.training.loop import run_training
from experiments.diagnostics.waypoint_bias import mean_by_bend, measure, offset_calibration
from tests.helpers import driving_episode
from tests.test_train import CONF


def test_offset_calibration_finds_a_pull_towards_the_cell_centre():
    target = np.random.default_rng(0).uniform(0.0, 1.0, 5000)
    predicted = 0.5 + 0.6 * (target - 0.5)  # 40 % of the way to the centre
    slope, intercept, per_fifth = offset_calibration(predicted, target)
    assert slope == pytest.approx(0.6) and intercept == pytest.approx(0.2)
    # the error is 0.2 - 0.4 t: about +0.16 in the first fifth, -0.16 in the last
    np.testing.assert_allclose(per_fifth, [0.16, 0.08, 0.0, -0.08, -0.16], atol=0.01)


def test_errors_are_averaged_by_the_way_the_expert_path_bends():
    steps = np.arange(1, 11, dtype=float)
    straight = np.stack([steps * 3, np.zeros(10)], 1)
    left = np.stack([steps * 3, 0.03 * steps**2], 1)  # ends 3 m to the left
    targets = np.stack([straight, left, left])
    predicted = targets + np.array([[0.0, -0.1], [0.0, 0.2], [0.0, 0.4]])[:, None, :]
    errors = mean_by_bend(predicted - targets, targets)
    assert set(errors) == {"straight", "left"}
    np.testing.assert_allclose(errors["straight"][:, 1], -0.1)
    np.testing.assert_allclose(errors["left"][:, 1], 0.3)
    np.testing.assert_allclose(errors["left"][:, 0], 0.0)


def test_measure_reports_a_trained_checkpoint_and_names_a_missing_scenario(tmp_path):
    data = tmp_path / "episodes"
    data.mkdir()
    for seed in range(4):
        driving_episode(frames=40, seed=seed).save(data / f"test_{seed:06d}.npz")
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        cfg = compose("train", overrides=[
            "raster=tiny", "model=tiny", f"data.dir={data}", f"out_dir={tmp_path / 'run'}",
            "data.workers=0", "data.val_fraction=0.25", "batch_size=4", "steps=2",
            "val_every=2", "val_batches=1", "progress=false", "threads=1"])
    run_training(cfg)
    text = measure(str(tmp_path / "run" / "last.pt"), "val", ["test"], samples=8,
                   min_speed_mps=5.0)
    assert "8 clean val samples of test" in text
    assert "straight n=   8" in text  # the ego drives straight east
    assert "column (across)" in text and "row (along)" in text
    assert len([line for line in text.splitlines() if line.strip().startswith("h:")]) == 1
    assert "lateral correction" not in text
    perturbed = measure(str(tmp_path / "run" / "last.pt"), "val", ["test"], samples=8,
                        min_speed_mps=5.0, small_perturbations=True)
    assert "8 small-perturbed val samples of test" in perturbed  # every sample: small draws pass
    slopes = next(line for line in perturbed.splitlines() if line.startswith("lateral correction"))
    assert len(slopes.split(": ")[-1].split()) == 10  # one slope per waypoint
    with pytest.raises(ValueError, match="no val episodes of scenarios"):
        measure(str(tmp_path / "run" / "last.pt"), "val", ["nudge"], 8, 5.0)
