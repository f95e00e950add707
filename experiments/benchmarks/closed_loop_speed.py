"""Closed-loop throughput: episodes per minute, and the share of time in simulation, rendering
and the model, for the ChauffeurNet planner against constant velocity (same process, same
seeds).

    python experiments/benchmarks/closed_loop_speed.py [--checkpoint PATH] [--episodes 3]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from chauffeurnet.evaluation.rollout import run_rollout
from chauffeurnet.planning.chauffeurnet_planner import ChauffeurNetPlanner
from chauffeurnet.planning.constant_velocity import ConstantVelocityPlanner

SCENARIOS = ("nudge", "recovery", "slow-car")
RESULTS = Path(__file__).resolve().parents[1] / "results"
DEFAULT_CHECKPOINT = RESULTS / "training" / "m2_cpu_best.pt"


def run(planner, episodes: int) -> dict[str, float]:
    totals = {"wall": 0.0, "simulation": 0.0, "planning": 0.0, "other": 0.0, "episodes": 0}
    for scenario in SCENARIOS:
        for seed in range(episodes):
            start = time.perf_counter()
            rollout = run_rollout(scenario, seed, planner)
            totals["wall"] += time.perf_counter() - start
            for key, value in rollout.wall_s.items():
                totals[key] += value
            totals["episodes"] += 1
    return totals


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", type=Path, default=DEFAULT_CHECKPOINT)
    parser.add_argument("--episodes", type=int, default=3, help="seeds per scenario")
    args = parser.parse_args()
    torch.set_num_threads(1)
    model = ChauffeurNetPlanner(args.checkpoint)
    results = {"constant-velocity": run(ConstantVelocityPlanner(), args.episodes),
               "chauffeurnet": run(model, args.episodes)}
    for name, r in results.items():
        per_min = 60.0 * r["episodes"] / r["wall"]
        shares = {k: r[k] / r["wall"] for k in ("simulation", "planning", "other")}
        print(f"{name:18s} {per_min:6.1f} episodes/min  simulation {shares['simulation']:5.1%}"
              f"  planning {shares['planning']:5.1%}  other {shares['other']:5.1%}")
    planning = results["chauffeurnet"]["planning"]
    print(f"chauffeurnet planning split: render {model.seconds['render'] / planning:5.1%}, "
          f"model {model.seconds['model'] / planning:5.1%}")
    ratio = results["constant-velocity"]["wall"] / results["chauffeurnet"]["wall"]
    print(f"chauffeurnet / constant velocity episodes per minute: {ratio:.2f}x")


if __name__ == "__main__":
    main()
