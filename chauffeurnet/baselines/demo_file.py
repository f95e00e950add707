"""Demonstration files in the original format: (frames, actions) in one gzip-compressed pickle.

frames [T, 96, 96, 3] uint8 RGB, actions [T, 3] float32 [steering, throttle, brake].
"""

from __future__ import annotations

import gzip
import pickle
from pathlib import Path

import numpy as np

from chauffeurnet.atomic import atomic_path


def save_demonstrations(path: str | Path, frames: np.ndarray, actions: np.ndarray) -> None:
    """Writes atomically (temp name, then rename) so a killed run never leaves half a file."""
    frames, actions = _validated(np.asarray(frames), np.asarray(actions), str(path))
    with atomic_path(path) as tmp, gzip.open(tmp, "wb", compresslevel=6) as f:
        pickle.dump((frames, actions), f, protocol=pickle.HIGHEST_PROTOCOL)


def load_demonstrations(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(frames [T, 96, 96, 3] uint8, actions [T, 3] float32); a clear error on a bad file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"demonstration file not found: {path}")
    try:
        with gzip.open(path, "rb") as f:
            data = pickle.load(f)
    except (OSError, EOFError, pickle.UnpicklingError, ValueError) as e:
        raise ValueError(f"{path}: not a readable gzip-compressed pickle ({e})") from e
    if not (isinstance(data, tuple | list) and len(data) == 2):
        raise ValueError(f"{path}: expected a pair (frames, actions), got {type(data).__name__}")
    return _validated(np.asarray(data[0]), np.asarray(data[1]), str(path))


def _validated(frames: np.ndarray, actions: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    if frames.ndim != 4 or frames.shape[3] != 3 or frames.dtype != np.uint8:
        raise ValueError(f"{name}: frames must be [T, H, W, 3] uint8, got {frames.shape} "
                         f"{frames.dtype}")
    if actions.ndim != 2 or actions.shape[1] != 3:
        raise ValueError(f"{name}: actions must be [T, 3], got {actions.shape}")
    if len(frames) != len(actions):
        raise ValueError(f"{name}: {len(frames)} frames but {len(actions)} actions")
    return frames, actions.astype(np.float32, copy=False)
