"""Simulation ticks per second with the neighbour search over nearby candidates
(chauffeurnet.sim.nearby) against the full search (every road user projected on every lane),
in the same process on the same seeds: the median of repeated runs and the ratio.

    python experiments/benchmarks/neighbour_search_speed.py [--ticks 100] [--repeats 3]
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import time
from unittest import mock

import gymnasium as gym
import numpy as np

import chauffeurnet  # noqa: F401  (registers the envs)
from chauffeurnet.sim import nearby
from chauffeurnet.sim.stock import adopt_stock_env, make_stock_env, step_stock

SCENARIOS = ("stock/highway-v0", "dense-highway", "busy-intersection")


def ticks_per_s(name: str, ticks: int, full_search: bool) -> float:
    """Expert-driven ticks per second of one scenario from seed 10000 (reset not timed)."""
    if name.startswith("stock/"):
        env = make_stock_env(name.removeprefix("stock/"), {"simulation_frequency": 10,
                                                          "policy_frequency": 10})
        env.reset(seed=10000)
        adopt_stock_env(env)
        if full_search:
            del env.unwrapped.road.neighbour_vehicles  # highway-env's own search

        def tick() -> None:
            step_stock(env, None, 1, 0.1)
    else:
        env = gym.make(f"chauffeurnet/{name}-v0", config={
            "ego": "expert", "simulation_frequency": 10, "policy_frequency": 10})
        env.reset(seed=10000)

        def tick() -> None:
            env.step(None)
    patch = (mock.patch.object(nearby, "maybe_on_lane", lambda lane, xy: np.ones(len(xy), bool))
             if full_search else contextlib.nullcontext())
    with patch:
        start = time.perf_counter()
        for _ in range(ticks):
            tick()
        return ticks / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"{'scenario':22s} {'full search':>14s} {'candidates':>14s} {'ratio':>7s}  "
          f"(ticks/s, median of {args.repeats})")
    for name in SCENARIOS:
        full = statistics.median(ticks_per_s(name, args.ticks, True) for _ in range(args.repeats))
        fast = statistics.median(ticks_per_s(name, args.ticks, False)
                                 for _ in range(args.repeats))
        print(f"{name:22s} {full:14.1f} {fast:14.1f} {fast / full:6.2f}x")


if __name__ == "__main__":
    main()
