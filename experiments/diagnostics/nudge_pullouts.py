"""Where a planner pulls out around the parked car: it drives the given seeds of a nudge scenario
in closed loop (with its checkpoint's evaluation settings), and for each seed this prints the
outcome and, at the first frame after the take-over where the ego is ``PULLED_OUT_M`` left of
its starting line, the nearest oncoming road user ahead, the bumper room left to the parked car
and the ego's speed; and the nearest oncoming road user 2 s earlier.

    PYTHONPATH=. python experiments/diagnostics/nudge_pullouts.py runs/m5_far/planner.pt \
        nudge-two-oncoming 109 111 114 116

The expert pulls out only with none within about 100-125 m (a pass from the creep speed at
1 m/s2, plus the oncoming car's 9-13 m/s meanwhile, plus 25 m): a pull-out with one in view
nearer than that is the planner's decision against what it sees.
"""

from __future__ import annotations

import argparse

from chauffeurnet.data.episode import Episode
from chauffeurnet.evaluation.outcomes import outcome
from chauffeurnet.evaluation.planners import make_planner, planner_rollout
from chauffeurnet.evaluation.rollout import run_rollout
from experiments.diagnostics.fork_labels import ParkedCarScene
from experiments.diagnostics.nudge_waits import PULLED_OUT_M

EARLIER_S = 2.0


def pull_out(episode: Episode, from_frame: int) -> tuple[int, ParkedCarScene] | None:
    """The first frame from ``from_frame`` on with the ego ``PULLED_OUT_M`` left of its starting
    line, before it is past the parked car, and the scene there; None if it never pulls out."""
    for i in range(from_frame, len(episode.ego)):
        scene = ParkedCarScene.at(episode, i)
        if scene.parked_past:
            return None
        if scene.lateral_m > PULLED_OUT_M:
            return i, scene
    return None


def describe(episode: Episode, from_frame: int) -> str:
    """One line: where the ego pulls out, per ``pull_out``."""
    found = pull_out(episode, from_frame)
    if found is None:
        return "does not pull out before the parked car"
    i, scene = found
    earlier = ParkedCarScene.at(episode, max(from_frame, i - round(EARLIER_S / episode.dt_s)))
    return (f"pulls out {(i - from_frame) * episode.dt_s:.1f} s after the take-over: oncoming "
            f"{scene.oncoming_ahead_m:.0f} m ahead ({earlier.oncoming_ahead_m:.0f} m "
            f"{EARLIER_S:.0f} s earlier), {scene.parked_room_m:.1f} m of room, "
            f"{episode.ego[i, 3]:.1f} m/s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("planner", help="a planner spec, e.g. models/chauffeurnet.pt")
    parser.add_argument("scenario", help="nudge or nudge-two-oncoming")
    parser.add_argument("seeds", nargs="+", type=int)
    args = parser.parse_args()
    config = planner_rollout(args.planner)
    for seed in args.seeds:
        rollout = run_rollout(args.scenario, seed, make_planner(args.planner), config)
        print(f"{args.scenario} {seed} | {outcome(rollout.trace)} | "
              f"{describe(rollout.episode, rollout.takeover_frame)}", flush=True)


if __name__ == "__main__":
    main()
