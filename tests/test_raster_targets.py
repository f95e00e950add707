"""Training targets: waypoints, headings, speeds, boxes, masks, stride and the valid mask."""

from __future__ import annotations

import numpy as np
import pytest

from rasterizer import RasterConfig, Rasterizer
from tests.raster_scenes import highway_map, scene

PAPER = RasterConfig.paper()


def straight_future(steps: int, speed_mps: float = 10.0, heading: float = 0.0) -> np.ndarray:
    """[steps, 4] poses driving along ``heading`` from the origin, dt 0.2 s."""
    d = speed_mps * 0.2 * np.arange(1, steps + 1)
    return np.stack([d * np.cos(heading), d * np.sin(heading), np.full(steps, heading),
                     np.full(steps, speed_mps)], 1)


def cell_centroid(mask: np.ndarray) -> np.ndarray:
    rows, cols = np.nonzero(mask)
    return np.array([cols.mean() + 0.5, rows.mean() + 0.5])


@pytest.mark.parametrize("stride", [1, 2, 4])
def test_waypoints_boxes_and_stride(stride: int) -> None:
    config = RasterConfig((400, 400), 0.2, (200, 320), target_stride=stride)
    r = Rasterizer(config)
    t = r.render_targets(scene(highway_map(), future_poses=straight_future(10)))
    h, w = 400 // stride, 400 // stride
    assert t.ego_boxes.shape == (10, h, w) and t.object_boxes.shape == (10, h, w)
    assert t.road_mask.shape == (h, w) and t.geometry_mask.shape == (h, w)
    assert t.waypoints_px.dtype == np.float32 and t.ego_boxes.dtype == np.uint8
    # 2 m per step straight ahead: 10 px per step up from the ego pixel's centre
    k = np.arange(1, 11)
    np.testing.assert_allclose(t.waypoints_px[:, 0], 200.5, atol=1e-4)
    np.testing.assert_allclose(t.waypoints_px[:, 1], 320.5 - 10.0 * k, atol=1e-4)
    for step in range(10):
        # the box target at k sits on waypoint k, in target cells
        centre = cell_centroid(t.ego_boxes[step])
        assert np.abs(centre - t.waypoints_px[step] / stride).max() <= 0.5 + 1e-9
        cell = np.floor(t.waypoints_px[step] / stride).astype(int)
        assert t.ego_boxes[step, cell[1], cell[0]] == 1
        assert set(np.unique(t.ego_boxes[step])) == {0, 1}
    assert t.valid.all()
    np.testing.assert_allclose(t.speeds_mps, 10.0)
    np.testing.assert_allclose(t.headings_rad, 0.0, atol=1e-6)


def test_rotation_applies_to_targets_like_inputs() -> None:
    r = Rasterizer(PAPER)
    s = scene(highway_map(), future_poses=straight_future(10))
    t = r.render_targets(s, rotation_rad=np.pi / 2)
    # ahead turns into left: the waypoints run towards smaller columns on the ego's row
    np.testing.assert_allclose(t.waypoints_px[:, 1], 320.5, atol=1e-4)
    np.testing.assert_allclose(t.waypoints_px[:, 0], 200.5 - 10.0 * np.arange(1, 11), atol=1e-4)
    np.testing.assert_allclose(t.headings_rad, np.pi / 2, atol=1e-6)
    image = r.render(s, rotation_rad=np.pi / 2)
    road = image[r.channel_index("roadmap_b")][2::4, 2::4] > 0  # cell centres of the inputs
    assert (road == t.road_mask.astype(bool)).mean() > 0.97


def test_headings_are_relative_and_wrapped() -> None:
    r = Rasterizer(PAPER)
    ego_heading = np.deg2rad(170.0)
    future = straight_future(3, heading=np.deg2rad(-170.0))
    t = r.render_targets(scene(highway_map(), ego_pose=(0.0, 0.0, ego_heading),
                               future_poses=future))
    np.testing.assert_allclose(t.headings_rad[:3], np.deg2rad(20.0), atol=1e-5)


def test_short_future_is_marked_invalid() -> None:
    r = Rasterizer(PAPER)
    t = r.render_targets(scene(highway_map(), future_poses=straight_future(6)))
    assert t.valid.tolist() == [True] * 6 + [False] * 4
    assert not t.ego_boxes[6:].any() and t.ego_boxes[:6].any(axis=(1, 2)).all()
    assert not t.waypoints_px[6:].any()
    none = r.render_targets(scene(highway_map()))
    assert not none.valid.any() and not none.ego_boxes.any()
    assert none.geometry_mask.sum() > 0  # the box where the ego stands


def test_object_boxes_follow_future_agents() -> None:
    r = Rasterizer(PAPER)
    future_agents = np.full((10, 2, 5), np.nan)
    future_agents[:, 0] = [20.0, 4.0, 0.0, 4.0, 2.0]
    future_agents[:, 0, 0] += np.arange(10) * 2.0
    future_agents[3:, 1] = [-8.0, 0.0, 0.0, 4.0, 2.0]  # slot 1 appears at step 4
    t = r.render_targets(scene(highway_map(), future_poses=straight_future(10),
                               future_agents=future_agents))
    for k in range(10):
        centre = cell_centroid(t.object_boxes[k] & (np.arange(100)[:, None] < 70))
        expected = np.array([200.5 - 4.0 / 0.2, 320.5 - (20.0 + 2.0 * k) / 0.2]) / 4
        assert np.abs(centre - expected).max() <= 0.5 + 1e-9
        behind = t.object_boxes[k, 80:].any()
        assert behind == (k >= 3)


def test_geometry_mask_is_the_swept_ego_box_along_a_curve() -> None:
    r = Rasterizer(PAPER)
    # a left turn: heading grows 3 deg per step at 10 m/s
    poses, x, y, heading = [], 0.0, 0.0, 0.0
    for _ in range(10):
        heading += np.deg2rad(3.0)
        x, y = x + 2.0 * np.cos(heading), y + 2.0 * np.sin(heading)
        poses.append((x, y, heading, 10.0))
    t = r.render_targets(scene(highway_map(), future_poses=np.array(poses)))
    # every future box target lies inside the corridor
    assert not (t.ego_boxes.astype(bool) & ~t.geometry_mask.astype(bool)[None]).any()
    # the corridor is about as wide as the ego: 2 m = 2.5 cells, nothing 3 m to the side
    cell = np.floor(t.waypoints_px[4] / 4).astype(int)
    assert t.geometry_mask[cell[1], cell[0]] == 1
    assert t.geometry_mask[cell[1], cell[0] + 4] == 0 and t.geometry_mask[cell[1], cell[0] - 4] == 0
    # (path + one ego length) x width, plus the half cell OpenCV adds around any filled outline
    area_cells = (20.0 + 4.5) * 2.0 / 0.8**2
    assert area_cells < t.geometry_mask.sum() < 1.6 * area_cells


def test_future_nan_raises() -> None:
    r = Rasterizer(PAPER)
    future = straight_future(10)
    future[4, 1] = np.nan
    with pytest.raises(ValueError, match="future pose at step 5"):
        r.render_targets(scene(highway_map(), future_poses=future))
