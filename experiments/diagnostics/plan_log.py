"""What a planner planned, replan by replan, in one closed-loop episode.

    python experiments/diagnostics/plan_log.py CHECKPOINT --scenario nudge --seed 102 \
        [--lookahead-s 0.6] [--every 5] [--lane-offsets] [--out log.txt]

The car is tracked with the controller settings the checkpoint carries, as ``chauffeurnet.evaluate``
tracks it (``--lookahead-s`` overrides its look-ahead), so the episode is the evaluated one.

One row per ``--every``-th replan after takeover: the ego's speed; its lane's speed limit, its
heading change since takeover, its lane offset and heading error (the outcome rules' lane fit);
and the plan in the agent frame at that moment: the path length through the waypoints, the
last waypoint (how far the plan reaches), the first waypoint, the last planned heading and the
first and last planned speeds. It shows what the outcome label does not: a plan that creeps,
zigzags around the car's own position, or turns less than the road. ``--lane-offsets`` adds
each waypoint's signed offset from its nearest lane centre (positive: left), the car's own
offset at the same times after the replan, as far as the episode goes (NaN beyond), then the
plan's: whether a drift starts in the plan or in the tracking.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from chauffeurnet.atomic import write_text_atomic
from chauffeurnet.evaluation.geometry import fit_to_lanes, plan_world
from chauffeurnet.evaluation.outcomes import outcome
from chauffeurnet.evaluation.planners import make_planner, planner_rollout
from chauffeurnet.evaluation.rollout import RolloutConfig, run_rollout
from chauffeurnet.planning.controller import ControllerConfig

HEADER = ("t_s speed_mps lane_limit_mps heading_change_deg lane_offset_m heading_error_deg "
          "path_length_m end_x_m end_y_m first_x_m first_y_m end_heading_deg first_speed_mps "
          "last_speed_mps")


def plan_log(checkpoint: str, scenario: str, seed: int, lookahead_s: float | None, every: int,
             lane_offsets: bool = False) -> str:
    given = {} if lookahead_s is None else {"lookahead_time_s": lookahead_s}
    config = planner_rollout(checkpoint, RolloutConfig(controller=ControllerConfig(**given)),
                             tuple(given))
    rollout = run_rollout(scenario, seed, make_planner(checkpoint), config)
    trace = rollout.trace
    fit = fit_to_lanes(trace.the_map, trace.ego[:, :3])
    steps = len(rollout.plans[0][1].waypoints_m) if rollout.plans else 0
    header = HEADER
    if lane_offsets:
        header += "".join(f" car_offset_{k}_m" for k in range(1, steps + 1))
        header += "".join(f" plan_offset_{k}_m" for k in range(1, steps + 1))
    lines = [f"# {checkpoint} on {scenario} seed {seed}: {outcome(trace)}", header]
    for n, (frame, plan) in enumerate(rollout.plans):
        k = frame - rollout.takeover_frame  # the trace starts at takeover
        if n % every or not 0 <= k < len(trace.times_s):
            continue
        ego = trace.ego[k]
        path = np.concatenate([np.zeros((1, 2)), plan.waypoints_m])
        length_m = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        heading_change = (ego[2] - trace.ego[0, 2] + np.pi) % (2 * np.pi) - np.pi
        values = [trace.times_s[k] - trace.times_s[0], ego[3], fit.speed_limit_mps[k],
                  np.degrees(heading_change), fit.lateral_m[k],
                  np.degrees(fit.heading_error_rad[k]), length_m, *plan.waypoints_m[-1],
                  *plan.waypoints_m[0], np.degrees(plan.headings_rad[-1]),
                  plan.speeds_mps[0], plan.speeds_mps[-1]]
        if lane_offsets:
            car = np.full(steps, np.nan)
            ahead = fit.lateral_m[k + 1 : k + 1 + steps]
            car[: len(ahead)] = ahead
            planned = fit_to_lanes(trace.the_map, plan_world(ego[:3], plan.waypoints_m))
            values += [*car, *planned.lateral_m]
        lines.append(" ".join(f"{v:.2f}" for v in values))
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("--scenario", default="nudge")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--lookahead-s", type=float, default=None,
                        help="the look-ahead (s); default: the one the checkpoint carries")
    parser.add_argument("--every", type=int, default=5, help="log every N-th replan (0.2 s each)")
    parser.add_argument("--lane-offsets", action="store_true",
                        help="add the car's and each waypoint's offset from the lane centre")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    text = plan_log(args.checkpoint, args.scenario, args.seed, args.lookahead_s, args.every,
                    args.lane_offsets)
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)


if __name__ == "__main__":
    main()
