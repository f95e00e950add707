"""Per-frame preprocessing, the same at training and play time (numpy and OpenCV only)."""

from __future__ import annotations

import cv2
import numpy as np

PAD_PX = 12  # left, top and right; none at the bottom
CROP_PX = 84


def preprocess_frames(frames: np.ndarray, keep_status_bar: bool = False) -> np.ndarray:
    """RGB frames [T, H, W, 3] uint8 -> [T, 1, 84, 84] float32 in [0, 1].

    grayscale -> pad 12 px left/top/right with black -> centre crop 84x84. On CarRacing's 96x96
    frames this keeps source rows 0..83 (dropping the status bar at the bottom, which would
    show the speed) and columns 6..89.

    `keep_status_bar` is not the baseline's preprocessing but a controlled experiment: the crop
    is taken from the bottom instead (source rows 12..95, the same columns), so the frame keeps
    the speed bar and loses the 12 farthest rows of road ahead.
    """
    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[3] != 3:
        raise ValueError(f"frames must be [T, H, W, 3], got {frames.shape}")
    t, h, w, _ = frames.shape
    if h + PAD_PX < CROP_PX or w + 2 * PAD_PX < CROP_PX:
        raise ValueError(f"frames of {h}x{w} px are too small for an {CROP_PX} px crop")
    out = np.empty((t, 1, CROP_PX, CROP_PX), dtype=np.float32)
    top = h + PAD_PX - CROP_PX if keep_status_bar else (h + PAD_PX - CROP_PX) // 2
    left = (w + 2 * PAD_PX - CROP_PX) // 2
    for i in range(t):
        gray = cv2.cvtColor(np.ascontiguousarray(frames[i]), cv2.COLOR_RGB2GRAY)  # [H, W]
        padded = cv2.copyMakeBorder(gray, PAD_PX, 0, PAD_PX, PAD_PX, cv2.BORDER_CONSTANT, value=0)
        out[i, 0] = padded[top:top + CROP_PX, left:left + CROP_PX] / np.float32(255.0)
    return out
