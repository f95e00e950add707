"""highway-env's own environments in the closed loop: routes, arrival, time limits, blame."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from highway_env.vehicle.behavior import IDMVehicle

import chauffeurnet  # noqa: F401  (registers the envs)
from chauffeurnet.evaluation.geometry import truncate_polyline
from chauffeurnet.evaluation.metrics import route_completion
from chauffeurnet.evaluation.outcomes import outcome
from chauffeurnet.evaluation.rollout import run_rollout
from chauffeurnet.planning.driver import Command
from chauffeurnet.scenario_names import env_id
from chauffeurnet.sim.blame import ego_caused_collision
from chauffeurnet.sim.stock import check_drivable, make_stock_env
from chauffeurnet.stock_envs import STOCK_ENVS


def test_expert_on_merge_arrives_at_the_end_of_the_road_instead_of_leaving_it() -> None:
    trace = run_rollout("stock/merge-v0", 10000, None).trace
    assert trace.arrived and trace.offroad_ticks == 0
    assert outcome(trace) == "pass"
    assert route_completion(trace) == 1.0


def test_expert_pass_on_intersection_completes_its_route() -> None:
    trace = run_rollout("stock/intersection-v1", 10001, None).trace
    assert outcome(trace) == "pass" and trace.arrived
    assert route_completion(trace) > 0.9


def test_stock_time_limit_outlasts_the_warm_up_and_the_route() -> None:
    rollout = run_rollout("stock/roundabout-v0", 10000, None)
    assert rollout.trace.arrived  # its own 11 s would end 3 s after the 8 s warm-up
    assert rollout.trace.times_s[-1] > 11.0
    assert STOCK_ENVS["roundabout-v0"].time_limit_s >= 30.0


def test_a_planner_that_stands_still_on_a_stock_road_is_stuck_not_passed() -> None:
    class Standing:
        def reset(self, scenario, seed):
            pass

        def plan(self, scene):
            from chauffeurnet.planning.plan import Plan
            n = 10
            return Plan(np.zeros((n, 2)), np.zeros(n), np.zeros(n), 0.2)

    trace = run_rollout("stock/merge-v0", 10000, Standing()).trace
    assert not trace.arrived and outcome(trace) == "stuck"
    assert route_completion(trace) < 0.2


def test_a_loop_has_no_destination_and_no_route_completion() -> None:
    trace = run_rollout("stock/racetrack-v0", 10000, None).trace
    assert not trace.must_arrive and not trace.route_has_end
    assert np.isnan(route_completion(trace))
    assert outcome(trace) == "pass"  # judged on the time limit
    assert trace.times_s[-1] == pytest.approx(STOCK_ENVS["racetrack-v0"].time_limit_s, abs=0.3)


def test_any_stock_id_resolves_and_a_goal_task_is_refused_by_name() -> None:
    assert env_id("stock/u-turn-v0") == "u-turn-v0"
    for name in ("highway-fast-v0", "exit-v0", "two-way-v0", "u-turn-v0"):
        check_drivable(name)
    with pytest.raises(ValueError, match="parking-v0"):
        check_drivable("parking-v0")
    with pytest.raises(ValueError, match="no-such-env-v0"):
        check_drivable("no-such-env-v0")


def test_intersection_class_constants_do_not_leak_into_later_stock_envs() -> None:
    pristine = IDMVehicle.DISTANCE_WANTED, IDMVehicle.COMFORT_ACC_MAX
    gym.make("intersection-v1").reset(seed=0)  # assigns IDMVehicle class attributes
    try:
        make_stock_env("highway-fast-v0", {})
        assert pristine == (IDMVehicle.DISTANCE_WANTED, IDMVehicle.COMFORT_ACC_MAX)
    finally:
        IDMVehicle.DISTANCE_WANTED, IDMVehicle.COMFORT_ACC_MAX = pristine


def _collision(ego_speed_mps: float, other_speed_mps: float, other_ahead_m: float):
    """Our highway with the ego and one other car in the same lane, both flagged crashed."""
    env = gym.make("chauffeurnet/highway-v0", config={"vehicles_count": 0})
    env.reset(seed=0)
    u = env.unwrapped
    ego = u.vehicle
    lane = ego.lane
    other = IDMVehicle(u.road, lane.position(lane.local_coordinates(ego.position)[0]
                                             + other_ahead_m, 0.0), ego.heading, other_speed_mps)
    u.road.vehicles.append(other)
    ego.speed = ego_speed_mps
    ego.crashed = other.crashed = True
    return env


def test_rear_ending_a_stopped_car_is_the_egos_fault() -> None:
    assert ego_caused_collision(_collision(ego_speed_mps=10.0, other_speed_mps=0.0,
                                           other_ahead_m=4.5))


def test_being_rear_ended_while_stopped_is_not_the_egos_fault() -> None:
    assert not ego_caused_collision(_collision(ego_speed_mps=0.0, other_speed_mps=10.0,
                                               other_ahead_m=-4.5))


def test_a_collision_in_closed_loop_carries_its_blame_into_the_metrics() -> None:
    class FullThrottleStraight:  # drives into the parked car of nudge
        def reset(self, scenario, seed):
            pass

        def plan(self, scene):
            return Command(steering_left_rad=0.0, acceleration_mps2=3.0)

    from chauffeurnet.evaluation.metrics import episode_metrics

    trace = run_rollout("nudge", 0, FullThrottleStraight()).trace
    assert trace.crashed and trace.ego_caused_collision
    assert episode_metrics(trace, False, None)["ego_caused_collision"] is True


def test_truncate_polyline_ends_at_the_length_asked() -> None:
    line = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    np.testing.assert_allclose(truncate_polyline(line, 15.0), [[0, 0], [10, 0], [10, 5]])
    np.testing.assert_allclose(truncate_polyline(line, 30.0), line)


@pytest.mark.parametrize("seed", [10002, 10003])
def test_expert_yields_to_stock_traffic_that_enters_the_ring_without_looking(seed: int) -> None:
    """Stock roundabout-v0 cars merge onto the ring whoever is on it (on these seeds, into the
    ego's side as it passes their entry)."""
    trace = run_rollout("stock/roundabout-v0", seed, None).trace
    assert not trace.crashed and outcome(trace) == "pass"
