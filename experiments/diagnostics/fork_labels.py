"""What the expert teaches from the planner's own states around a parked car: the labels of an
aggregation round's forks where the planner has begun to pull out into the oncoming lane.

    python experiments/diagnostics/fork_labels.py runs/m5_oncoming/aggregated/round_0

Over the round's forks in streets with a parked car (nudge and its variants: straight streets,
so the lateral offset is taken across the first pose's heading), those where the ego stands
``--min-out-m``..``--max-out-m`` to the left of where it started: the expert's move over the
label horizon (back towards its lane, holding, or further out), by the nearest oncoming road
user ahead (none within the raster's view ahead, farther than ``--near-m``, or closer) and by
where the ego is: behind the parked car with room to abort into (the expert's ``ABORT_ROOM_M``,
bumper to bumper), close behind or beside it (less room, not yet past), or past it
(returning). A further-out label close to the parked car with an oncoming car in view teaches
the planner to press on into the oncoming lane in front of it.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from chauffeurnet.data.aggregation import ROUND_MANIFEST
from chauffeurnet.data.episode import Episode
from chauffeurnet.sim.expert import EgoVehicle
from chauffeurnet.sim.road import same_direction
from rasterizer.frame import RasterConfig

MOVES = ("back", "holds", "further out")
MOVE_M = 0.3  # a lateral move over the horizon smaller than this holds


def local_xy(points_xy: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """World points [..., 2] in the frame of ``origin`` (x, y, heading): x along it, y left."""
    c, s = np.cos(origin[2]), np.sin(origin[2])
    d = points_xy - origin[:2]
    return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], -1)


def driving_towards(headings_rad: np.ndarray, ego_heading_rad: float) -> np.ndarray:
    """[A] Whether each road user (headings [A]) drives towards the ego: not the same direction
    by the simulator's own test (``same_direction``, over 120 degrees apart)."""
    return ~np.vectorize(same_direction)(ego_heading_rad, headings_rad).astype(bool)


def view_ahead_m(raster: RasterConfig) -> float:
    """How far ahead of the ego the raster shows: the rows above it."""
    return raster.ego_pixel[1] * raster.pixel_size_m


@dataclass(frozen=True)
class ParkedCarScene:
    """Frame ``i`` of a street with a parked car, along the episode's first pose."""

    lateral_m: float  # the ego's offset left of where it started
    oncoming_ahead_m: float  # the nearest road user driving towards it, ahead; inf if none
    parked_room_m: float  # bumper to bumper to the parked car ahead, negative once alongside
    parked_past: bool  # the ego's rear is beyond the parked car's front

    @classmethod
    def at(cls, episode: Episode, i: int) -> ParkedCarScene:
        ego, agents, valid = episode.ego, episode.agents, episode.agents_valid
        origin = ego[0, :3]
        x_m, y_m = local_xy(ego[i, :2], origin)
        ahead = local_xy(agents[i, :, :2], origin)[:, 0] - x_m  # [A]
        towards = valid[i] & driving_towards(agents[i, :, 2], ego[i, 2]) & (ahead > -ego[i, 4])
        parked = episode.agent_kinds.index("parked")
        half_lengths_m = (ego[i, 4] + agents[i, parked, 4]) / 2
        return cls(float(y_m), float(ahead[towards].min()) if towards.any() else np.inf,
                   float(ahead[parked] - half_lengths_m), bool(ahead[parked] < -half_lengths_m))


def fork_label(episode: Episode, horizon: int, view_m: float, near_m: float,
               min_out_m: float, max_out_m: float) -> tuple[str, str, str] | None:
    """(oncoming, where, move) of one fork, or None when the ego is not pulling out there."""
    if "parked" not in episode.agent_kinds:
        return None
    i = episode.sample_from_frame
    scene = ParkedCarScene.at(episode, i)
    if not min_out_m <= scene.lateral_m <= max_out_m:
        return None
    later = ParkedCarScene.at(episode, min(i + horizon, len(episode.ego) - 1))
    moved_m = later.lateral_m - scene.lateral_m
    move = MOVES[0] if moved_m < -MOVE_M else MOVES[2] if moved_m > MOVE_M else MOVES[1]
    nearest_m = scene.oncoming_ahead_m
    oncoming = (f"none within {view_m:.0f} m" if nearest_m > view_m
                else f"{near_m:.0f}-{view_m:.0f} m" if nearest_m > near_m
                else f"under {near_m:.0f} m")
    where = ("behind, room to abort" if scene.parked_room_m >= EgoVehicle.ABORT_ROOM_M
             else "past it" if scene.parked_past else "close or beside")
    return oncoming, where, move


def fork_labels(round_dir: Path, near_m: float = 20.0, min_out_m: float = 0.8,
                max_out_m: float = 3.2, preset: str = "cpu") -> str:
    """The table of the round's pulled-out forks; "in view" by the raster ``preset``'s."""
    raster = RasterConfig.preset(preset)
    manifest = json.loads((round_dir / ROUND_MANIFEST).read_text())
    counts: dict[tuple[str, str, str], Counter] = {}
    for rollout in manifest["rollouts"]:
        for name in rollout["files"]:
            label = fork_label(Episode.load(round_dir / name), raster.future_steps,
                               view_ahead_m(raster), near_m, min_out_m, max_out_m)
            if label is not None:
                counts.setdefault((rollout["scenario"], *label[:2]), Counter())[label[2]] += 1
    lines = ["scenario oncoming_ahead ego " + " ".join(m.replace(" ", "_") for m in MOVES)]
    for (scenario, oncoming, where), moves in sorted(counts.items()):
        lines.append(f"{scenario} | {oncoming} | {where} | "
                     + " ".join(str(moves[m]) for m in MOVES))
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("round_dir", type=Path, help="a run's aggregated/round_N folder")
    parser.add_argument("--near-m", type=float, default=20.0)
    parser.add_argument("--min-out-m", type=float, default=0.8)
    parser.add_argument("--max-out-m", type=float, default=3.2)
    parser.add_argument("--preset", default="cpu", help="the raster preset whose view counts "
                        "as in view (the round's planner's: cpu_far for the m5_far runs)")
    args = parser.parse_args()
    print(fork_labels(args.round_dir, args.near_m, args.min_out_m, args.max_out_m,
                      args.preset), end="")


if __name__ == "__main__":
    main()
