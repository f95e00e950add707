"""Pictures of aggregated forks: what the planner saw at each fork and what the expert did next.

    python experiments/diagnostics/fork_pictures.py RUN/aggregated/round_0 --out forks.png \
        [--count 8] [--preset cpu]

One tile per fork (the first ``--count`` files in name order, or those named by ``--files``):
the composite raster at the fork's frame (the planner's past poses in cyan) with the expert's
labelled future waypoints in magenta, titled with the file and whether the fork was off the road.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import cv2
import numpy as np

from chauffeurnet.atomic import atomic_path
from chauffeurnet.data.episode import Episode
from rasterizer.frame import RasterConfig
from rasterizer.rasterizer import Rasterizer
from rasterizer.viz import to_rgb

TILE_PX = 320


def fork_tile(rasterizer: Rasterizer, path: Path) -> np.ndarray:
    episode = Episode.load(path)
    config = rasterizer.config
    i = episode.sample_from_frame
    scene = episode.scene(i, config.t_pose_s, config.t_scene_s, config.future_steps)
    picture = to_rgb(rasterizer.render(scene))  # [H, W, 3]
    scale = TILE_PX / config.height_px
    picture = cv2.resize(picture, (round(config.width_px * scale), TILE_PX),
                         interpolation=cv2.INTER_NEAREST)
    targets = rasterizer.render_targets(scene)
    for (col, row), valid in zip(targets.waypoints_px, targets.valid, strict=True):
        if valid:
            cv2.circle(picture, (round(col * scale), round(row * scale)), 3, (255, 0, 255), -1,
                       cv2.LINE_AA)
    title = f"{path.stem}{' offroad' if episode.offroad[i] else ''}"
    cv2.putText(picture, title, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 200, 0), 1,
                cv2.LINE_AA)
    return picture


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("round_dir", type=Path)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--count", type=int, default=8)
    parser.add_argument("--files", nargs="*", default=None, help="file names in round_dir")
    parser.add_argument("--preset", default="cpu")
    args = parser.parse_args()
    paths = ([args.round_dir / name for name in args.files] if args.files
             else sorted(args.round_dir.glob("*.npz"))[: args.count])
    if not paths:
        raise SystemExit(f"{args.round_dir}: no fork episodes (*.npz)")
    rasterizer = Rasterizer(RasterConfig.preset(args.preset))
    tiles = [fork_tile(rasterizer, p) for p in paths]
    columns = min(4, len(tiles))
    rows = math.ceil(len(tiles) / columns)
    sheet = np.full((rows * TILE_PX, columns * TILE_PX, 3), 90, np.uint8)
    for k, tile in enumerate(tiles):
        r, c = divmod(k, columns)
        sheet[r * TILE_PX:(r + 1) * TILE_PX, c * TILE_PX:c * TILE_PX + tile.shape[1]] = tile
    with atomic_path(args.out, suffix=args.out.suffix) as tmp:
        cv2.imwrite(str(tmp), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    print(f"{args.out}: {len(tiles)} forks")


if __name__ == "__main__":
    main()
