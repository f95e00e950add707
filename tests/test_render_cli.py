"""``python -m chauffeurnet.render``: PNGs of chosen frames of a saved episode."""

from __future__ import annotations

from pathlib import Path

import cv2
import pytest
from hydra import compose, initialize_config_dir

from chauffeurnet.render import render_episode_frames
from rasterizer import RasterConfig
from rasterizer.viz import EGO_RGB, OBJECT_RGB
from tests.helpers import driving_episode

CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")


def test_render_episode_frames_writes_composite_and_mosaic(tmp_path: Path) -> None:
    path = driving_episode(frames=30).save(tmp_path / "ep.npz")
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        cfg = compose("render", overrides=[f"episode={path}", f"out={tmp_path / 'png'}",
                                           "frames=[0,-1]"])
    written = render_episode_frames(cfg.episode, list(cfg.frames), cfg.out, cfg.preset)
    names = sorted(p.name for p in written)
    assert names == ["ep_f0000_composite.png", "ep_f0000_mosaic.png",
                     "ep_f0029_composite.png", "ep_f0029_mosaic.png"]
    composite = cv2.cvtColor(cv2.imread(str(tmp_path / "png" / "ep_f0029_composite.png")),
                             cv2.COLOR_BGR2RGB)
    config = RasterConfig.cpu()
    assert composite.shape == (config.height_px, config.width_px, 3)
    u0, v0 = config.ego_pixel
    assert tuple(composite[v0, u0]) == EGO_RGB
    # the car in the lane to the ego's right (y = -4 m) shows right of the ego, not mirrored
    right = composite[:, u0 + 5 : u0 + 15]
    assert (right == OBJECT_RGB).all(-1).any() and not (composite[:, u0 - 15 : u0 - 5]
                                                          == OBJECT_RGB).all(-1).any()
    mosaic = cv2.imread(str(tmp_path / "png" / "ep_f0029_mosaic.png"))
    assert mosaic.shape[0] > 3 * config.height_px and mosaic.shape[1] > 4 * config.width_px


def test_bad_frame_index(tmp_path: Path) -> None:
    path = driving_episode(frames=5).save(tmp_path / "ep.npz")
    with pytest.raises(IndexError, match="frame 9"):
        render_episode_frames(path, [9], tmp_path, "cpu")
