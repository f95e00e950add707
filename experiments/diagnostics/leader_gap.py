"""How a planner follows the road user ahead of it, and how close the expert's data ever gets.

    PYTHONPATH=. python experiments/diagnostics/leader_gap.py drive models/chauffeurnet.pt \
        stock/highway-v0 130 [--seconds 8]
    PYTHONPATH=. python experiments/diagnostics/leader_gap.py data data/interactive \
        --scenario stock_highway-v0 [--min-speed-mps 18]

``drive``: one closed-loop episode, frame by frame over its last seconds: the bumper gap to the
nearest road user ahead in the ego's lane, both speeds, and the speed the plan made at that
frame asks for at its end. ``data``: the frames of a collection folder's episodes of one
scenario at speed, by that gap (and how many close in on the leader by over 2 m/s).

The expert keeps IDM's time gap (1.8 s, ~40 m at 22 m/s), so its data holds few frames closer
than that at speed; a plan that keeps its speed while the gap closes shows a planner that has
never been taught what to do there.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from chauffeurnet.data.collection import list_episodes
from chauffeurnet.data.episode import Episode
from chauffeurnet.evaluation.planners import make_planner, planner_rollout
from chauffeurnet.evaluation.rollout import run_rollout
from experiments.diagnostics.fork_labels import local_xy

LANE_HALF_WIDTH_M = 2.0  # a road user whose centre lies this close across the ego's heading


@dataclass(frozen=True)
class Leader:
    gap_m: float  # bumper to bumper along the ego's heading
    speed_mps: float
    lateral_m: float  # its centre left of the ego's heading line


def leader_ahead(episode: Episode, i: int,
                 half_width_m: float = LANE_HALF_WIDTH_M) -> Leader | None:
    """The nearest road user ahead of the ego at frame ``i`` whose centre lies within
    ``half_width_m`` of the ego's heading line; None if there is none."""
    ego = episode.ego[i]
    xy = local_xy(episode.agents[i, :, :2], ego[:3])  # [A, 2]
    ahead = episode.agents_valid[i] & (xy[:, 0] > 0) & (np.abs(xy[:, 1]) < half_width_m)
    if not ahead.any():
        return None
    k = int(np.flatnonzero(ahead)[np.argmin(xy[ahead, 0])])
    gap_m = xy[k, 0] - (ego[4] + episode.agents[i, k, 4]) / 2
    return Leader(float(gap_m), float(episode.agents[i, k, 3]), float(xy[k, 1]))


def describe(episode: Episode, i: int, planned_end_mps: float | None) -> str:
    leader = leader_ahead(episode, i)
    line = f"t {i * episode.dt_s:5.1f} s  ego {episode.ego[i, 3]:5.2f} m/s"
    if leader is None:
        line += "  no road user ahead in its lane"
    else:
        line += (f"  gap {leader.gap_m:5.1f} m  leader {leader.speed_mps:5.2f} m/s "
                 f"({leader.lateral_m:+.2f} m across)")
    if planned_end_mps is not None:
        line += f"  plan's last speed {planned_end_mps:5.2f} m/s"
    return line


GAP_EDGES_M = (-np.inf, 10.0, 20.0, 30.0, 45.0, np.inf)
CLOSING_MPS = 2.0


def gap_table(episodes: list[Episode], min_speed_mps: float) -> str:
    """The frames at ``min_speed_mps`` or faster by the gap to the leader (``GAP_EDGES_M``)."""
    gaps, closing, fast = [], [], 0
    for episode in episodes:
        for i in np.flatnonzero(episode.ego[:, 3] >= min_speed_mps):
            fast += 1
            leader = leader_ahead(episode, int(i))
            if leader is not None:
                gaps.append(leader.gap_m)
                closing.append(episode.ego[i, 3] - leader.speed_mps > CLOSING_MPS)
    gaps_m, closes = np.array(gaps), np.array(closing, bool)
    lines = [f"{fast} frames at >= {min_speed_mps:g} m/s, {len(gaps_m)} with a road user ahead "
             "in the lane", "gap_m frames closing_over_2_mps"]
    for low, high in pairwise(GAP_EDGES_M):
        inside = (gaps_m >= low) & (gaps_m < high)
        name = (f"under {high:g}" if low == -np.inf else f"{low:g} and up" if high == np.inf
                else f"{low:g}-{high:g}")
        lines.append(f"{name} {int(inside.sum())} {int((inside & closes).sum())}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    modes = parser.add_subparsers(dest="mode", required=True)
    drive = modes.add_parser("drive", help="one closed-loop episode of a planner")
    drive.add_argument("planner", help="a ChauffeurNet checkpoint")
    drive.add_argument("scenario")
    drive.add_argument("seed", type=int)
    drive.add_argument("--seconds", type=float, default=8.0, help="the episode's last seconds")
    data = modes.add_parser("data", help="the frames of a collection folder")
    data.add_argument("folder")
    data.add_argument("--scenario", required=True, help="file name prefix, e.g. stock_highway-v0")
    data.add_argument("--min-speed-mps", type=float, default=18.0)
    args = parser.parse_args()
    if args.mode == "data":
        files = [p for p in list_episodes(args.folder)
                 if p.name.rsplit("_", 1)[0] == args.scenario]
        if not files:
            raise SystemExit(f"no episodes of {args.scenario} in {args.folder}")
        print(f"# {args.folder}: {len(files)} episodes of {args.scenario}")
        print(gap_table([Episode.load(p) for p in files], args.min_speed_mps))
        return
    rollout = run_rollout(args.scenario, args.seed, make_planner(args.planner),
                          planner_rollout(args.planner))
    episode = rollout.episode
    planned = {frame: float(plan.speeds_mps[-1]) for frame, plan in rollout.plans}
    first = max(rollout.takeover_frame, len(episode) - round(args.seconds / episode.dt_s))
    print(f"{args.scenario} {args.seed}: the road user ahead in the ego's lane, frame by frame")
    for i in range(first, len(episode)):
        print(describe(episode, i, planned.get(i)))


if __name__ == "__main__":
    main()
