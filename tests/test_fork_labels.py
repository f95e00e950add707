"""experiments/diagnostics/fork_labels.py and nudge_waits.py: around a parked car, what the
expert does (from the planner's states in a round's forks, and in its own data), sorted by what
the input could see."""

from __future__ import annotations

import json

import numpy as np

from chauffeurnet.data.aggregation import ROUND_MANIFEST
from chauffeurnet.data.episode import Episode, Frame
from experiments.diagnostics.fork_labels import fork_labels
from experiments.diagnostics.nudge_waits import nudge_waits
from tests.helpers import straight_map


def fork(lateral_m: list[float], parked_ahead_m: float, oncoming_ahead_m: float | None,
         fork_frame: int = 2) -> Episode:
    """The ego drives east at 5 m/s with the given lateral offsets (left positive), a parked
    car ``parked_ahead_m`` ahead of its fork position and, if given, a car driving west
    ``oncoming_ahead_m`` ahead of it at the fork."""
    episode = Episode(straight_map(), np.array([[0.0, 0.0], [200.0, 0.0]]), 0.2, "nudge", 0)
    episode.sample_from_frame = fork_frame
    fork_x = 1.0 * fork_frame
    for i, y in enumerate(lateral_m):
        rows, ids, kinds = [[fork_x + parked_ahead_m, 0.0, 0.0, 0.0, 5.0, 2.0]], [1], ["parked"]
        if oncoming_ahead_m is not None:
            x = fork_x + oncoming_ahead_m - 2.0 * (i - fork_frame)
            rows.append([x, 4.0, np.pi, 10.0, 5.0, 2.0])
            ids.append(2)
            kinds.append("car")
        episode.append(Frame(0.2 * i, np.array([1.0 * i, y, 0.0, 5.0, 5.0, 2.0]), np.zeros(2),
                             np.array(ids), kinds, np.array(rows), np.zeros(1, np.uint8)))
    return episode


def test_forks_are_counted_by_the_oncoming_car_in_view_and_the_room_to_abort(tmp_path):
    out = [0.0, 1.0] + [2.0 + 0.1 * k for k in range(11)]  # pulled out 2 m, 1 m further
    back = [0.0, 1.0] + [2.0 - 0.15 * k for k in range(11)]  # pulled out 2 m, 1.5 m back
    hold = [0.0, 1.0] + [1.0] * 11
    forks = {"f1.npz": fork(out, 6.0, 12.0), "f2.npz": fork(out, 4.0, 15.0),
             "f3.npz": fork(back, 30.0, None), "f4.npz": fork(hold, -8.0, 40.0),
             "f5.npz": fork([0.0] * 13, 10.0, 12.0)}  # not pulled out: left out
    for name, episode in forks.items():
        episode.save(tmp_path / name)
    (tmp_path / ROUND_MANIFEST).write_text(json.dumps(
        {"rollouts": [{"scenario": "nudge", "files": sorted(forks)}]}))
    lines = fork_labels(tmp_path).splitlines()
    assert lines[0] == "scenario oncoming_ahead ego back holds further_out"
    assert sorted(lines[1:]) == ["nudge | 20-64 m | past it | 0 1 0",
                                 "nudge | none within 64 m | behind, room to abort | 1 0 0",
                                 "nudge | under 20 m | close or beside | 0 0 2"]


def street(ego_y_m: list[float], oncoming_ahead_m: float | None) -> Episode:
    """The ego stands at x = 0 (lateral offsets as given), a parked car 15 m ahead (10 m of
    bumper room) and, if given, a car driving west at 10 m/s from ``oncoming_ahead_m``."""
    episode = Episode(straight_map(), np.array([[0.0, 0.0], [200.0, 0.0]]), 0.2, "nudge", 0)
    for i, y in enumerate(ego_y_m):
        rows, ids, kinds = [[15.0, 0.0, 0.0, 0.0, 5.0, 2.0]], [1], ["parked"]
        if oncoming_ahead_m is not None:
            rows.append([oncoming_ahead_m - 2.0 * i, 4.0, np.pi, 10.0, 5.0, 2.0])
            ids.append(2)
            kinds.append("car")
        episode.append(Frame(0.2 * i, np.array([0.0, y, 0.0, 0.0, 5.0, 2.0]), np.zeros(2),
                             np.array(ids), kinds, np.array(rows), np.zeros(1, np.uint8)))
    return episode


def test_the_expert_waiting_with_nothing_in_view_is_told_apart_from_waiting_for_a_car(tmp_path):
    street([0.0] * 20, 100.0).save(tmp_path / "nudge_000000.npz")  # waits, the car beyond view
    street([0.0] * 20, 30.0).save(tmp_path / "nudge_000001.npz")  # waits, the car in view
    street([0.0] * 12 + [1.0] * 8, None).save(tmp_path / "nudge_000002.npz")  # goes at frame 12
    lines = nudge_waits(tmp_path).splitlines()
    assert lines[0] == "scenario oncoming_ahead(view 64 m) waits pulls_out"
    # frames 0..9 have a full horizon; in the third street those from 2 on pull out within it
    assert lines[1:] == ["nudge | beyond view | 10 0", "nudge | in view | 10 0",
                         "nudge | none | 2 8"]
