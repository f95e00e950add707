"""experiments/diagnostics/plan_log.py: one row per logged replan, in time order, with the
plan's figures."""

from __future__ import annotations

from itertools import pairwise

from experiments.diagnostics.plan_log import HEADER, plan_log


def test_plan_log_rows_follow_the_replans_of_a_constant_velocity_drive():
    text = plan_log("constant-velocity", "slow-car", seed=0, lookahead_s=0.4, every=5)
    lines = text.splitlines()
    assert lines[0].startswith("# constant-velocity on slow-car seed 0: ")
    assert lines[1] == HEADER
    rows = [[float(v) for v in line.split()] for line in lines[2:]]
    assert len(rows) >= 3 and all(len(row) == len(HEADER.split()) for row in rows)
    times = [row[0] for row in rows]
    assert times[0] == 0.0 and all(b - a == 1.0 for a, b in pairwise(times))  # 5 x 0.2 s
    speed, first_speed, last_speed = rows[0][1], rows[0][-2], rows[0][-1]
    assert first_speed == last_speed == speed  # a constant-velocity plan keeps today's speed


def test_lane_offsets_put_the_plan_where_the_car_then_drives():
    text = plan_log("constant-velocity", "slow-car", seed=0, lookahead_s=0.4, every=5,
                    lane_offsets=True)
    header = text.splitlines()[1].split()
    assert header[len(HEADER.split())] == "car_offset_1_m" and header[-1] == "plan_offset_10_m"
    rows = [[float(v) for v in line.split()] for line in text.splitlines()[2:]]
    assert all(len(row) == len(header) for row in rows)
    car_1, plan_1 = header.index("car_offset_1_m"), header.index("plan_offset_1_m")
    for row in rows[:-1]:  # the last replans' futures run past the episode's end
        # a constant-velocity plan on a straight lane is driven as planned
        assert abs(row[plan_1] - row[car_1]) < 0.1
