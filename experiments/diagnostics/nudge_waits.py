"""What the input shows when the expert waits behind a parked car: its frames in its lane within
the pull-out gap, by the nearest oncoming road user ahead (in the raster's view, beyond it, or
none) and whether it pulls out within the label horizon.

    python experiments/diagnostics/nudge_waits.py data/interactive [--preset cpu_far]

The expert pulls out only when the whole pass fits before an oncoming road user arrives, which
at 9-13 m/s means none within about 100-125 m; the raster shows 64 m ahead. Where no oncoming road
user is in view, the share of frames in which the expert still waits is what the input cannot
explain: a planner that sees a clear street learns that it goes there about as often as not.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np

from chauffeurnet.data.episode import Episode
from chauffeurnet.sim.expert import EgoVehicle
from experiments.diagnostics.fork_labels import ParkedCarScene, view_ahead_m
from rasterizer.frame import RasterConfig

IN_LANE_M = 0.3  # at most this far left of its starting line: still in its lane
PULLED_OUT_M = 0.5  # this far left of it at the horizon's end: pulling out


def nudge_waits(folder: Path, preset: str = "cpu") -> str:
    raster = RasterConfig.preset(preset)
    view_m, horizon = view_ahead_m(raster), raster.future_steps
    counts: dict[tuple[str, str], Counter] = {}
    for path in sorted(folder.glob("*.npz")):
        episode = Episode.load(path)
        if "parked" not in episode.agent_kinds:
            continue
        for i in range(episode.sample_from_frame, len(episode.ego) - horizon):
            scene = ParkedCarScene.at(episode, i)
            if (abs(scene.lateral_m) > IN_LANE_M
                    or not 0 < scene.parked_room_m < EgoVehicle.PULL_OUT_GAP_M):
                continue
            nearest_m = scene.oncoming_ahead_m
            view = ("in view" if nearest_m <= view_m else
                    "beyond view" if np.isfinite(nearest_m) else "none")
            goes = ParkedCarScene.at(episode, i + horizon).lateral_m > PULLED_OUT_M
            scenario = path.stem.rsplit("_", 1)[0]
            counts.setdefault((scenario, view), Counter())["pulls out" if goes else "waits"] += 1
    lines = [f"scenario oncoming_ahead(view {view_m:.0f} m) waits pulls_out"]
    for (scenario, view), moves in sorted(counts.items()):
        lines.append(f"{scenario} | {view} | {moves['waits']} {moves['pulls out']}")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a collection folder (data/interactive)")
    parser.add_argument("--preset", default="cpu", help="the raster preset whose view counts")
    args = parser.parse_args()
    print(nudge_waits(args.folder, args.preset), end="")


if __name__ == "__main__":
    main()
