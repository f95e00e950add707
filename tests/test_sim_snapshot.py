"""read_map / read_frame / read_route on stock highway-env envs and on ours."""

from __future__ import annotations

import gymnasium as gym
import highway_env  # noqa: F401  (registers the stock envs)
import numpy as np
import pytest

import chauffeurnet  # noqa: F401
from chauffeurnet.sim.snapshot import lane_id, read_frame, read_map, read_route
from rasterizer.scene import LightState, LineKind

STOCK = ["highway-v0", "merge-v0", "roundabout-v0", "intersection-v1", "racetrack-v0"]


@pytest.mark.parametrize("env_id", STOCK)
def test_read_map_and_frame_on_stock_envs(env_id: str) -> None:
    env = gym.make(env_id)
    env.reset(seed=0)
    m = read_map(env)
    network = env.unwrapped.road.network
    assert len(m.lanes) == len(network.lanes_list())
    for lane in m.lanes:
        assert lane.centre_m.shape == lane.left_boundary_m.shape == lane.right_boundary_m.shape
        steps = np.linalg.norm(np.diff(lane.centre_m, axis=0), axis=1)
        assert steps.max() <= 1.5  # sine lanes: s runs along their axis, not the curve
        # the boundaries are half a width either side of the centre
        np.testing.assert_allclose(np.linalg.norm(lane.left_boundary_m - lane.centre_m, axis=1),
                                   lane.width_m / 2, atol=1e-6)
    assert read_map(env).map_id == m.map_id
    frame = read_frame(env)
    assert frame.agents.shape == (len(frame.agent_ids), 6)
    assert len(set(frame.agent_ids.tolist())) == len(frame.agent_ids)
    assert np.isfinite(frame.ego).all()
    assert read_route(env).shape[1] == 2


def test_left_boundary_is_on_the_drivers_left_in_world_frame() -> None:
    env = gym.make("highway-v0")
    env.reset(seed=0)
    lane = {ln.lane_id: ln for ln in read_map(env).lanes}[lane_id(("0", "1", 0))]
    # heading east in the world frame: left is +y
    assert lane.left_boundary_m[0, 1] > lane.centre_m[0, 1] > lane.right_boundary_m[0, 1]
    assert lane.left_line == LineKind.SOLID  # highway-env's outer continuous line
    assert np.isfinite(lane.speed_limit_mps)


def test_missing_speed_limit_reads_nan() -> None:
    env = gym.make("highway-v0")
    env.reset(seed=0)
    env.unwrapped.road.network.get_lane(("0", "1", 0)).speed_limit = None
    lanes = {ln.lane_id: ln for ln in read_map(env).lanes}
    assert np.isnan(lanes[lane_id(("0", "1", 0))].speed_limit_mps)


def test_intersection_map_has_stop_lines_and_lights() -> None:
    env = gym.make("chauffeurnet/signalized-intersection-v0")
    env.reset(seed=0)
    m = read_map(env)
    assert len(m.stop_lines) == 4 and len(m.lights) == 4
    lane_ids = {ln.lane_id for ln in m.lanes}
    assert all(set(light.controlled_lane_ids) <= lane_ids for light in m.lights)
    frame = read_frame(env)
    states = [LightState(s) for s in frame.light_states]
    assert sum(s != LightState.RED for s in states) <= 1  # split phasing
    route = read_route(env)
    assert np.linalg.norm(route[0] - frame.ego[:2]) < 1.0  # starts at the ego


def test_stable_ids_on_stock_env() -> None:
    env = gym.make("highway-v0")
    env.reset(seed=0)
    first = read_frame(env).agent_ids
    env.step(1)
    second = read_frame(env).agent_ids
    assert set(first.tolist()) == set(second.tolist())
