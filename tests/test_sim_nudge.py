"""The paper's nudge: an undivided street, a parked car, oncoming traffic; the expert waits for
a clear pass through the oncoming lane and returns to its own lane."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import chauffeurnet  # noqa: F401  (registers the envs)
from chauffeurnet.sim.road import opposed_lanes
from chauffeurnet.sim.snapshot import read_route

NUDGE = "chauffeurnet/nudge-v0"


def _oncoming(env) -> list:
    return [v for v in env.unwrapped.road.vehicles if v.lane_index[:2] == ("o0", "o1")]


def test_undivided_street_has_an_oncoming_lane_on_our_left_lane() -> None:
    env = gym.make(NUDGE)
    env.reset(seed=0)
    network = env.unwrapped.road.network
    assert opposed_lanes(network) == {("u0", "u1", 0), ("o0", "o1", 0)}
    one_way = gym.make(NUDGE, config={"street": "one_way"})
    one_way.reset(seed=0)
    assert opposed_lanes(one_way.unwrapped.road.network) == frozenset()


def test_unknown_street_is_named() -> None:
    with pytest.raises(ValueError, match="'street'"):
        gym.make(NUDGE, config={"street": "two_way"}).reset(seed=0)


@pytest.mark.parametrize("seed", [0, 3, 5, 10])
def test_expert_passes_without_meeting_oncoming_cars_in_their_lane(seed: int) -> None:
    """Seeds 0, 3 and 5 have oncoming cars due while the ego reaches the parked car (it must
    wait), seed 10 one that it can pass before; every pass ends back in the ego's lane."""
    env = gym.make(NUDGE, config={"event_delay_s": 8.0})
    env.reset(seed=seed)
    ego = env.unwrapped.vehicle
    own_lane = env.unwrapped.road.network.get_lane(("u0", "u1", 1))
    oncoming = _oncoming(env)
    in_oncoming_lane = []
    info = {}
    for _ in range(300):
        _, _, terminated, truncated, info = env.step(None)
        # more than half a lane left of our lane's centre: in the oncoming lane
        in_oncoming_lane.append(own_lane.local_coordinates(ego.position)[1] < -2.0)
        if in_oncoming_lane[-1]:
            for car in oncoming:
                ahead_m = car.position[0] - ego.position[0]
                assert not 0.0 < ahead_m < 20.0, (seed, env.unwrapped.time, ahead_m)
        if terminated or truncated:
            break
    assert info["arrived"] and not info["crashed"], info
    assert any(in_oncoming_lane) and not in_oncoming_lane[-1]
    assert ego.lane_index == ("u0", "u1", 1)


def test_expert_waits_behind_the_parked_car_for_an_oncoming_car() -> None:
    env = gym.make(NUDGE, config={"event_delay_s": 8.0})
    env.reset(seed=0)
    ego = env.unwrapped.vehicle
    (car,) = _oncoming(env)
    pulled_out_at_x = None
    for _ in range(300):
        _, _, terminated, truncated, _ = env.step(None)
        if pulled_out_at_x is None and ego.lane_index[2] == 0:
            pulled_out_at_x = car.position[0] - ego.position[0]
        if terminated or truncated:
            break
    assert pulled_out_at_x is not None and pulled_out_at_x < 0.0  # it had gone by


@pytest.mark.parametrize("seed", [0, 3])
def test_expert_pulls_out_soon_after_the_oncoming_cars_have_gone_by(seed: int) -> None:
    """Once every oncoming car is behind it the pass is the expert's to take: a car that has
    gone by must not hold it back like a follower in its lane (what the planner is shown
    is an empty street, so a long wait there is not something it could learn)."""
    env = gym.make(NUDGE)
    env.reset(seed=seed)
    ego = env.unwrapped.vehicle
    oncoming = _oncoming(env)
    clear_since_s = pulled_out_s = None
    for _ in range(300):
        env.step(None)
        now_s = env.unwrapped.time
        if clear_since_s is None and all(car.position[0] < ego.position[0] for car in oncoming):
            clear_since_s = now_s
        if ego.target_lane_index[2] == 0:  # the lane change has begun
            pulled_out_s = now_s
            break
    assert clear_since_s is not None and pulled_out_s is not None
    assert pulled_out_s - clear_since_s < 2.0, (clear_since_s, pulled_out_s)


def test_route_stays_on_our_road_in_the_overtaking_lane() -> None:
    env = gym.make(NUDGE, config={"ego": "external"})
    env.reset(seed=2)
    ego = env.unwrapped.vehicle
    overtaking = env.unwrapped.road.network.get_lane(("u0", "u1", 0))
    ego.position = overtaking.position(100.0, 0.0)
    env.step({"steering": 0.0, "acceleration": 0.0})
    assert ego.lane_index == ("u0", "u1", 0)
    route_m = read_route(env.unwrapped)
    assert np.all(np.diff(route_m[:, 0]) > -1e-6)  # never turns back onto the oncoming lane


def test_an_expert_with_limited_sight_passes_for_oncoming_cars_it_cannot_see() -> None:
    """``expert_sight_m``: oncoming cars further ahead than that do not hold the pass back."""
    decisions = {}
    for sight_m in (None, 64.0):
        env = gym.make("chauffeurnet/nudge-two-oncoming-v0", config={"expert_sight_m": sight_m})
        env.reset(seed=0)
        ego, road = env.unwrapped.vehicle, env.unwrapped.road
        passing = ("u0", "u1", 0)  # our left lane, on the oncoming one
        lane = road.network.get_lane(passing)
        s_ego_m = lane.local_coordinates(ego.position)[0]
        first, second = _oncoming(env)
        for car, ahead_m in ((first, 90.0), (second, 150.0)):
            car.position = lane.position(s_ego_m + ahead_m, 0.0)
        clear_far = ego._oncoming_clear(passing, 20.0, ego.ONCOMING_MARGIN_M)
        first.position = lane.position(s_ego_m + 50.0, 0.0)
        clear_near = ego._oncoming_clear(passing, 20.0, ego.ONCOMING_MARGIN_M)
        decisions[sight_m] = (clear_far, clear_near)
    assert decisions == {None: (False, False), 64.0: (True, False)}
    with pytest.raises(ValueError, match="'expert_sight_m'"):
        gym.make(NUDGE, config={"expert_sight_m": -1.0}).reset(seed=0)
