"""Pictures of saved episodes: the composite input picture and the channel mosaic of frames.

    python -m chauffeurnet.render episode=PATH frames=[0,-1] out=DIR preset=cpu
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import hydra
import numpy as np
from omegaconf import DictConfig

from chauffeurnet.data.episode import Episode
from rasterizer import RasterConfig, Rasterizer
from rasterizer.viz import mosaic, to_rgb


def render_episode_frames(
    episode_path: str | Path,
    frames: Sequence[int],
    out_dir: str | Path,
    preset: str = "cpu",
    rotation_deg: float = 0.0,
) -> list[Path]:
    """Write ``<stem>_f<frame>_composite.png`` and ``_mosaic.png`` per frame; returns the paths."""
    episode = Episode.load(episode_path)
    config = RasterConfig.preset(preset)
    rasterizer = Rasterizer(config)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = Path(episode_path).stem
    written = []
    for frame in frames:
        if not -len(episode) <= int(frame) < len(episode):
            raise IndexError(f"frame {frame} out of range for {episode_path} "
                             f"({len(episode)} frames)")
        index = int(frame) % len(episode)
        scene = episode.scene(index, config.t_pose_s, config.t_scene_s, config.future_steps)
        channels = rasterizer.render(scene, rotation_rad=np.deg2rad(rotation_deg))
        for kind, image in (("composite", to_rgb(channels, rasterizer.channel_names)),
                            ("mosaic", mosaic(channels, rasterizer.channel_names))):
            path = out_dir / f"{stem}_f{index:04d}_{kind}.png"
            if not cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
                raise OSError(f"could not write {path}")
            written.append(path)
    return written


@hydra.main(config_path="../conf", config_name="render", version_base=None)
def main(cfg: DictConfig) -> None:
    for path in render_episode_frames(cfg.episode, list(cfg.frames), cfg.out, cfg.preset,
                                      float(cfg.rotation_deg)):
        print(path)


if __name__ == "__main__":
    main()
