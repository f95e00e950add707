"""The model that ``make demo`` evaluates: committed, loadable, and driving on along a road."""

from __future__ import annotations

import numpy as np

from chauffeurnet.demo import COMMITTED_CHECKPOINT, COMMITTED_METRICS
from chauffeurnet.planning.chauffeurnet_planner import ChauffeurNetPlanner
from tests.helpers import driving_episode


def test_the_demo_model_and_its_curves_are_committed():
    assert COMMITTED_CHECKPOINT.exists()
    assert COMMITTED_CHECKPOINT.stat().st_size < 20 * 2**20  # small enough to commit
    assert COMMITTED_METRICS.exists()


def test_the_demo_model_plans_ahead_at_the_speed_it_drives():
    planner = ChauffeurNetPlanner(COMMITTED_CHECKPOINT)
    episode = driving_episode(frames=60)  # straight east along lane 0 at 10 m/s
    plan = planner.plan(episode.scene(45, 8.0, 1.0, 0))
    forward_m, left_m = plan.waypoints_m[:, 0], plan.waypoints_m[:, 1]
    assert np.all(np.diff(forward_m) > 0)  # every waypoint further ahead than the last
    # The lane is straight and its limit 20 m/s: holding 10 m/s (20 m in 2 s) or speeding up
    # towards the limit are both sound; slowing down hard, stopping or speeding are not.
    limit_mps = episode.map.lanes[0].speed_limit_mps
    assert 15.0 < forward_m[-1] < 2.0 * limit_mps and np.abs(left_m).max() < 1.0
    assert np.all((plan.speeds_mps > 7.5) & (plan.speeds_mps <= limit_mps))
