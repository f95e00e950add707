from __future__ import annotations

import numpy as np
import pytest

from chauffeurnet.evaluation.metrics import episode_metrics
from chauffeurnet.evaluation.outcomes import Trace, outcome, standing_with_free_way_s
from rasterizer.scene import LightState
from tests.helpers import straight_map


def trace(scenario, xs, speeds, ys=None, agents=None, kinds=(), lights=None, **flags):
    """A closed-loop trace along the test map's lane 0 (y = 0, heading east)."""
    n = len(xs)
    ys = np.zeros(n) if ys is None else np.asarray(ys, float)
    ego = np.stack([xs, ys, np.zeros(n), speeds, np.full(n, 5.0), np.full(n, 2.0)], 1)
    agents = np.zeros((n, 0, 6)) if agents is None else agents
    light_states = np.full((n, 1), LightState.GREEN, np.uint8) if lights is None else lights
    base = dict(crashed=False, offroad_ticks=0, red_light_violations=0, arrived=False)
    base.update(flags)
    return Trace(scenario, straight_map(), np.array([[0.0, 0.0], [200.0, 0.0]]),
                 0.2 * np.arange(n), ego, agents, np.isfinite(agents[..., 0]), list(kinds),
                 light_states, **base)


def parked_at(x_m, n):
    agents = np.full((n, 1, 6), np.nan)
    agents[:, 0] = [x_m, 0.0, 0.0, 0.0, 5.0, 2.0]
    return agents


def test_collision_wins_over_everything():
    t = trace("nudge", np.linspace(0, 100, 50), np.full(50, 10.0), crashed=True,
              agents=parked_at(60, 50), kinds=["parked"])
    assert outcome(t) == "collide"


@pytest.mark.parametrize("end_x,expected", [(80.0, "pass"), (50.0, "stuck")])
def test_nudge_passes_only_beyond_the_parked_car(end_x, expected):
    n = 50
    t = trace("nudge", np.linspace(0, end_x, n), np.full(n, 8.0), ys=np.where(
        np.linspace(0, end_x, n) > 45, 3.0, 0.0), agents=parked_at(60, n), kinds=["parked"])
    assert outcome(t) == expected


def test_standing_still_with_a_free_lane_is_stuck():
    n = 40  # 8 s standing at x = 10 with nothing ahead
    t = trace("slow-car", np.full(n, 10.0), np.zeros(n))
    assert standing_with_free_way_s(t) == pytest.approx(8.0)
    assert outcome(t) == "stuck"


def test_standing_behind_a_car_is_not_stuck():
    n = 40
    agents = np.full((n, 1, 6), np.nan)
    agents[:, 0] = [20.0, 0.0, 0.0, 0.0, 5.0, 2.0]  # 10 m ahead in the ego's lane
    t = trace("slow-car", np.full(n, 10.0), np.zeros(n), agents=agents, kinds=["car"])
    assert standing_with_free_way_s(t) == 0.0
    assert outcome(t) == "slow"


def test_waiting_at_a_red_light_is_not_stuck_and_running_it_is_a_violation():
    n = 40
    red = np.full((n, 1), LightState.RED, np.uint8)
    waiting = trace("signalized-intersection", np.full(n, 140.0), np.zeros(n), lights=red,
                    arrived=True)
    assert standing_with_free_way_s(waiting) == 0.0 and outcome(waiting) == "pass"
    ran = trace("signalized-intersection", np.linspace(100, 200, n), np.full(n, 10.0),
                lights=red, red_light_violations=1, arrived=True)
    assert outcome(ran) == "violation"
    late = trace("signalized-intersection", np.linspace(100, 120, n), np.full(n, 2.0))
    assert outcome(late) == "stuck"


def test_standing_askew_behind_a_queue_or_at_a_red_line_is_not_stuck():
    """Stopped 12-17 deg askew, the car 13 m ahead in its lane and the red line 10 m ahead lie
    more than the corridor's half width off its nose: the way is judged along the lane."""
    n = 40
    agents = np.full((n, 1, 6), np.nan)
    agents[:, 0] = [23.0, 0.0, 0.0, 0.0, 5.0, 2.0]
    queued = trace("slow-car", np.full(n, 10.0), np.zeros(n), agents=agents, kinds=["car"])
    queued.ego[:, 2] = -0.2
    assert standing_with_free_way_s(queued) == 0.0 and outcome(queued) == "slow"
    red = np.full((n, 1), LightState.RED, np.uint8)
    waiting = trace("signalized-intersection", np.full(n, 140.0), np.zeros(n), lights=red,
                    arrived=True)
    waiting.ego[:, 2] = 0.3
    assert standing_with_free_way_s(waiting) == 0.0 and outcome(waiting) == "pass"
    free = trace("slow-car", np.full(n, 10.0), np.zeros(n))
    free.ego[:, 2] = -0.2
    assert outcome(free) == "stuck"


@pytest.mark.parametrize("final_y,expected", [(0.1, "recover"), (1.2, "stuck")])
def test_recovery_needs_the_lane_centre_at_the_end(final_y, expected):
    n = 50
    ys = np.linspace(1.5, final_y, n)
    assert outcome(trace("recovery", np.linspace(0, 100, n), np.full(n, 10.0), ys=ys)) == expected


def test_offroad_counts_outside_nudge_and_slow_car():
    n = 20
    args = (np.linspace(0, 40, n), np.full(n, 10.0))
    assert outcome(trace("recovery", *args, offroad_ticks=3)) == "offroad"
    assert outcome(trace("highway", *args, offroad_ticks=3)) == "offroad"
    assert outcome(trace("slow-car", *args, offroad_ticks=3)) == "slow"


def test_metrics_and_gated_score():
    n = 50
    good = trace("highway", np.linspace(0, 98, n), np.full(n, 10.0))
    metrics = episode_metrics(good, stuck=False, expert_progress_m=100.0)
    assert metrics["progress_m"] == pytest.approx(98.0)
    assert metrics["progress_vs_expert"] == pytest.approx(0.98)
    assert metrics["speed_limit_compliance"] == 1.0  # 10 m/s under lane 0's 20 m/s
    assert 0.9 < metrics["score"] <= 1.0
    speeding = trace("highway", np.linspace(0, 196, n), np.full(n, 25.0))
    assert episode_metrics(speeding, False, 100.0)["speed_limit_compliance"] == 0.0
    crashed = trace("highway", np.linspace(0, 98, n), np.full(n, 10.0), crashed=True)
    assert episode_metrics(crashed, False, 100.0)["score"] == 0.0
