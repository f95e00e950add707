"""How the training data's stationary filter treats the expert's waits, per scenario.

    python experiments/diagnostics/standing_frames.py data/interactive [--keep 0.1]

Over every frame a sample can come from (a full future ahead): the frames where the expert
stands (the filter's own test, ``chauffeurnet.data.dataset.standing_mask``), how many a
thinning to ``--keep`` keeps, and the frames that are as slow but whose future moves: the last
moments of a wait, which the filter never thins. Among slow frames, their share is what a
planner learns of how often a wait ends within the horizon: thinned (``moving_share_thinned``)
and with every standing frame kept (``moving_share_all``). The ``*_at_light`` columns count the
same for frames a red or yellow light holds; ``released`` counts those whose light turns green
within the horizon, the frames ``data.drop_light_releases`` leaves out.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

from chauffeurnet.data.dataset import SampleConfig, keep_stationary, standing_mask
from chauffeurnet.data.episode import Episode
from chauffeurnet.data.lights import held_by_light, released_by_light_mask, signalled_stops
from rasterizer.frame import RasterConfig

COLUMNS = ("frames", "standing", "kept", "moving", "standing_at_light", "kept_at_light",
           "moving_at_light", "released")


def share(moving: int, standing: int) -> str:
    return f"{moving / (moving + standing):.2f}" if moving + standing else "-"


def standing_frames(folder: Path, keep: float,
                    future_steps: int = RasterConfig.preset("cpu").future_steps) -> str:
    slow_mps = SampleConfig().stationary_speed_mps
    counts: dict[str, Counter] = {}
    for path in sorted(folder.glob("*.npz")):
        episode = Episode.load(path)
        stops = signalled_stops(episode.map)
        count = counts.setdefault(path.stem.rsplit("_", 1)[0], Counter())
        ego = episode.ego  # [F, 6]
        standing = standing_mask(ego, future_steps, slow_mps)
        released = released_by_light_mask(ego, episode.light_states, stops, future_steps)
        for i in range(episode.sample_from_frame, len(episode) - future_steps):
            count["frames"] += 1
            count["released"] += int(released[i])
            if ego[i, 3] >= slow_mps:
                continue
            at_light = held_by_light(ego[i, :3], episode.light_states[i], stops)
            suffixes = ("", "_at_light") if at_light else ("",)
            if standing[i]:
                kept = keep_stationary(path.name, i, keep)
                for suffix in suffixes:
                    count["standing" + suffix] += 1
                    count["kept" + suffix] += kept
            else:
                for suffix in suffixes:
                    count["moving" + suffix] += 1
    lines = ["scenario " + " ".join(COLUMNS) + " moving_share_thinned moving_share_all "
             "at_light_thinned at_light_all"]
    for name, c in counts.items():
        lines.append(f"{name} " + " ".join(str(c[k]) for k in COLUMNS) + " "
                     f"{share(c['moving'], c['kept'])} {share(c['moving'], c['standing'])} "
                     f"{share(c['moving_at_light'], c['kept_at_light'])} "
                     f"{share(c['moving_at_light'], c['standing_at_light'])}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a folder of collected episodes (*.npz)")
    parser.add_argument("--keep", type=float, default=SampleConfig().stationary_keep_fraction,
                        help="the thinning's stationary_keep_fraction")
    args = parser.parse_args()
    if not args.folder.is_dir():
        parser.error(f"{args.folder} is not a folder of episodes")
    print(standing_frames(args.folder, args.keep))


if __name__ == "__main__":
    main()
