"""experiments/diagnostics/nudge_pullouts.py: where the ego pulls out around the parked car."""

from __future__ import annotations

import pytest

from experiments.diagnostics.nudge_pullouts import describe, pull_out
from tests.test_fork_labels import fork


def test_the_pull_out_is_the_first_frame_half_a_metre_out_with_what_was_ahead_there():
    # the ego moves 1 m a frame, the parked car stands at x = 22 m, the oncoming car starts
    # 60 m ahead of x = 2 m and drives 2 m a frame towards it
    episode = fork([0.0, 0.0, 0.0, 0.3, 0.6, 1.0, 1.5, 2.0], 20.0, 60.0)
    i, scene = pull_out(episode, 0)
    assert i == 4
    assert scene.oncoming_ahead_m == pytest.approx(58.0 - 4.0)
    assert scene.parked_room_m == pytest.approx(22.0 - 4.0 - 5.0)
    assert describe(episode, 0).startswith("pulls out 0.8 s after the take-over: oncoming 54 m")


def test_no_pull_out_in_lane_or_only_once_past_the_parked_car():
    assert pull_out(fork([0.0] * 8, 20.0, 60.0), 0) is None
    # past the parked car (5 m behind the ego at the fork) before it moves left
    assert pull_out(fork([0.0, 0.0, 0.0, 1.0, 2.0], -8.0, None), 0) is None
    assert describe(fork([0.0] * 8, 20.0, None), 0) == "does not pull out before the parked car"
