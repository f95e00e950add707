"""experiments/diagnostics/leader_gap.py: the road user ahead in the ego's lane."""

from __future__ import annotations

import pytest

from experiments.diagnostics.leader_gap import describe, gap_table, leader_ahead
from tests.helpers import driving_episode


def test_the_leader_is_the_nearest_road_user_ahead_in_the_lane_only():
    # the ego drives east at 10 m/s; two cars drive in the lane to its right (4 m across) and
    # a standing car appears 60 m ahead of the start, in its lane, from frame 20 on
    episode = driving_episode(frames=40)
    assert leader_ahead(episode, 10) is None
    leader = leader_ahead(episode, 20)
    assert leader.gap_m == pytest.approx(60.0 - 10 * 0.2 * 20 - 5.0)
    assert leader.speed_mps == 0.0 and leader.lateral_m == pytest.approx(0.0)
    # once the ego is past it, it is behind and no longer a leader
    assert leader_ahead(episode, 39) is None


def test_a_frame_reads_gap_speeds_and_the_plan():
    episode = driving_episode(frames=40)
    line = describe(episode, 20, 9.5)
    assert "gap  15.0 m" in line and "leader  0.00 m/s" in line and "last speed  9.50" in line
    assert "no road user ahead" in describe(episode, 10, None)


def test_the_data_table_counts_frames_at_speed_by_gap():
    # 40 frames at 10 m/s; the standing car ahead from frame 20 (gap 15 m) to 29 (-3 m: alongside)
    table = gap_table([driving_episode(frames=40)], min_speed_mps=10.0).splitlines()
    assert table[0].startswith("40 frames at >= 10 m/s, 10 with a road user ahead")
    assert table[2:4] == ["under 10 7 7", "10-20 3 3"] and table[-1] == "45 and up 0 0"
    assert gap_table([driving_episode(frames=40)], min_speed_mps=11.0).startswith("0 frames")
