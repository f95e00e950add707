from __future__ import annotations

import numpy as np
import pytest

from chauffeurnet.planning.controller import (
    ControllerConfig,
    PurePursuitController,
    lookahead_point,
    planned_speed,
    to_plan_frame,
)
from chauffeurnet.planning.plan import Plan


def bicycle_step(state, steering_rad, acceleration, dt, length_m=5.0):
    """highway-env's kinematic model in the right-handed frame (x, y, heading, speed)."""
    x, y, h, v = state
    beta = np.arctan(0.5 * np.tan(steering_rad))
    x += v * np.cos(h + beta) * dt
    y += v * np.sin(h + beta) * dt
    h += v * np.sin(beta) / (length_m / 2) * dt
    return np.array([x, y, h, v + acceleration * dt])


def circle_plan(state, radius_m, speed_mps, steps=10, dt_s=0.2, length_m=5.0):
    """The next 2 s of a car whose centre drives a left-turning circle centred at (0, radius),
    from the nearest point: centre positions, and body headings (the path's tangent minus the
    slip angle beta of that circle), as a logged expert or a trained model plans them."""
    angle = np.arctan2(state[0], radius_m - state[1])
    future = angle + speed_mps * dt_s * np.arange(1, steps + 1) / radius_m
    world = np.stack([radius_m * np.sin(future), radius_m - radius_m * np.cos(future)], 1)
    c, s = np.cos(state[2]), np.sin(state[2])
    d = world - state[:2]
    local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], 1)
    beta = np.arctan(length_m / 2 / np.sqrt(radius_m**2 - (length_m / 2) ** 2))
    return Plan(local, future - beta - state[2], np.full(steps, speed_mps), dt_s)


def mean_curve_error_m(controller, radius_m, speed_mps) -> float:
    """Mean distance of the centre from the circle after the first 5 s of 30 s."""
    state = np.array([0.0, 0.0, 0.0, speed_mps])
    sim_dt, ticks_per_plan = 0.1, 2
    errors = []
    for tick in range(300):
        if tick % ticks_per_plan == 0:
            plan, origin, speed_at_plan, elapsed = circle_plan(state, radius_m, speed_mps), \
                state[:3].copy(), state[3], 0.0
        control = controller.control(plan, origin, state[:3], state[3], elapsed, speed_at_plan)
        state = bicycle_step(state, control.steering_rad, control.acceleration_mps2, sim_dt)
        elapsed += sim_dt
        errors.append(abs(np.hypot(state[0], state[1] - radius_m) - radius_m))
    assert abs(state[3] - speed_mps) < 0.2
    return float(np.mean(errors[50:]))


@pytest.mark.parametrize("radius_m,speed_mps", [(30.0, 8.0), (60.0, 15.0), (150.0, 25.0)])
def test_tracks_a_curve_within_0p1_m(radius_m, speed_mps):
    assert mean_curve_error_m(PurePursuitController(), radius_m, speed_mps) < 0.1


def test_the_rear_axle_path_removes_most_of_the_outward_drift_on_a_tight_curve():
    centre_path = PurePursuitController(ControllerConfig(rear_axle_path=False))
    rear_path = PurePursuitController(ControllerConfig(rear_axle_path=True))
    assert mean_curve_error_m(rear_path, 30.0, 8.0) < 0.5 * mean_curve_error_m(centre_path, 30.0,
                                                                               8.0)


def test_speed_follows_a_braking_plan():
    controller = PurePursuitController()
    state = np.array([0.0, 0.0, 0.0, 10.0])
    for _ in range(40):  # 4 s, replanning each tick: stop 10 m ahead
        remaining = max(0.0, 10.0 - state[0])
        plan = Plan(np.stack([np.linspace(0, remaining, 11)[1:], np.zeros(10)], 1), np.zeros(10),
                    np.zeros(10))
        control = controller.control(plan, state[:3], state[:3], state[3], 0.0, state[3])
        state = bicycle_step(state, control.steering_rad, control.acceleration_mps2, 0.1)
    assert state[3] < 0.5 and state[0] < 14.0


def test_the_standstill_hold_keeps_a_standing_car_still_under_a_creeping_plan():
    # A plan to stand as a trained speed head gives it: a few tenths of a m/s, 0.3 m in 2 s.
    creep = Plan(np.stack([np.linspace(0.03, 0.3, 10), np.zeros(10)], 1), np.zeros(10),
                 np.full(10, 0.3))
    go = Plan(np.stack([np.linspace(0.2, 4.0, 10), np.zeros(10)], 1), np.zeros(10),
              np.linspace(0.5, 3.5, 10))

    def moved_m(config: ControllerConfig, plan: Plan) -> float:
        controller, state = PurePursuitController(config), np.array([0.0, 0.0, 0.0, 0.0])
        for _ in range(100):  # 10 s, replanning each tick
            control = controller.control(plan, state[:3], state[:3], state[3], 0.0, state[3])
            state = bicycle_step(state, control.steering_rad, control.acceleration_mps2, 0.1)
            state[3] = max(state[3], 0.0)  # highway-env does not reverse under braking
        return float(state[0])

    hold = ControllerConfig(stand_hold_motion_m=0.5)
    assert moved_m(ControllerConfig(), creep) > 1.0  # without it the car creeps along
    assert moved_m(hold, creep) == 0.0
    assert moved_m(hold, go) == pytest.approx(moved_m(ControllerConfig(), go))  # not held
    with pytest.raises(ValueError, match="stand_hold_motion_m"):
        ControllerConfig(stand_hold_motion_m=-0.5)


def test_a_stopping_plan_with_heading_jitter_keeps_the_car_straight_beyond_its_end():
    """A stop 3 m ahead as a trained model plans it: the last waypoints a few cm apart, the
    planned headings a few hundredths of a radian either side of the lane's (heading 0)."""

    def final_state(config: ControllerConfig) -> np.ndarray:
        controller, state = PurePursuitController(config), np.array([0.0, 0.0, 0.0, 3.0])
        for _ in range(40):  # 4 s, replanning each tick
            remaining = max(0.0, 3.0 - state[0])
            along = remaining * (1 - np.exp(-np.arange(0, 11) / 2.0))  # bunched at the end
            speeds = np.diff(along) / 0.2
            jitter = 0.05 * (-1.0) ** np.arange(10)
            plan = Plan(np.stack([along[1:], np.zeros(10)], 1), jitter - state[2], speeds)
            control = controller.control(plan, state[:3], state[:3], state[3], 0.0, state[3])
            state = bicycle_step(state, control.steering_rad, control.acceleration_mps2, 0.1)
            state[3] = max(state[3], 0.0)
        return state

    swung = final_state(ControllerConfig())
    straight = final_state(ControllerConfig(beyond_plan_end="heading"))
    assert abs(swung[2]) > 0.1  # the jitter turned the last segment, and the car with it
    assert abs(straight[2]) < 0.03 and abs(straight[1]) < 0.05 and straight[3] < 0.5
    with pytest.raises(ValueError, match="beyond_plan_end"):
        ControllerConfig(beyond_plan_end="tangent")


def test_plan_frame_and_lookahead():
    origin = np.array([10.0, 5.0, np.pi / 2])  # facing north
    np.testing.assert_allclose(to_plan_frame(origin, np.array([10.0, 8.0, np.pi / 2])),
                               [3.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(to_plan_frame(origin, np.array([8.0, 5.0, np.pi]))[:2],
                               [0.0, 2.0], atol=1e-12)  # west of a north-facing car is its left
    plan = Plan(np.stack([np.arange(1, 11.0), np.zeros(10)], 1), np.zeros(10), np.full(10, 5.0))
    np.testing.assert_allclose(lookahead_point(plan, np.array([2.0, 0.5, 0.0]), 3.0), [5.0, 0.0])
    np.testing.assert_allclose(lookahead_point(plan, np.array([9.0, 0.0, 0.0]), 4.0), [13.0, 0.0])
    assert planned_speed(plan, 0.1, 3.0) == pytest.approx(4.0)
    # the rear axle's path: each pose moved back along its heading (here 90 deg: to the right)
    turned = Plan(plan.waypoints_m, np.full(10, np.pi / 2), plan.speeds_mps)
    np.testing.assert_allclose(lookahead_point(turned, np.array([3.0, -2.5, 0.0]), 2.0, 2.5),
                               [5.0, -2.5], atol=1e-9)


def test_path_headings_ignore_heading_predictions_that_disagree_with_the_path():
    straight = np.stack([np.arange(1, 11.0) * 3.0, np.zeros(10)], 1)
    noisy = Plan(straight, np.full(10, 0.1), np.full(10, 15.0))  # 0.1 rad off the path
    pose = np.array([-2.5, 0.0, 0.0])
    planned = lookahead_point(noisy, pose, 9.0, 2.5)
    along_path = lookahead_point(noisy, pose, 9.0, 2.5, headings="path")
    assert abs(planned[1]) > 0.2  # 2.5 m x sin(0.1): the noise became a lateral shift
    np.testing.assert_allclose(along_path, [6.5, 0.0], atol=1e-9)
    with pytest.raises(ValueError, match="rear_axle_headings"):
        ControllerConfig(rear_axle_headings="tangent")


def test_plan_rejects_bad_arrays():
    with pytest.raises(ValueError, match="disagree"):
        Plan(np.zeros((10, 2)), np.zeros(9), np.zeros(10))
    with pytest.raises(ValueError, match="NaN"):
        Plan(np.full((10, 2), np.nan), np.zeros(10), np.zeros(10))


@pytest.mark.slow
def test_tracks_the_experts_plans_on_curves_in_highway_env():
    """Closed loop on curvy-road with the expert's own logged future as the plan: the
    controller must stay within 0.3 m (mean) of the expert's path."""
    from chauffeurnet.evaluation.geometry import project_on_polyline
    from chauffeurnet.evaluation.rollout import RolloutConfig, run_rollout
    from chauffeurnet.planning.log_replay import LogReplayPlanner

    config = RolloutConfig(env_config={"vehicles_count": 0, "duration_s": 30.0})
    for seed in (0, 1):
        expert = run_rollout("curvy-road", seed, None, config).episode
        followed = run_rollout("curvy-road", seed, LogReplayPlanner(expert), config)
        path = followed.trace.ego[:, :2]
        _, lateral = project_on_polyline(expert.ego[:, :2], path)
        assert np.abs(lateral).mean() < 0.3, (seed, np.abs(lateral).mean())
        assert not followed.trace.crashed and followed.trace.offroad_ticks == 0
