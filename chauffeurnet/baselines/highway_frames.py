"""The clone's picture of a highway-env scene: 84x84 grayscale, ego-centred, forward up.

CarRacing's clone sees the game's own pixels. Here the picture is our rasterizer's composite
(road, route, lane lines, lights, other cars with their last 1 s, the ego's past 8 s of poses,
the ego box; see rasterizer.viz) of the Scene the Recorder built, converted to gray and shrunk
from 200x200 px at 0.4 m/px (64 m ahead, 16 m behind) to 84x84 px (0.95 m/px). It is a
picture only: no vector of speeds or positions reaches the network. Rendering from Episodes
means the same function makes training frames from saved logs and live frames in closed loop.
"""

from __future__ import annotations

import cv2
import numpy as np

from chauffeurnet.data.episode import Episode
from rasterizer.frame import RasterConfig
from rasterizer.rasterizer import Rasterizer
from rasterizer.scene import Scene
from rasterizer.viz import to_rgb

FRAME_PX = 84


def make_rasterizer() -> Rasterizer:
    return Rasterizer(RasterConfig.cpu())


def scene_frame(rasterizer: Rasterizer, scene: Scene) -> np.ndarray:
    """uint8 [84, 84] grayscale picture of `scene`."""
    gray = cv2.cvtColor(to_rgb(rasterizer.render(scene)), cv2.COLOR_RGB2GRAY)  # [200, 200]
    # INTER_AREA averages: thin lane lines stay visible as dimmer pixels instead of vanishing.
    return cv2.resize(gray, (FRAME_PX, FRAME_PX), interpolation=cv2.INTER_AREA)


def episode_frames(rasterizer: Rasterizer, episode: Episode, indices: np.ndarray) -> np.ndarray:
    """uint8 [len(indices), 84, 84] pictures of the episode's frames `indices`."""
    cfg = rasterizer.config
    out = np.empty((len(indices), FRAME_PX, FRAME_PX), np.uint8)
    for k, i in enumerate(indices):
        out[k] = scene_frame(rasterizer, episode.scene(int(i), cfg.t_pose_s, cfg.t_scene_s, 0))
    return out


def network_input(frames_u8: np.ndarray) -> np.ndarray:
    """uint8 [N, 84, 84] -> float32 [N, 1, 84, 84] in [0, 1], what BCNet takes."""
    return (np.asarray(frames_u8, np.float32) / np.float32(255.0))[:, None]
