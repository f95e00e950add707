"""How well the plan-tracking controller drives, per controller setting, on tuning seeds.

    python experiments/diagnostics/controller_tuning.py [--scenario recovery] [--seeds 100 120]
        [--checkpoint runs/m0/best.pt [--checkpoint ...]]
        [--out outputs/controller_tuning/recovery.md]

Two kinds of plans go through the closed loop with each setting: the expert's own logged future
("log replay": perfect plans, so what is left is the controller's error) and, with
--checkpoint, a trained ChauffeurNet's. Per setting: outcomes and the mean absolute lane offset
after the first 0.6 s of control. The seeds default to 100..119, disjoint from the evaluation
seeds 0..19, so that tuning does not fit the test.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch

from chauffeurnet.atomic import write_text_atomic
from chauffeurnet.evaluation.geometry import fit_to_lanes
from chauffeurnet.evaluation.outcomes import outcome
from chauffeurnet.evaluation.rollout import RolloutConfig, run_rollout
from chauffeurnet.planning.controller import ControllerConfig
from chauffeurnet.planning.log_replay import LogReplayPlanner

SETTINGS = {
    "0.8 s, centre path (the old default)": ControllerConfig(
        lookahead_time_s=0.8, min_lookahead_m=4.0, rear_axle_path=False),
    "0.8 s, rear-axle path": ControllerConfig(
        lookahead_time_s=0.8, min_lookahead_m=4.0, rear_axle_path=True),
    "0.6 s, rear-axle path": ControllerConfig(
        lookahead_time_s=0.6, min_lookahead_m=3.0, rear_axle_path=True),
    "0.4 s, centre path": ControllerConfig(rear_axle_path=False),
    "0.4 s, rear-axle path (the default)": ControllerConfig(),
    "0.4 s, rear-axle path from the path's tangent": ControllerConfig(rear_axle_headings="path"),
    "0.8 s, rear-axle path from the path's tangent": ControllerConfig(
        lookahead_time_s=0.8, min_lookahead_m=4.0, rear_axle_headings="path"),
}
TUNED = ("lookahead_time_s", "min_lookahead_m", "rear_axle_path", "rear_axle_headings")
SETTLE_FRAMES = 3  # 0.6 s at 5 Hz: the offset the scenario starts with is not the controller's


def mean_lane_offset_m(trace) -> float:
    fit = fit_to_lanes(trace.the_map, trace.ego[:, :3])
    return float(np.abs(fit.lateral_m[SETTLE_FRAMES:]).mean())


def drive(scenario: str, seeds: list[int], make_planner, setting: ControllerConfig
          ) -> tuple[Counter, float]:
    outcomes, offsets = Counter(), []
    for seed in seeds:
        planner = make_planner(seed)
        planner.reset(scenario, seed)
        trace = run_rollout(scenario, seed, planner, RolloutConfig(controller=setting)).trace
        outcomes[outcome(trace)] += 1
        offsets.append(mean_lane_offset_m(trace))
    return outcomes, float(np.mean(offsets))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="recovery")
    parser.add_argument("--seeds", type=int, nargs=2, default=[100, 120], metavar=("FROM", "TO"))
    parser.add_argument("--checkpoint", type=Path, action="append", default=[],
                        help="also drive this ChauffeurNet (repeat for several)")
    parser.add_argument("--out", type=Path, help="Markdown table to write")
    parser.add_argument("--skip-replay", action="store_true", help="only the checkpoint")
    args = parser.parse_args()
    torch.set_num_threads(1)
    seeds = list(range(*args.seeds))
    start = time.perf_counter()
    experts = {s: run_rollout(args.scenario, s, None) for s in seeds}
    expert_offset = np.mean([mean_lane_offset_m(r.trace) for r in experts.values()])
    drivers = {}
    if not args.skip_replay:
        drivers["log replay"] = lambda seed: LogReplayPlanner(experts[seed].episode)
    if args.checkpoint:
        from chauffeurnet.planning.chauffeurnet_planner import ChauffeurNetPlanner
    for checkpoint in args.checkpoint:
        model = ChauffeurNetPlanner(checkpoint)
        drivers[f"ChauffeurNet `{checkpoint}`"] = lambda seed, model=model: model
    lines = [f"{args.scenario}, seeds {seeds[0]}..{seeds[-1]}: the expert driving itself has a "
             f"mean lane offset of {expert_offset:.3f} m.", "",
             "| plans | controller setting | outcomes | mean lane offset |", "|---|---|---|---|"]
    for driver, make in drivers.items():
        for name, setting in SETTINGS.items():
            outcomes, offset_m = drive(args.scenario, seeds, make, setting)
            shown = ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items()))
            lines.append(f"| {driver} | {name} | {shown} | {offset_m:.3f} m |")
            print(lines[-1], flush=True)
    lines += ["", "Settings (the rest as `ControllerConfig`'s defaults):"]
    for name, setting in SETTINGS.items():
        lines.append(f"- {name}: {', '.join(f'{f}={asdict(setting)[f]}' for f in TUNED)}")
    lines += ["", f"Wall time {time.perf_counter() - start:.0f} s."]
    if args.out:
        write_text_atomic(args.out, "\n".join(lines) + "\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
