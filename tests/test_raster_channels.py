"""Every channel: what it holds, at which gray level; and the tile cache against the reference."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from rasterizer import LightState, RasterConfig, Rasterizer
from rasterizer.map_layers import SPEED_FULL_SCALE_MPS, speed_level
from rasterizer.reference import ReferenceRasterizer
from tests.raster_scenes import box_history, curved_map, highway_map, scene

PAPER = RasterConfig.paper()


def full_scene(**kwargs):
    past = np.stack([np.linspace(-20.0, 0.0, 41), np.zeros(41), np.zeros(41)], 1)
    agents = box_history((12.0, 4.0, 0.0, 4.5, 2.0), (-10.0, 8.0, 0.1, 12.0, 2.5))
    route = np.array([[-100.0, 0.0], [40.0, 0.0], [60.0, 4.0], [150.0, 4.0]])
    return scene(highway_map(), agents=agents, past_poses=past, route_m=route, **kwargs)


def test_names_indices_and_shape() -> None:
    r = Rasterizer(PAPER)
    assert r.channel_names == [
        "roadmap_r", "roadmap_g", "roadmap_b",
        "lights_t-0.8", "lights_t-0.6", "lights_t-0.4", "lights_t-0.2", "lights_t-0.0",
        "speed_limit", "route", "agent_box",
        "objects_t-0.8", "objects_t-0.6", "objects_t-0.4", "objects_t-0.2", "objects_t-0.0",
        "past_poses",
    ]
    image = r.render(full_scene())
    assert image.shape == (len(r.channel_names), 400, 400) and image.dtype == np.uint8
    assert r.channel_index("past_poses") == 16
    with pytest.raises(KeyError):
        r.channel_index("lidar")


def test_every_channel_is_drawn() -> None:
    r = Rasterizer(RasterConfig.cpu())
    image = r.render(full_scene())
    empty = [name for name, c in zip(r.channel_names, image, strict=True) if not c.any()]
    assert empty == []


def test_roadmap_levels() -> None:
    """Lanes at y = 0, 4, 8 m: solid outer edges at y = -2 and 10, dashed between, stop at 30 m."""
    r = Rasterizer(PAPER)
    image = r.render(full_scene())
    u0, v0 = PAPER.ego_pixel
    row = v0 - 100  # 20 m ahead, across the road
    boundaries = image[0, row]

    def column(y_m: float) -> int:
        return int(u0 - y_m / PAPER.pixel_size_m)

    assert boundaries[column(-2.0) - 1 : column(-2.0) + 2].max() == 255  # solid right edge
    assert boundaries[column(10.0) - 1 : column(10.0) + 2].max() == 255  # solid left edge
    assert boundaries[column(2.0) - 1 : column(2.0) + 2].max() == 128  # dashed
    assert boundaries[column(6.0) - 1 : column(6.0) + 2].max() == 128
    assert boundaries[column(1.0)] == 0  # inside a lane
    centre = image[1, row]
    assert centre[column(0.0) - 1 : column(0.0) + 2].max() == 128
    assert centre[column(4.0) - 1 : column(4.0) + 2].max() == 128
    stop_row = v0 - int(30 / PAPER.pixel_size_m)
    assert image[1, stop_row - 1 : stop_row + 2, column(1.0)].max() == 255
    drivable = image[2, row]
    assert drivable[column(-1.9)] == 255 and drivable[column(9.9)] == 255
    assert drivable[column(-3.0)] == 0 and drivable[column(11.0)] == 0


def test_speed_limit_scale() -> None:
    r = Rasterizer(PAPER)
    image = r.render(full_scene())[r.channel_index("speed_limit")]
    u0, v0 = PAPER.ego_pixel
    # lanes 0, 1, 2 have 20, 25, 30 m/s
    for k, limit in enumerate((20.0, 25.0, 30.0)):
        level = round(255 * limit / SPEED_FULL_SCALE_MPS)
        assert image[v0 - 50, u0 - int(4.0 * k / PAPER.pixel_size_m)] == level
    assert speed_level(np.nan) == 0 and speed_level(100.0) == 255


def test_light_levels_follow_the_state_history() -> None:
    r = Rasterizer(PAPER)
    states = np.array([[LightState.GREEN], [LightState.YELLOW], [LightState.RED],
                       [LightState.UNKNOWN], [LightState.RED]], np.uint8)
    image = r.render(full_scene(light_states=states))
    u0, v0 = PAPER.ego_pixel
    levels = [int(image[r.channel_index(f"lights_t-{age}"), v0 - 50, u0])
              for age in ("0.8", "0.6", "0.4", "0.2", "0.0")]
    assert levels == [85, 170, 255, 85, 255]
    # only the controlled lane (lane 0) is drawn
    assert image[r.channel_index("lights_t-0.0"), v0 - 50, u0 - 20] == 0
    # a shorter history: the missing older frames are UNKNOWN (darkest)
    short = r.render(full_scene(light_states=states[-2:]))
    levels = [int(short[k, v0 - 50, u0]) for k in range(3, 8)]
    assert levels == [85, 85, 85, 85, 255]


def test_objects_per_history_step_skip_empty_slots() -> None:
    r = Rasterizer(PAPER)
    agents = box_history((12.0, 0.0, 0.0, 4.0, 2.0))
    agents[:, 0, 0] += np.arange(5) * 2.0  # moves 2 m per step
    agents[1, 0, 0] = np.nan  # slot empty at step 1
    image = r.render(scene(highway_map(), agents=agents))
    u0, v0 = PAPER.ego_pixel
    for t, age in enumerate(("0.8", "0.6", "0.4", "0.2", "0.0")):
        frame = image[r.channel_index(f"objects_t-{age}")]
        if t == 1:
            assert not frame.any()
        else:
            rows = np.nonzero(frame[:, u0])[0]
            assert abs((rows.mean() + 0.5) - (v0 + 0.5 - (12.0 + 2.0 * t) / 0.2)) <= 0.5


def test_route_and_agent_box() -> None:
    r = Rasterizer(PAPER)
    image = r.render(full_scene())
    u0, v0 = PAPER.ego_pixel
    route = image[r.channel_index("route")]
    assert route[v0 - 100, u0] == 255 and route[v0 - 100, u0 - 30] == 0
    box = image[r.channel_index("agent_box")]
    # exactly the pixels whose centres lie in the 4.5 m x 2 m box (rows 309.25..331.75 etc.)
    rows, cols = np.mgrid[0:400, 0:400] + 0.5
    top, bottom = v0 + 0.5 - 2.25 / 0.2, v0 + 0.5 + 2.25 / 0.2
    left, right = u0 + 0.5 - 1.0 / 0.2, u0 + 0.5 + 1.0 / 0.2
    inside = (rows >= top) & (rows < bottom) & (cols >= left) & (cols < right)
    np.testing.assert_array_equal(box > 0, inside)


def test_out_buffer_is_reused_and_cleared() -> None:
    r = Rasterizer(RasterConfig.cpu())
    out = np.full((r.num_channels, 200, 200), 7, np.uint8)
    result = r.render(full_scene(), out=out)
    assert result is out
    np.testing.assert_array_equal(out, r.render(full_scene()))
    with pytest.raises(ValueError, match="out must be"):
        r.render(full_scene(), out=np.zeros((3, 200, 200), np.uint8))


@pytest.mark.parametrize("config", [RasterConfig.paper(), RasterConfig.cpu()])
@pytest.mark.parametrize("rotation_deg", [0.0, 17.0, -25.0])
def test_tile_cache_matches_the_reference_on_curved_lanes(
    config: RasterConfig, rotation_deg: float
) -> None:
    """Warped tiles agree with drawing in the view: under 2% of pixels differ, all at edges.

    Nearest-neighbour resampling moves an edge by up to about 1.5 px (the sample point is up to
    0.7 px from the pixel centre), hence the 5 x 5 neighbourhood. Small tiles force many seams
    through the view.
    """
    cached = Rasterizer(config, tile_px=64)
    reference = ReferenceRasterizer(config)
    ego = (12.0, 1.5, 0.25)  # on the arc, turned, off the pixel grid; the light lane behind
    s = scene(curved_map(), ego_pose=ego, agents=box_history((40.0, 12.0, 0.8, 4.5, 2.0)),
              light_states=np.full((5, 1), LightState.YELLOW, np.uint8),
              route_m=np.array([[0.0, 0.0], [30.0, 5.0], [45.0, 14.0]]))
    rotation = np.deg2rad(rotation_deg)
    a, b = cached.render(s, rotation), reference.render(s, rotation)
    kernel = np.ones((5, 5), np.uint8)
    for name, x, y in zip(cached.channel_names, a, b, strict=True):
        differ = x != y
        assert differ.mean() < 0.02, name
        # every disagreement is near a pixel of the same value in the other picture (or so
        # close to the border that that pixel may lie outside it)
        near_y = cv2.dilate(y, kernel) >= x
        near_x = cv2.dilate(x, kernel) >= y
        inner = np.zeros_like(differ)
        inner[2:-2, 2:-2] = True
        assert (near_y & near_x)[differ & inner].all(), name
    assert a[2].any() and a[3].any() and a[8].any() and a[9].any()  # not vacuous
    road_a = cached.render_targets(s, rotation).road_mask
    road_b = reference.render_targets(s, rotation).road_mask
    assert (road_a != road_b).mean() < 0.02 and road_a.any()
