"""The chauffeurnet/ scenarios: interface, flags, determinism, external control, frames."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import ControlledVehicle
from highway_env.vehicle.kinematics import Vehicle

import chauffeurnet  # noqa: F401  (registers the envs)
from chauffeurnet.data.recorder import Recorder
from chauffeurnet.sim import SCENARIOS
from chauffeurnet.sim.frame import heading_to_world, xy_to_world
from chauffeurnet.sim.snapshot import read_frame
from chauffeurnet.sim.vehicles import TrafficVehicle

FLAGS = ("crashed", "offroad", "red_light_violation")
FAST = ["chauffeurnet/nudge-v0", "chauffeurnet/slow-car-v0", "chauffeurnet/recovery-v0",
        "chauffeurnet/curvy-road-v0"]


def _run_expert(env_id: str, seed: int, config: dict | None = None):
    env = gym.make(env_id, config={"ego": "expert", **(config or {})})
    recorder = Recorder(env)
    _, info = env.reset(seed=seed)
    recorder.record()
    flags = {k: bool(info[k]) for k in FLAGS}
    while True:
        _, _, terminated, truncated, info = env.step(None)
        recorder.record()
        for k in FLAGS:
            flags[k] |= bool(info[k])
        if terminated or truncated:
            return recorder.episode, info, flags


@pytest.mark.parametrize("env_id", list(SCENARIOS))
def test_info_flags_on_reset_and_step(env_id: str) -> None:
    env = gym.make(env_id, config={"ego": "expert"})
    _, info = env.reset(seed=0)
    assert all(isinstance(info[k], bool) for k in FLAGS)
    _, _, _, _, info = env.step(None)
    assert all(isinstance(info[k], bool) for k in FLAGS)
    assert env.unwrapped.time == pytest.approx(0.2)


@pytest.mark.parametrize("env_id", FAST)
def test_expert_completes_fast_scenarios(env_id: str) -> None:
    _, info, flags = _run_expert(env_id, seed=7)
    assert info["arrived"] and not any(flags.values()), (info, flags)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", sorted(set(SCENARIOS) - set(FAST)))
def test_expert_completes_traffic_scenarios(env_id: str) -> None:
    _, info, flags = _run_expert(env_id, seed=7)
    assert info["arrived"] and not any(flags.values()), (info, flags)


def test_leader_down_a_diverging_lane_is_followed_at_its_gap_along_that_lane() -> None:
    """Just past the ring's exit node, still on the ring lane but aiming at the exit: a car
    40 m down the exit projects to ~7 m on the ring, and stock IDM stopped here for good."""
    env = gym.make("chauffeurnet/roundabout-v0", config={"vehicles_count": 0})
    env.reset(seed=9)
    u = env.unwrapped
    ego = u.vehicle
    ring = u.road.network.get_lane(("ex", "ee", 1))
    ego.position, ego.heading, ego.speed = ring.position(2.0, 0.0), ring.heading_at(2.0), 0.0
    ego.on_state_update()
    ego.target_lane_index = ("ex", "exs", 0)
    ego.route = [("ex", "exs", None), ("exs", "exr", None)]
    leader = u._add_traffic(("exs", "exr", 0), 40.0, 10.0, min_gap_m=0.0)
    assert ego.lane_index == ("ex", "ee", 1) and ego.lane_distance_to(leader) < 10.0
    ego.act()
    assert ego.action["acceleration"] > 1.0


def test_expert_leaves_the_roundabout_at_its_exit() -> None:
    _, info, flags = _run_expert("chauffeurnet/roundabout-v0", seed=9)  # stuck there before
    assert info["arrived"] and not any(flags.values()), (info, flags)


def test_expert_takes_a_gap_into_the_roundabout_instead_of_standing_at_the_line() -> None:
    """Seed 16 as the closed-loop suite runs it: the expert, overestimating its own time to
    the ring from standstill, stood about 8 s at the give-way line and was judged stuck."""
    episode, info, flags = _run_expert("chauffeurnet/roundabout-v0", 16, {"event_delay_s": 8.0})
    standing = episode.ego[:, 3] < 0.5  # [F] speed_mps
    longest_s = max((sum(1 for _ in run) for still, run in itertools.groupby(standing)
                     if still), default=0) * 0.2
    assert info["arrived"] and not any(flags.values()), (info, flags)
    assert longest_s < 5.0


def test_same_seed_same_episode_other_seed_differs() -> None:
    env_id = "chauffeurnet/signalized-intersection-v0"
    config = {"duration_s": 6.0}
    a, _, _ = _run_expert(env_id, 3, config)
    b, _, _ = _run_expert(env_id, 3, config)
    c, _, _ = _run_expert(env_id, 4, config)
    assert a.map.map_id == b.map.map_id
    np.testing.assert_array_equal(a.ego, b.ego)
    np.testing.assert_array_equal(a.agents, b.agents)
    np.testing.assert_array_equal(a.light_states, b.light_states)
    np.testing.assert_array_equal(a.agent_ids, b.agent_ids)
    assert a.seed == 3 and a.scenario == env_id
    assert a.ego.shape != c.ego.shape or not np.array_equal(a.ego, c.ego)


def test_standard_variations_differ() -> None:
    starts = set()
    for seed in range(4):
        env = gym.make("chauffeurnet/nudge-v0")
        env.reset(seed=seed)
        parked = [v for v in env.unwrapped.road.vehicles if getattr(v, "kind", "") == "parked"]
        starts.add(round(float(parked[0].position[0]), 3))
    assert len(starts) == 4


def test_external_ego_follows_commands() -> None:
    env = gym.make("chauffeurnet/slow-car-v0", config={"ego": "external"})
    env.reset(seed=0)
    ego = env.unwrapped.vehicle
    v0 = ego.speed
    for _ in range(5):  # 1 s at +2 m/s2, straight
        env.step({"steering": 0.0, "acceleration": 2.0})
    assert ego.speed == pytest.approx(v0 + 2.0, abs=1e-6)
    heading0 = heading_to_world(ego.heading)
    env.step({"steering": 0.1, "acceleration": 0.0})
    # highway-env's sign: positive steering turns right, so the world heading decreases
    assert heading_to_world(ego.heading) < heading0 - 0.01
    frame = read_frame(env)
    np.testing.assert_allclose(frame.controls, [0.1, 0.0])
    with pytest.raises(ValueError):
        env.step(None)


def test_expert_rejects_actions() -> None:
    env = gym.make("chauffeurnet/slow-car-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step({"steering": 0.0, "acceleration": 0.0})


def test_vehicle_in_lower_lane_index_is_on_the_egos_left() -> None:
    env = gym.make("chauffeurnet/highway-v0", config={"vehicles_count": 0})
    env.reset(seed=1)  # standard variation 1: the ego in lane 1 of 3
    u = env.unwrapped
    ego = u.vehicle
    assert ego.lane_index[2] == 1
    s_m = ego.lane.local_coordinates(ego.position)[0]
    left = u._add_traffic((*ego.lane_index[:2], 0), s_m + 10.0, 20.0, min_gap_m=0.0)
    frame = read_frame(env)
    x, y, heading = frame.ego[:3]
    k = int(np.flatnonzero(frame.agent_ids == left.vehicle_id)[0])
    delta = frame.agents[k, :2] - [x, y]
    agent_y = -np.sin(heading) * delta[0] + np.cos(heading) * delta[1]  # world -> agent frame
    assert agent_y == pytest.approx(4.0, abs=0.1)


def test_frame_conversion_mirrors_y() -> None:
    np.testing.assert_allclose(xy_to_world(np.array([[1.0, 2.0]])), [[1.0, -2.0]])
    assert heading_to_world(0.5) == pytest.approx(-0.5)
    assert heading_to_world(np.pi) == pytest.approx(-np.pi)


def test_traffic_constants_survive_stock_intersection() -> None:
    before = {k: getattr(IDMVehicle, k) for k in ("DISTANCE_WANTED", "COMFORT_ACC_MAX")}
    gym.make("intersection-v0").reset(seed=0)  # assigns IDMVehicle class attributes
    for cls in (IDMVehicle, ControlledVehicle, Vehicle):
        for name, value in vars(cls).items():
            if name.isupper() and not callable(value):
                assert name in vars(TrafficVehicle), name
    assert TrafficVehicle.DISTANCE_WANTED == 10.0 and TrafficVehicle.COMFORT_ACC_MAX == 3.0
    for name, value in before.items():  # leave the process as we found it for other tests
        setattr(IDMVehicle, name, value)


def test_recovery_perturbation_at_takeover_time() -> None:
    config = {"perturbation_time_s": 2.0,
              "perturbation": {"lateral_m": 0.8, "heading_rad": 0.1, "speed_mps": 10.0}}
    env = gym.make("chauffeurnet/recovery-v0", config=config)
    env.reset(seed=0)
    ego = env.unwrapped.vehicle
    lateral = []
    for _ in range(12):
        env.step(None)
        lateral.append(-ego.lane.local_coordinates(ego.position)[1])  # left positive
    assert abs(lateral[8]) < 0.1  # before 2 s the expert keeps the centre
    assert lateral[9] > 0.6  # displaced to the left at 2 s
