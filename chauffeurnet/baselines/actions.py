"""The 7 key combinations of the baseline and the mapping between actions and class labels.

An action is [steering, throttle, brake]: steering in [-1, 1] (-1 steers left in Gymnasium),
throttle and brake in [0, 1].
"""

from __future__ import annotations

import numpy as np

# Class index -> canonical key combination [steering, throttle, brake]. The order is the
# baseline's: coast, accelerate, brake, left, left+brake, right, right+brake.
CLASS_NAMES: tuple[str, ...] = (
    "coast", "accelerate", "brake", "left", "left+brake", "right", "right+brake",
)
CLASS_ACTIONS = np.array(
    [
        [0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [-1.0, 0.0, 0.0],
        [-1.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
        [1.0, 0.0, 1.0],
    ],
    dtype=np.float32,
)  # [7, 3]
NUM_CLASSES = len(CLASS_NAMES)
COAST, ACCELERATE, BRAKE, LEFT, LEFT_BRAKE, RIGHT, RIGHT_BRAKE = range(NUM_CLASSES)
BRAKING_CLASSES: tuple[int, ...] = (BRAKE, LEFT_BRAKE, RIGHT_BRAKE)

# A predicted brake is applied at this power, not 1: full brake (>= 0.9) locks the wheels.
PLAY_BRAKE_POWER = 0.3

# Thresholds that read a continuous action as a key press.
# Steering: nearest of {-1, 0, 1}, so the key counts from half deflection.
STEER_THRESHOLD = 0.5
# Throttle: nearest of {0, 1}.
THROTTLE_THRESHOLD = 0.5
# Brake: well below PLAY_BRAKE_POWER, so that an action played at 0.3 reads back as a brake
# (class -> action -> class is the identity) and any deliberate press counts.
BRAKE_THRESHOLD = 0.15


def action_to_class(actions: np.ndarray) -> np.ndarray:
    """Class labels [T] int64 of actions [T, 3] (or one action [3] -> a 0-d array).

    Brake wins over throttle (both pressed is a stop), and steering wins over throttle
    (accelerating while steering is not a class: the steering keeps the car on the road).
    """
    a = np.asarray(actions, dtype=np.float32)
    if a.shape[-1] != 3:
        raise ValueError(f"actions must have a last axis of 3 [steering, throttle, brake], "
                         f"got shape {a.shape}")
    steer, throttle, brake = a[..., 0], a[..., 1], a[..., 2]
    return classes_from_keys(steer <= -STEER_THRESHOLD, steer >= STEER_THRESHOLD,
                             brake >= BRAKE_THRESHOLD, throttle >= THROTTLE_THRESHOLD)


def classes_from_keys(
    left: np.ndarray, right: np.ndarray, braking: np.ndarray, accelerating: np.ndarray
) -> np.ndarray:
    """Class labels int64 of pressed keys (bool arrays, broadcast together): brake wins over
    throttle, steering wins over throttle, as in ``action_to_class``."""
    left, right, braking, accelerating = np.broadcast_arrays(left, right, braking, accelerating)
    labels = np.full(left.shape, COAST, dtype=np.int64)
    labels[accelerating & ~braking] = ACCELERATE
    labels[braking] = BRAKE
    labels[left] = LEFT
    labels[left & braking] = LEFT_BRAKE
    labels[right] = RIGHT
    labels[right & braking] = RIGHT_BRAKE
    return labels


def class_to_action(labels: np.ndarray | int, brake_power: float = PLAY_BRAKE_POWER) -> np.ndarray:
    """Actions [..., 3] float32 to play for class labels [...], braking at `brake_power`."""
    idx = np.asarray(labels, dtype=np.int64)
    if idx.size and (idx.min() < 0 or idx.max() >= NUM_CLASSES):
        raise ValueError(f"class labels must be in [0, {NUM_CLASSES}), "
                         f"got {idx.min()}..{idx.max()}")
    actions = CLASS_ACTIONS[idx].copy()
    actions[..., 2] *= brake_power
    return actions
