"""Pictures of an input stack for people: one composite colour image and a per-channel mosaic.

Both return RGB (write them with ``cv2.cvtColor(image, cv2.COLOR_RGB2BGR)`` for ``cv2.imwrite``).
Composite colours (later entries drawn over earlier ones):
drivable area dark gray; route blue; centre lines mid gray; dashed boundaries light gray; solid
boundaries and stop lines white; light-controlled lanes tinted red / yellow / green by the
newest light frame; other agents green, older frames darker; past poses magenta; ego box cyan.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from rasterizer.map_layers import CENTRE_LINE, DASHED_LINE, SOLID_LINE, STOP_LINE
from rasterizer.rasterizer import LIGHT_LEVELS, stack_channel_names
from rasterizer.scene import LightState

DRIVABLE_RGB = (55, 55, 55)
ROUTE_RGB = (40, 70, 170)
CENTRE_RGB = (120, 120, 120)
DASHED_RGB = (185, 185, 185)
SOLID_RGB = (255, 255, 255)
LIGHT_RGB = {LIGHT_LEVELS[LightState.RED]: (230, 30, 30),
             LIGHT_LEVELS[LightState.YELLOW]: (230, 200, 0),
             LIGHT_LEVELS[LightState.GREEN]: (20, 190, 60)}
OBJECT_RGB = (60, 255, 60)
POSE_RGB = (255, 40, 255)
EGO_RGB = (0, 230, 255)


def _default_names(num_channels: int) -> list[str]:
    """The Rasterizer's channel order for a stack of ``num_channels`` (3 + T + 3 + T + 1)."""
    steps, remainder = divmod(num_channels - 7, 2)
    if steps < 1 or remainder:
        raise ValueError(f"{num_channels} channels is not a Rasterizer stack (3 + T + 3 + T + 1)")
    return stack_channel_names(steps, 0.2)  # ages only label; the order is what counts


def to_rgb(channels: np.ndarray, names: list[str] | None = None) -> np.ndarray:
    """Composite uint8 [H, W, 3] RGB of an input stack uint8 [C, H, W].

    ``names`` defaults to the Rasterizer's layout (dt 0.2 s); only the order matters.
    """
    names = _default_names(len(channels)) if names is None else names
    index = {name: k for k, name in enumerate(names)}
    lights = [channels[k] for k, n in enumerate(names) if n.startswith("lights_")]
    objects = [channels[k] for k, n in enumerate(names) if n.startswith("objects_")]
    road_r, road_g, road_b = channels[0], channels[1], channels[2]
    image = np.zeros((*channels.shape[1:], 3), np.uint8)

    def paint(mask: np.ndarray, rgb: tuple[int, int, int]) -> None:
        image[mask] = rgb

    paint(road_b > 0, DRIVABLE_RGB)
    if lights:
        newest = lights[-1]
        for level, rgb in LIGHT_RGB.items():
            paint(newest == level, tuple(int(0.45 * c) for c in rgb))
    paint(channels[index["route"]] > 0, ROUTE_RGB)
    paint(road_g == CENTRE_LINE, CENTRE_RGB)
    paint(road_r == DASHED_LINE, DASHED_RGB)
    paint(road_r == SOLID_LINE, SOLID_RGB)
    paint(road_g == STOP_LINE, SOLID_RGB)
    for t, frame in enumerate(objects):
        fade = (t + 1) / len(objects)
        paint(frame > 0, tuple(int(c * (0.35 + 0.65 * fade)) for c in OBJECT_RGB))
    paint(channels[index["past_poses"]] > 0, POSE_RGB)
    paint(channels[index["agent_box"]] > 0, EGO_RGB)
    return image


def mosaic(channels: np.ndarray, names: list[str]) -> np.ndarray:
    """Every channel of [C, H, W] as a gray tile with its name, in a near-square grid (RGB)."""
    count, height_px, width_px = channels.shape
    if len(names) != count:
        raise ValueError(f"{len(names)} names for {count} channels")
    columns = math.ceil(math.sqrt(count))
    rows = math.ceil(count / columns)
    gap_px = 4
    sheet_shape = (rows * (height_px + gap_px) + gap_px, columns * (width_px + gap_px) + gap_px, 3)
    sheet = np.full(sheet_shape, 90, np.uint8)
    font_scale = max(0.35, width_px / 500.0)
    for k in range(count):
        r, c = divmod(k, columns)
        top, left = gap_px + r * (height_px + gap_px), gap_px + c * (width_px + gap_px)
        tile = sheet[top : top + height_px, left : left + width_px]
        tile[:] = channels[k][..., None]
        cv2.putText(tile, names[k], (4, int(18 * font_scale / 0.8) + 2), cv2.FONT_HERSHEY_SIMPLEX,
                    font_scale, (255, 200, 0), 1, cv2.LINE_AA)
    return sheet
