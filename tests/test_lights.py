"""chauffeurnet.data.lights: when a light holds the ego, and the frames whose light turns green
while their label still runs."""

from __future__ import annotations

import numpy as np

from chauffeurnet.data.dataset import EpisodeDataset, SampleConfig
from chauffeurnet.data.lights import held_by_light, released_by_light_mask, signalled_stops
from rasterizer.frame import RasterConfig
from rasterizer.scene import LightState
from tests.helpers import driving_episode


def waiting_episode():
    """Red in frames 0-9 and 20-29 (stop line at x = 150 m); the ego stands 10 m before it
    until frame 25, then drives on at 10 m/s."""
    episode = driving_episode(frames=40)
    episode._ego[:25, 0], episode._ego[:25, 3] = 140.0, 0.0
    episode._ego[25:40, 0] = 140.0 + 2.0 * np.arange(1, 16)
    return episode


def test_a_red_stop_line_ahead_in_the_corridor_holds_the_ego():
    episode = waiting_episode()
    stops = signalled_stops(episode.map)
    red, green = np.array([LightState.RED]), np.array([LightState.GREEN])
    assert held_by_light(np.array([140.0, 0.0, 0.0]), red, stops)
    assert not held_by_light(np.array([140.0, 0.0, 0.0]), green, stops)
    assert not held_by_light(np.array([155.0, 0.0, 0.0]), red, stops)  # behind it
    assert not held_by_light(np.array([140.0, 0.0, np.pi]), red, stops)  # facing away
    assert not held_by_light(np.array([100.0, 0.0, 0.0]), red, stops)  # 50 m short of it


def test_frames_whose_light_turns_green_within_the_horizon_are_released():
    episode = waiting_episode()
    released = released_by_light_mask(episode.ego, episode.light_states,
                                      signalled_stops(episode.map), future_steps=10)
    # held: 0..9 (green from 10) and 20..28 (green from 30; the ego reaches the line at frame
    # 29), each within 10 steps of the green; 10..19 are green and 29 is at the line
    assert released.shape == (30,)
    np.testing.assert_array_equal(np.flatnonzero(released), [*range(10), *range(20, 29)])
    short = released_by_light_mask(episode.ego, episode.light_states,
                                   signalled_stops(episode.map), future_steps=3)
    np.testing.assert_array_equal(np.flatnonzero(short), [7, 8, 9, 27, 28])


def test_the_dataset_leaves_the_released_frames_out_only_when_asked(tmp_path):
    path = waiting_episode().save(tmp_path / "waiting_000000.npz")
    raster = RasterConfig.tiny()
    every = EpisodeDataset([path], raster, SampleConfig(stationary_keep_fraction=1.0))
    dropped = EpisodeDataset([path], raster, SampleConfig(stationary_keep_fraction=1.0,
                                                         drop_light_releases=True))
    assert len(every) == 30
    np.testing.assert_array_equal(dropped.index[:, 1], [*range(10, 20), 29])
