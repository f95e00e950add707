"""Where things land: positions, sides, headings, sizes, sub-pixel shifts, rotation, clipping."""

from __future__ import annotations

import numpy as np
import pytest

from rasterizer import RasterConfig, Rasterizer, world_to_pixel_matrix
from rasterizer.frame import transform_points
from tests.raster_scenes import box_history, empty_map, highway_map, scene

# Within half a pixel: a box of whole pixels centred on a pixel centre is off by exactly 0.5.
HALF_PX = 0.5 + 1e-9
PAPER = RasterConfig.paper()
CPU = RasterConfig.cpu()


def centroid_px(mask: np.ndarray) -> np.ndarray:
    """(column, row) of a mask's centre of mass, continuous pixels (centres at +0.5)."""
    rows, cols = np.nonzero(mask)
    return np.array([cols.mean() + 0.5, rows.mean() + 0.5])


def long_axis_rad(mask: np.ndarray) -> float:
    """Direction of a blob's long axis in the (column, row) plane, in [0, pi)."""
    rows, cols = np.nonzero(mask)
    cov = np.cov(np.stack([cols, rows]))
    values, vectors = np.linalg.eigh(cov)
    v = vectors[:, np.argmax(values)]
    return float(np.arctan2(v[1], v[0]) % np.pi)


def objects_now(r: Rasterizer, image: np.ndarray) -> np.ndarray:
    return image[r.channel_index("objects_t-0.0")]


def ego_px(config: RasterConfig) -> np.ndarray:
    return np.array(config.ego_pixel, np.float64) + 0.5


@pytest.mark.parametrize("config", [PAPER, CPU])
def test_object_ahead_and_to_the_left(config: RasterConfig) -> None:
    r = Rasterizer(config)
    phi = config.pixel_size_m
    ahead = r.render(scene(empty_map(), agents=box_history((10.0, 0.0, 0.0, 4.0, 2.0))))
    left = r.render(scene(empty_map(), agents=box_history((0.0, 4.0, 0.0, 4.0, 2.0))))
    expected_ahead = ego_px(config) + np.array([0, -10 / phi])
    expected_left = ego_px(config) + np.array([-4 / phi, 0])
    assert np.abs(centroid_px(objects_now(r, ahead)) - expected_ahead).max() <= HALF_PX
    assert np.abs(centroid_px(objects_now(r, left)) - expected_left).max() <= HALF_PX


def test_ego_heading_defines_forward() -> None:
    """With the ego facing north-east, an object 10 m along that heading is straight up."""
    r = Rasterizer(PAPER)
    h = np.deg2rad(45.0)
    agents = box_history((7.0 + 10 * np.cos(h), -3.0 + 10 * np.sin(h), h, 4.0, 2.0))
    image = r.render(scene(empty_map(), (7.0, -3.0, h), agents=agents))
    error_px = centroid_px(objects_now(r, image)) - (ego_px(PAPER) + np.array([0, -50]))
    assert np.abs(error_px).max() <= HALF_PX
    # the object points the same way as the ego: its long axis is vertical on screen
    assert abs(long_axis_rad(objects_now(r, image)) - np.pi / 2) < np.deg2rad(2)


@pytest.mark.parametrize("heading_deg", [0.0, 30.0, 90.0, 135.0])
def test_box_heading_and_size(heading_deg: float) -> None:
    """A 6 m x 2 m box turned by h (counter-clockwise, seen from above) on screen."""
    r = Rasterizer(PAPER)
    h = np.deg2rad(heading_deg)
    areas_px = []
    for offset_m in np.linspace(0.0, 0.2, 5, endpoint=False):
        agents = box_history((20.0 + offset_m, 0.7 * offset_m, h, 6.0, 2.0))
        mask = objects_now(r, r.render(scene(empty_map(), agents=agents)))
        # heading h points along agent (cos h, sin h), on screen (col, row) = (-sin h, -cos h)
        expected = np.arctan2(-np.cos(h), -np.sin(h)) % np.pi
        diff = abs(long_axis_rad(mask) - expected)
        assert min(diff, np.pi - diff) < np.deg2rad(2)
        areas_px.append(mask.astype(bool).sum())
    area_px = 6.0 * 2.0 / PAPER.pixel_size_m**2
    assert abs(np.mean(areas_px) - area_px) / area_px < 0.04


@pytest.mark.parametrize("heading", [0.0, 0.4, 1.0])
def test_sub_pixel_positions_are_honoured(heading: float) -> None:
    r = Rasterizer(CPU)
    errors = []
    for shift_px in np.linspace(0.0, 1.0, 11):
        x_m = 10.0 + shift_px * CPU.pixel_size_m
        image = r.render(scene(empty_map(), agents=box_history((x_m, 1.3, heading, 4.5, 2.0))))
        analytic = transform_points(world_to_pixel_matrix(CPU, np.zeros(3)), [x_m, 1.3])
        errors.append(np.abs(centroid_px(objects_now(r, image)) - analytic).max())
    # tighter than half a pixel: snapping boxes to whole pixels would reach 0.5
    assert max(errors) < 0.35


def test_rotation_turns_the_picture_counter_clockwise() -> None:
    """+90 deg: what is 10 m ahead appears 10 m to the left (smaller column), same row."""
    r = Rasterizer(PAPER)
    s = scene(empty_map(), agents=box_history((10.0, 0.0, 0.0, 4.0, 2.0)))
    image = r.render(s, rotation_rad=np.pi / 2)
    error_px = centroid_px(objects_now(r, image)) - (ego_px(PAPER) + np.array([-50, 0]))
    assert np.abs(error_px).max() <= HALF_PX
    small = r.render(s, rotation_rad=np.deg2rad(25))
    c = centroid_px(objects_now(r, small)) - ego_px(PAPER)
    assert np.rad2deg(np.arctan2(-c[0], -c[1])) == pytest.approx(25, abs=1)


def test_past_poses_are_points() -> None:
    r = Rasterizer(PAPER)
    past = np.array([[-8.0, 0.0, 0.0], [-4.0, 2.0, 0.0], [0.0, 0.0, 0.0]])
    image = r.render(scene(empty_map(), past_poses=past))[r.channel_index("past_poses")]
    u0, v0 = PAPER.ego_pixel
    assert image[v0 + 40, u0] == 255 and image[v0 + 20, u0 - 10] == 255 and image[v0, u0] == 255
    assert (image > 0).sum() == 3


def test_only_t_pose_of_past_poses_is_drawn() -> None:
    r = Rasterizer(PAPER)
    n = PAPER.pose_steps + 11  # 1.5 px apart, all in view
    past = np.stack([np.linspace(-0.3 * (n - 1), 0, n), np.zeros(n), np.zeros(n)], 1)
    image = r.render(scene(empty_map(), past_poses=past))[r.channel_index("past_poses")]
    assert (image > 0).sum() == PAPER.pose_steps + 1


def test_clipping_and_far_away_things() -> None:
    r = Rasterizer(CPU)
    agents = box_history((0.0, 40.5, 0.0, 6.0, 3.0), (5000.0, -3000.0, 1.0, 4.0, 2.0),
                         (-16.0, 0.0, 0.3, 4.5, 2.0))
    image = r.render(scene(highway_map(), agents=agents))
    objects = objects_now(r, image)
    u0, v0 = CPU.ego_pixel
    # the box straddling the left edge is cut there; the one 16 m behind half shows at the bottom
    assert objects[v0, 0] == 255 and objects[v0 - 5 : v0 + 5, 1:3].sum() > 0
    assert objects[-1, u0] == 255
    far = scene(highway_map("far"), ego_pose=(1e5, 1e5, 2.0))
    assert not r.render(far)[:3].any()


def test_empty_scene_renders() -> None:
    r = Rasterizer(CPU)
    s = scene(empty_map())
    s.agents, s.agents_valid = np.zeros((1, 0, 5)), np.zeros((1, 0), bool)
    s.light_states = np.zeros((1, 0), np.uint8)
    image = r.render(s)
    assert image.shape == (r.num_channels, 200, 200) and image.dtype == np.uint8
    nonzero = {name for name, c in zip(r.channel_names, image, strict=True) if c.any()}
    assert nonzero == {"agent_box", "past_poses"}


def test_nan_and_inf_name_the_object() -> None:
    r = Rasterizer(CPU)
    agents = box_history((10.0, 0.0, 0.0, 4.0, 2.0), (20.0, 0.0, 0.0, 4.0, 2.0),
                         (30.0, 0.0, 0.0, 4.0, 2.0), (40.0, 0.0, 0.0, 4.0, 2.0))
    s = scene(empty_map(), agents=agents)
    s.agents[2, 3, 1] = np.inf
    with pytest.raises(ValueError, match="agent slot 3 at history step 2"):
        r.render(s)
    s.agents_valid[2, 3] = False  # an empty slot may hold anything
    r.render(s)
    with pytest.raises(ValueError, match="ego pose"):
        r.render(scene(empty_map(), ego_pose=(np.nan, 0.0, 0.0)))
    with pytest.raises(ValueError, match="route point 1"):
        r.render(scene(empty_map(), route_m=np.array([[0.0, 0.0], [np.nan, 1.0]])))
    bad = highway_map("bad")
    bad.lanes[0].left_boundary_m[1, 0] = np.nan
    with pytest.raises(ValueError, match="lane 'a->b:0'"):
        r.render(scene(bad))
    with pytest.raises(ValueError, match="past pose 0"):
        r.render(scene(empty_map(), past_poses=np.array([[np.inf, 0, 0], [0, 0, 0.0]])))


def test_route_off_screen_stretches_are_dropped_not_lost() -> None:
    """A route that leaves the view and comes back is drawn in both visible stretches."""
    r = Rasterizer(PAPER)
    route = np.array([[-500.0, 0.0], [0.0, 0.0], [10.0, 0.0], [10.0, 500.0], [20.0, 500.0],
                      [20.0, 0.0], [30.0, 0.0]])
    image = r.render(scene(empty_map(), route_m=route))[r.channel_index("route")]
    u0, v0 = PAPER.ego_pixel
    assert image[v0, u0] == 255 and image[v0 - 125, u0] == 255  # 0..10 m and 20..30 m
    assert image[v0 - 75, u0] == 0  # 15 m ahead: the route is away north
    assert image[v0 - 50, u0 - 150] == 255  # the leg going north at x = 10 m
    assert image[v0 + 60, u0] == 255  # behind the ego, from the far-away first point
