"""experiments/diagnostics/bend_offset.py: the path's curvature, and the offset towards a bend's
outside, whichever way the road bends."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from chauffeurnet.evaluation.outcomes import Trace
from experiments.diagnostics.bend_offset import bend_offsets, path_curvature_per_m, seed_range
from rasterizer.scene import Lane, LightState, LineKind, MapData

RADIUS_M = 100.0


def arc_poses(radius_m: float, turn: int, frames: int = 60, speed_mps: float = 10.0) -> np.ndarray:
    """Poses [F, 6] along a circle of ``radius_m`` about (0, turn * RADIUS_M), starting at the
    origin heading east: turn +1 bends left, -1 right."""
    angle = speed_mps * 0.2 * np.arange(frames) / radius_m  # turned so far, either way
    x, y = radius_m * np.sin(angle), turn * (RADIUS_M - radius_m * np.cos(angle))
    n = frames
    return np.stack([x, y, turn * angle, np.full(n, speed_mps), np.full(n, 5.0),
                     np.full(n, 2.0)], 1)


def bend_trace(turn: int, driven_radius_m: float) -> Trace:
    centre = arc_poses(RADIUS_M, turn, frames=200)[:, :2]
    half = np.array([0.0, 2.0])
    lane = Lane("a->b:0", centre, centre + half, centre - half, LineKind.SOLID, LineKind.SOLID,
                4.0, 20.0)
    ego = arc_poses(driven_radius_m, turn)
    n = len(ego)
    return Trace("recovery", MapData("bend", (lane,), (), ()), centre, 0.2 * np.arange(n), ego,
                 np.zeros((n, 0, 6)), np.zeros((n, 0), bool), [],
                 np.full((n, 0), LightState.GREEN, np.uint8), crashed=False, offroad_ticks=0,
                 red_light_violations=0, arrived=False)


@pytest.mark.parametrize("turn", [1, -1])
def test_a_car_outside_the_lane_centre_is_wide_in_either_bend(turn):
    curvature = path_curvature_per_m(arc_poses(RADIUS_M, turn), 0.2)
    np.testing.assert_allclose(curvature[3:-3], turn / RADIUS_M, rtol=1e-3)
    wide = bend_offsets(bend_trace(turn, RADIUS_M + 0.6), seed=7, min_curvature_per_m=0.005,
                        settle_s=4.0)
    assert wide.wide_m == pytest.approx(0.6, abs=0.01) and wide.bend_share == 1.0
    assert wide.last_max_m == pytest.approx(0.6, abs=0.01) and wide.outcome == "stuck"
    inside = bend_offsets(bend_trace(turn, RADIUS_M - 0.3), seed=7, min_curvature_per_m=0.005,
                          settle_s=4.0)
    assert inside.wide_m == pytest.approx(-0.3, abs=0.01) and inside.outcome == "recover"


def test_seed_ranges_include_both_ends_and_refuse_others():
    assert seed_range("100..102") == [100, 101, 102]
    for bad in ("100", "5..3", "a..b"):
        with pytest.raises(argparse.ArgumentTypeError, match="--seeds"):
            seed_range(bad)
