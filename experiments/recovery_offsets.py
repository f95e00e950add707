"""Recovery in pictures: the lane offset over time, and what each model plans from an offset.

    python experiments/recovery_offsets.py CHECKPOINT [CHECKPOINT ...] --labels M0 M4 ...
        [--seeds 100 120] [--out experiments/results/recovery_rejoin/offsets.png]

Drives each checkpoint through the recovery scenario's seeds (default 100..119, the tuning
seeds, disjoint from the evaluation seeds 0..19) with the default controller and draws two
panels: the distance to the nearest lane centre over the closed loop (median and each episode;
the dashed line is the 0.5 m that ``recover`` allows over the last 2 s), and the plans' own
lateral return: for every plan made while the car was 0.4-1.0 m off a lane centre, the planned
offset at each waypoint divided by the offset at planning time (1 = no return, 0 = back on the
centre). Prints the outcomes, the medians it plots, and the mean signed offset towards the
inside of the curve over each episode's last 2 s (negative: the car holds the outside).
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import torch

from chauffeurnet.evaluation.geometry import fit_to_lanes, plan_world
from chauffeurnet.evaluation.outcomes import RECOVERED_LATERAL_M, RECOVERED_WINDOW_S, outcome
from chauffeurnet.evaluation.rollout import run_rollout
from chauffeurnet.planning.chauffeurnet_planner import ChauffeurNetPlanner
from chauffeurnet.training.plots import save_figure

OFFSET_BAND_M = (0.4, 1.0)  # plans made this far off a lane centre enter the right panel


def drive(checkpoint: Path, seeds: list[int]) -> dict:
    planner = ChauffeurNetPlanner(checkpoint)
    offsets, returns, inside_m, outcomes = [], [], [], Counter()
    for seed in seeds:
        planner.reset("recovery", seed)
        rollout = run_rollout("recovery", seed, planner)
        trace = rollout.trace
        outcomes[outcome(trace)] += 1
        lateral_m = fit_to_lanes(trace.the_map, trace.ego[:, :3]).lateral_m  # positive: left
        offsets.append(np.abs(lateral_m))
        turn = np.sign(np.unwrap(trace.ego[:, 2])[-1] - trace.ego[0, 2])  # +1: a left curve
        window = max(1, round(RECOVERED_WINDOW_S / trace.dt_s))  # the frames ``recover`` judges
        inside_m.append(float(turn * np.median(lateral_m[-window:])))
        for frame, plan in rollout.plans:
            origin = trace.ego[frame - rollout.takeover_frame, :3]
            poses = np.concatenate([origin[None], plan_world(origin, plan.waypoints_m)])
            lateral = fit_to_lanes(trace.the_map, poses).lateral_m  # [N + 1], nearest lane
            # A plan that crosses to the other lane changes which centre it is fitted to.
            if OFFSET_BAND_M[0] <= abs(lateral[0]) <= OFFSET_BAND_M[1] and np.all(
                    np.abs(lateral) < 1.75):
                returns.append(lateral[1:] / lateral[0])
    return {"offsets": offsets, "returns": np.array(returns), "outcomes": outcomes,
            "inside_m": float(np.mean(inside_m))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", type=Path, nargs="+")
    parser.add_argument("--labels", nargs="+", help="one per checkpoint")
    parser.add_argument("--seeds", type=int, nargs=2, default=[100, 120], metavar=("FROM", "TO"))
    parser.add_argument("--out", type=Path,
                        default=Path("experiments/results/recovery_rejoin/offsets.png"))
    args = parser.parse_args()
    labels = args.labels or [p.parent.name for p in args.checkpoints]
    if len(labels) != len(args.checkpoints):
        parser.error(f"--labels: {len(labels)} labels for {len(args.checkpoints)} checkpoints")
    torch.set_num_threads(1)
    seeds = list(range(*args.seeds))
    fig, (ax_time, ax_plan) = plt.subplots(1, 2, figsize=(12, 4.5))
    colours = plt.cm.tab10.colors
    for k, (label, checkpoint) in enumerate(zip(labels, args.checkpoints, strict=True)):
        colour = colours[k % len(colours)]
        result = drive(checkpoint, seeds)
        frames = max(len(o) for o in result["offsets"])
        padded = np.full((len(seeds), frames), np.nan)
        for row, offset in zip(padded, result["offsets"], strict=True):
            row[: len(offset)] = offset
        t_s = 0.2 * np.arange(frames)
        for row in padded:
            ax_time.plot(t_s, row, color=colour, alpha=0.15, lw=0.8)
        median = np.nanmedian(padded, 0)
        shown = ", ".join(f"{k} {v}" for k, v in sorted(result["outcomes"].items()))
        ax_time.plot(t_s, median, color=colour, lw=2.2, label=f"{label} ({shown})")
        mean_return = result["returns"].mean(0)
        waypoint_s = 0.2 * np.arange(1, len(mean_return) + 1)
        ax_plan.plot(waypoint_s, mean_return, "o-", color=colour,
                     label=f"{label} ({len(result['returns'])} plans)")
        print(f"{label}: {shown}; median offset at 2, 4, 6 s: "
              f"{np.round(median[[10, 20, 30]], 2).tolist()} m; planned offset / offset now, "
              f"w0..w9: {np.round(mean_return, 2).tolist()}; offset towards the curve's inside "
              f"over the last 2 s: {result['inside_m']:+.2f} m", flush=True)
    ax_time.axhline(RECOVERED_LATERAL_M, color="k", ls="--", lw=1)
    ax_time.set(xlabel="time since takeover (s)", ylabel="distance to the nearest lane centre (m)",
                title=f"recovery seeds {seeds[0]}..{seeds[-1]}: median and each episode",
                ylim=(0, 2.0))
    ax_time.legend(fontsize=8)
    ax_plan.axhline(0.0, color="k", lw=0.8)
    ax_plan.set(xlabel="waypoint time ahead (s)", ylabel="planned offset / offset at planning",
                title=f"plans made {OFFSET_BAND_M[0]}-{OFFSET_BAND_M[1]} m off a lane centre")
    ax_plan.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
