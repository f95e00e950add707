"""How much of the nudge expert's waiting has a cause the planner can see.

    python experiments/nudge_expert_waits.py [--seeds 0 20]

Drives the expert from the start on each seed and counts the frames (5 Hz) in which it stands
(under 1 m/s) in its own lane, and of those the frames with no oncoming car between 5 m behind
the ego and the raster's 64 m ahead (both presets show 64 m ahead). A planner shown such a
frame sees an empty street, so it cannot learn why the expert waits there.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import chauffeurnet  # noqa: F401  (registers the envs)
from chauffeurnet.sim.road import same_direction
from rasterizer.frame import RasterConfig

STANDING_MPS = 1.0
BEHIND_M = 5.0  # an oncoming car this close behind still counts as in sight


def sight_ahead_m() -> float:
    """How far ahead of the ego the cpu preset's raster reaches."""
    config = RasterConfig.cpu()
    return config.ego_pixel[1] * config.pixel_size_m


def nearest_oncoming_ahead_m(env) -> float:
    """Distance along the ego's heading to the nearest oncoming car not more than
    ``BEHIND_M`` behind it (inf when there is none)."""
    ego = env.unwrapped.vehicle
    forward = np.array([np.cos(ego.heading), np.sin(ego.heading)])
    ahead = [float(np.dot(v.position - ego.position, forward))
             for v in env.unwrapped.road.vehicles
             if v is not ego and not same_direction(ego.heading, v.heading)]
    return min((d for d in ahead if d > -BEHIND_M), default=np.inf)


def count_waits(seed: int, sight_m: float) -> tuple[int, int]:
    """(frames standing in its own lane, of them with no oncoming car in sight)."""
    env = gym.make("chauffeurnet/nudge-v0", config={"ego": "expert"})
    env.reset(seed=seed)
    ego = env.unwrapped.vehicle
    standing = blind = 0
    while True:
        _, _, terminated, truncated, _ = env.step(None)
        if ego.speed < STANDING_MPS and ego.lane_index == ("u0", "u1", 1):
            standing += 1
            blind += int(nearest_oncoming_ahead_m(env) > sight_m)
        if terminated or truncated:
            env.close()
            return standing, blind


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs=2, default=[0, 20], metavar=("FROM", "TO"))
    args = parser.parse_args()
    start = time.perf_counter()
    sight_m = sight_ahead_m()
    counts = np.array([count_waits(seed, sight_m) for seed in range(*args.seeds)])
    standing, blind = counts.sum(axis=0)
    print(f"nudge seeds {args.seeds[0]}..{args.seeds[1] - 1}: the expert stands in its lane "
          f"for {standing} frames; {blind} of them ({100 * blind / max(standing, 1):.0f} %) "
          f"with no oncoming car within {sight_m:.0f} m ahead or {BEHIND_M:.0f} m behind "
          f"({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
