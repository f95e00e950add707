"""experiments/diagnostics/oncoming_probe.py: the counterfactual inputs it plans on."""

from __future__ import annotations

import numpy as np

from experiments.diagnostics.oncoming_probe import with_nearest_oncoming_at, without_oncoming
from rasterizer.scene import Scene
from tests.helpers import straight_map


def street_scene() -> Scene:
    """The ego at the origin heading east; over 5 frames an oncoming car from 68 to 60 m ahead,
    a car ahead in our direction at 30 m and an oncoming car 20 m behind."""
    history = np.arange(5)[::-1]  # frames before the present, oldest first
    agents = np.zeros((5, 3, 5))
    agents[:, 0] = np.stack([60.0 + 2 * history, np.full(5, 4.0), np.full(5, np.pi),
                             np.full(5, 5.0), np.full(5, 2.0)], 1)
    agents[:, 1] = [30.0, 0.0, 0.0, 5.0, 2.0]
    agents[:, 2] = [-20.0, 4.0, np.pi, 5.0, 2.0]
    return Scene(straight_map(), np.zeros(3), 5.0, 5.0, 2.0, np.zeros((1, 3)),
                 agents=agents, agents_valid=np.ones((5, 3), bool))


def test_the_nearest_oncoming_car_ahead_moves_with_its_history_and_nothing_else_does():
    scene = street_scene()
    moved = with_nearest_oncoming_at(scene, 25.0)
    np.testing.assert_allclose(moved.agents[:, 0, 0], 25.0 + 2 * np.arange(5)[::-1])
    np.testing.assert_array_equal(moved.agents[:, 1:], scene.agents[:, 1:])
    np.testing.assert_array_equal(moved.agents[:, 0, 1:], scene.agents[:, 0, 1:])
    assert scene.agents[-1, 0, 0] == 60.0  # the original is left as it was


def test_removing_takes_every_oncoming_car_out_and_keeps_the_rest():
    removed = without_oncoming(street_scene())
    np.testing.assert_array_equal(removed.agents_valid.any(0), [False, True, False])
    assert with_nearest_oncoming_at(removed, 25.0) is None
