from __future__ import annotations

import numpy as np
import pytest

from chauffeurnet.data.perturb import (
    PerturbationConfig,
    curvature_per_m,
    drop_past_motion,
    fit_trajectory,
    perturb_scene,
)
from tests.helpers import driving_episode


@pytest.fixture(scope="module")
def scene():
    return driving_episode(80).scene(50)


def _perturbed(scene, seeds=range(40), config=None):
    config = config or PerturbationConfig()
    out = [perturb_scene(scene, np.random.default_rng(s), config) for s in seeds]
    return [r.scene for r in out if r.perturbed]


def test_end_points_stay_and_the_present_moves(scene):
    for p in _perturbed(scene):
        np.testing.assert_allclose(p.past_poses[0, :2], scene.past_poses[0, :2], atol=1e-9)
        np.testing.assert_allclose(p.future_poses[-1, :3], scene.future_poses[-1, :3], atol=1e-9)
        np.testing.assert_allclose(p.past_poses[-1], p.ego_pose)
        offset = p.ego_pose[:2] - scene.ego_pose[:2]
        assert np.all(np.abs(offset) <= 0.5 + 1e-9)
        assert abs(p.ego_pose[2] - scene.ego_pose[2]) <= np.pi / 3 + 1e-9
    assert len({round(p.ego_pose[2], 6) for p in _perturbed(scene)}) > 30


def test_curvature_stays_under_the_threshold(scene):
    config = PerturbationConfig(max_curvature_per_m=0.05)
    kept = 0
    for seed in range(40):
        result = perturb_scene(scene, np.random.default_rng(seed), config)
        if not result.perturbed:
            assert result.scene is scene and result.attempts == config.attempts
            continue
        kept += 1
        spline, past_t, future_t = fit_trajectory(scene, result.scene.ego_pose, config.rejoin_s)
        t = np.linspace(past_t[0], future_t[4], 500)  # the fit ends at the rejoin, 1 s ahead
        assert np.abs(curvature_per_m(spline, t)).max() <= 0.05 * 1.02
    assert 0 < kept < 40  # a strict threshold rejects some draws and keeps others


def test_headings_are_tangent_to_the_path(scene):
    for p in _perturbed(scene, range(10)):
        xy = np.concatenate([p.past_poses[-1:, :2], p.future_poses[:, :2]])
        chord = np.diff(xy, axis=0)
        chord_heading = np.arctan2(chord[:, 1], chord[:, 0])
        mid_heading = (p.future_poses[:, 2] + np.concatenate([[p.ego_pose[2]],
                                                               p.future_poses[:-1, 2]])) / 2
        assert np.abs(chord_heading - mid_heading).max() < 0.05


def test_speeds_follow_the_curve(scene):
    for p in _perturbed(scene, range(10)):
        xy = np.concatenate([p.past_poses[-1:, :2], p.future_poses[:, :2]])
        step_speed = np.linalg.norm(np.diff(xy, axis=0), axis=1) / scene.dt_s
        mean_speed = (p.future_poses[:, 3] + np.concatenate([[scene.ego_speed_mps],
                                                             p.future_poses[:-1, 3]])) / 2
        np.testing.assert_allclose(step_speed, mean_speed, rtol=0.05)


def test_standing_scene_is_not_perturbed(scene):
    from dataclasses import replace

    standing = replace(scene, ego_speed_mps=0.0)
    result = perturb_scene(standing, np.random.default_rng(0))
    assert not result.perturbed and result.scene is standing


def test_same_seed_same_perturbation(scene):
    a = perturb_scene(scene, np.random.default_rng(5)).scene
    b = perturb_scene(scene, np.random.default_rng(5)).scene
    np.testing.assert_array_equal(a.future_poses, b.future_poses)


def test_past_motion_dropout_keeps_only_the_present(scene):
    dropped = drop_past_motion(scene)
    assert dropped.past_poses.shape == (1, 3)
    np.testing.assert_array_equal(dropped.past_poses[0], scene.ego_pose)
    assert scene.past_poses.shape == (41, 3)  # the original is untouched


def test_an_early_rejoin_keeps_the_logged_future_from_the_rejoin_on(scene):
    config = PerturbationConfig(rejoin_s=1.0)  # 5 steps of 0.2 s: index 4 is on the log
    perturbed = _perturbed(scene, config=config)
    assert len(perturbed) > 30
    for p in perturbed:
        np.testing.assert_array_equal(p.future_poses[4:], scene.future_poses[4:])
        assert not np.allclose(p.future_poses[:4, :2], scene.future_poses[:4, :2])
        np.testing.assert_allclose(p.past_poses[-1], p.ego_pose)


def test_an_early_rejoin_returns_faster_than_the_whole_horizon_fit(scene):
    """The same jitter (same seed): the early rejoin is closer to the log at every step before
    the rejoin, which is what the option is for."""
    compared = 0
    for seed in range(10):
        late = perturb_scene(scene, np.random.default_rng(seed),
                             PerturbationConfig(rejoin_s=None)).scene
        early = perturb_scene(scene, np.random.default_rng(seed)).scene  # the default: 1 s
        if not np.allclose(late.ego_pose, early.ego_pose):  # a redraw: not the same jitter
            continue
        gap_late = np.linalg.norm(late.future_poses[:4, :2] - scene.future_poses[:4, :2], axis=1)
        gap_early = np.linalg.norm(early.future_poses[:4, :2] - scene.future_poses[:4, :2],
                                   axis=1)
        compared += 1
        assert np.all(gap_early[1:] < gap_late[1:])
    assert compared >= 5  # most seeds draw the same jitter for both fits


def test_rejoin_must_be_positive():
    with pytest.raises(ValueError, match="rejoin_s"):
        PerturbationConfig(rejoin_s=0.0)


def test_small_draws_stay_in_the_small_range(scene):
    """small_share=1: every draw a lateral offset alone, within the small heading range."""
    config = PerturbationConfig(small_share=1.0, small_max_lateral_m=1.0,
                                small_max_heading_rad=np.deg2rad(5.0))
    perturbed = _perturbed(scene, config=config)
    assert len(perturbed) == 40  # small draws are gentle: none is rejected
    heading = scene.ego_pose[2]
    along = np.array([np.cos(heading), np.sin(heading)])
    for p in perturbed:
        offset = p.ego_pose[:2] - scene.ego_pose[:2]
        assert abs(offset @ along) < 1e-9
        assert np.linalg.norm(offset) <= 1.0 + 1e-9
        assert abs(p.ego_pose[2] - heading) <= np.deg2rad(5.0) + 1e-9
    assert max(np.linalg.norm(p.ego_pose[:2] - scene.ego_pose[:2]) for p in perturbed) > 0.5


def test_a_small_share_mixes_both_ranges(scene):
    config = PerturbationConfig(small_share=0.5)
    turns = [abs(p.ego_pose[2] - scene.ego_pose[2]) for p in _perturbed(scene, range(200), config)]
    small = sum(t <= np.deg2rad(5.0) for t in turns)
    assert 0.35 * len(turns) < small < 0.75 * len(turns)  # the paper's range: ~8 % under 5 deg


def test_small_share_must_be_a_share():
    with pytest.raises(ValueError, match="small_share"):
        PerturbationConfig(small_share=1.5)
