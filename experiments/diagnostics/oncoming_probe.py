"""How a planner's plan behind the parked car depends on the oncoming car: drive a nudge seed in
closed loop and, at the frames before it pulls out (``nudge_pullouts.pull_out``), plan again on
the same input with the nearest oncoming road user removed or moved to given distances ahead
(its whole history shifted along the ego's heading). Prints the plan's last waypoint (agent
frame: forward, left; metres) and last speed for each.

    PYTHONPATH=. python experiments/diagnostics/oncoming_probe.py runs/m5_far/planner.pt \
        nudge-two-oncoming 109 [--distances 25 35 50]

A plan that stands (last waypoint within a few decimetres) with the car near and creeps out with
it further tells at what distance the planner takes an oncoming car for a reason to wait; the
expert waits for any within about 100-125 m.
"""

from __future__ import annotations

import argparse
import copy

import numpy as np

from chauffeurnet.evaluation.planners import make_planner, planner_rollout
from chauffeurnet.evaluation.rollout import run_rollout
from experiments.diagnostics.fork_labels import ParkedCarScene, driving_towards
from experiments.diagnostics.nudge_pullouts import pull_out
from rasterizer.scene import Scene

FRAMES_BEFORE = 14  # probe this many frames (5 Hz) before the pull-out, every second one


def oncoming_slots(scene: Scene) -> np.ndarray:
    """Slots [A] of the road users driving towards the ego at the present frame."""
    present, valid = scene.agents[-1], scene.agents_valid[-1]
    return valid & driving_towards(present[:, 2], scene.ego_pose[2])


def without_oncoming(scene: Scene) -> Scene:
    """``scene`` with every road user driving towards the ego gone from its history."""
    edited = copy.deepcopy(scene)
    edited.agents_valid[:, oncoming_slots(scene)] = False
    return edited


def with_nearest_oncoming_at(scene: Scene, distance_m: float) -> Scene | None:
    """``scene`` with the nearest road user driving towards the ego (and not behind it) moved,
    its whole history alike, to ``distance_m`` ahead along the ego's heading; None if none."""
    forward = np.array([np.cos(scene.ego_pose[2]), np.sin(scene.ego_pose[2])])
    ahead_m = (scene.agents[-1, :, :2] - scene.ego_pose[:2]) @ forward  # [A]
    candidates = np.where(oncoming_slots(scene) & (ahead_m > -scene.ego_length_m), ahead_m,
                          np.inf)
    slot = int(np.argmin(candidates))
    if not np.isfinite(candidates[slot]):
        return None
    edited = copy.deepcopy(scene)
    edited.agents[:, slot, :2] += (distance_m - ahead_m[slot]) * forward
    return edited


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("planner", help="a ChauffeurNet checkpoint")
    parser.add_argument("scenario", help="nudge or nudge-two-oncoming")
    parser.add_argument("seed", type=int)
    parser.add_argument("--distances", type=float, nargs="+", default=[25.0, 35.0, 50.0])
    args = parser.parse_args()
    driver = make_planner(args.planner)
    rollout = run_rollout(args.scenario, args.seed, driver, planner_rollout(args.planner))
    episode = rollout.episode
    found = pull_out(episode, rollout.takeover_frame)
    if found is None:
        print(f"{args.scenario} {args.seed}: no pull-out before the parked car")
        return
    first = max(rollout.takeover_frame, found[0] - FRAMES_BEFORE)
    print(f"{args.scenario} {args.seed}: the plan's last waypoint (forward, left m) and speed "
          f"(m/s), as driven and with the nearest oncoming road user moved")
    for i in range(first, found[0] + 1, 2):
        scene, here = episode.scene(i), ParkedCarScene.at(episode, i)
        edits = {"as driven": scene, "removed": without_oncoming(scene)}
        edits.update({f"at {d:.0f} m": with_nearest_oncoming_at(scene, d) for d in args.distances})
        cells = []
        for name, edited in edits.items():
            if edited is not None:
                plan = driver.plan(edited)
                end = plan.waypoints_m[-1]
                cells.append(f"{name} ({end[0]:.1f}, {end[1]:.1f}) {plan.speeds_mps[-1]:.1f}")
        print(f"frame {i} (left {here.lateral_m:.2f} m, oncoming {here.oncoming_ahead_m:.0f} m): "
              + " | ".join(cells), flush=True)


if __name__ == "__main__":
    main()
