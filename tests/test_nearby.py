"""The neighbour search over nearby candidates only changes no trajectory: episodes replayed
with it and with the full search (every road user projected on every lane) match exactly."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import chauffeurnet  # noqa: F401  (registers the envs)
from chauffeurnet.sim import nearby
from chauffeurnet.sim.stock import adopt_stock_env, make_stock_env, step_stock


def _states(env) -> np.ndarray:
    road = env.unwrapped.road
    return np.array([[*v.position, v.heading, v.speed] for v in road.vehicles])


def _no_filter(monkeypatch) -> None:
    monkeypatch.setattr(nearby, "maybe_on_lane", lambda lane, xy: np.ones(len(xy), bool))


def _stock_run(env_id: str, seed: int, ticks: int, full_search: bool) -> list[np.ndarray]:
    env = make_stock_env(env_id, {"simulation_frequency": 10, "policy_frequency": 10})
    env.reset(seed=seed)
    adopt_stock_env(env)
    if full_search:  # highway-env's own method for its vehicles
        del env.unwrapped.road.neighbour_vehicles
    states = []
    for _ in range(ticks):
        step_stock(env, None, 1, 0.1)
        states.append(_states(env))
    return states


def _our_run(env_id: str, seed: int, steps: int) -> list[np.ndarray]:
    env = gym.make(env_id, config={"ego": "expert"})
    env.reset(seed=seed)
    states = []
    for _ in range(steps):
        env.step(None)
        states.append(_states(env))
    return states


def _assert_same(fast: list[np.ndarray], full: list[np.ndarray]) -> None:
    assert len(fast) == len(full)
    for k, (a, b) in enumerate(zip(fast, full, strict=True)):
        assert a.shape == b.shape and np.array_equal(a, b), f"tick {k} differs"


@pytest.mark.parametrize("env_id", ["highway-v0", "roundabout-v0"])
def test_stock_traffic_drives_as_with_highway_envs_own_search(env_id, monkeypatch) -> None:
    fast = _stock_run(env_id, 10000, 60, full_search=False)
    _no_filter(monkeypatch)
    full = _stock_run(env_id, 10000, 60, full_search=True)
    _assert_same(fast, full)


@pytest.mark.parametrize("env_id", ["chauffeurnet/busy-intersection-v0",
                                    "chauffeurnet/dense-highway-v0",
                                    "chauffeurnet/roundabout-v0"])
def test_our_traffic_drives_as_with_the_full_search(env_id, monkeypatch) -> None:
    fast = _our_run(env_id, 10000, 40)
    _no_filter(monkeypatch)
    full = _our_run(env_id, 10000, 40)
    _assert_same(fast, full)


def test_the_prefilter_keeps_every_position_on_lane_accepts() -> None:
    env = gym.make("roundabout-v0")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for lane in env.unwrapped.road.network.lanes_list():
        points = np.array([lane.position(rng.uniform(-6.0, lane.length + 6.0),
                                         rng.uniform(-5.0, 5.0)) for _ in range(300)])
        may = nearby.maybe_on_lane(lane, points)
        sure = np.array([lane.on_lane(p, margin=nearby.SEARCH_MARGIN_M) for p in points])
        assert not np.any(sure & ~may)
        assert np.any(~may)  # and it does rule some out
