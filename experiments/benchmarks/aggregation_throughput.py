"""Closed-loop data aggregation throughput: labelled samples per second per scenario.

    python experiments/benchmarks/aggregation_throughput.py [--planner models/chauffeurnet.pt] \
        [--scenarios nudge stock/highway-v0 ...] [--seeds 2] [--repeats 3] [--fork-every-s 1.0]

Per scenario and seed it times one aggregation rollout (the planner drives, the expert labels a
fork every ``--fork-every-s``; chauffeurnet.data.aggregation) and, as the baseline in the same
process, the same closed-loop rollout without forks; the median of ``--repeats`` runs each. It
prints samples per second of the aggregation stage, the rollout's own frames per second, and the
ratio of the two wall times (what the forks cost on top of the rollout).
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from chauffeurnet.data.aggregation import AggregationConfig, aggregate_rollout
from chauffeurnet.evaluation.planners import make_planner, planner_rollout
from chauffeurnet.evaluation.rollout import run_rollout
from rasterizer.frame import RasterConfig

DEFAULT_SCENARIOS = ["nudge", "signalized-intersection", "stock/highway-v0", "stock/merge-v0",
                     "stock/roundabout-v0", "stock/intersection-v1", "busy-intersection"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--planner", default="models/chauffeurnet.pt")
    parser.add_argument("--scenarios", nargs="+", default=DEFAULT_SCENARIOS)
    parser.add_argument("--seeds", type=int, default=2, help="training seeds 5000..")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--fork-every-s", type=float, default=1.0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    driver = make_planner(args.planner)
    rollout = planner_rollout(args.planner)
    raster = RasterConfig(**torch.load(args.planner, weights_only=False)["raster"])
    config = AggregationConfig(fork_every_s=args.fork_every_s, future_steps=raster.future_steps,
                               history_s=raster.t_pose_s)
    print(f"{'scenario':24s} {'samples/s':>10s} {'samples':>8s} {'rollout frames/s':>17s} "
          f"{'aggregation / rollout wall':>27s}")
    for scenario in args.scenarios:
        samples, agg_s, roll_s, frames = 0, 0.0, 0.0, 0
        for seed in range(5000, 5000 + args.seeds):
            agg, plain = [], []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                forks = aggregate_rollout(scenario, seed, driver, rollout, config)
                agg.append(time.perf_counter() - t0)
                driver.reset(scenario, seed)
                t0 = time.perf_counter()
                episode = run_rollout(scenario, seed, driver, rollout).episode
                plain.append(time.perf_counter() - t0)
            samples += len(forks.episodes) * config.samples_per_fork
            frames += len(episode)
            agg_s += statistics.median(agg)
            roll_s += statistics.median(plain)
        print(f"{scenario:24s} {samples / agg_s:10.2f} {samples:8d} {frames / roll_s:17.1f} "
              f"{agg_s / roll_s:27.2f}")


if __name__ == "__main__":
    main()
