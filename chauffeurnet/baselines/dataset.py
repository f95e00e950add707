"""Reading demonstrations into a classification set: labels, class balancing, time-order split."""

from __future__ import annotations

import numpy as np

from chauffeurnet.baselines.actions import ACCELERATE, BRAKING_CLASSES


def balance_classes(labels: np.ndarray, accelerate_drop: float, braking_repeat: int,
                    rng: np.random.Generator) -> np.ndarray:
    """Indices into labels [N] (time order kept) after balancing.

    Acceleration dominates and braking is rare: a fraction `accelerate_drop` of the accelerate
    samples is dropped at random and each braking sample (brake, left+brake, right+brake)
    appears `braking_repeat` times in all.
    """
    if not 0.0 <= accelerate_drop < 1.0:
        raise ValueError(f"accelerate_drop must be in [0, 1), got {accelerate_drop}")
    if int(braking_repeat) != braking_repeat or braking_repeat < 1:
        raise ValueError(f"braking_repeat must be an integer >= 1, got {braking_repeat}")
    labels = np.asarray(labels)
    keep = ~((labels == ACCELERATE) & (rng.random(len(labels)) < accelerate_drop))
    repeats = np.where(np.isin(labels, BRAKING_CLASSES), int(braking_repeat), 1) * keep
    return np.repeat(np.arange(len(labels)), repeats)


def split_in_time(n: int, train_fraction: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices (train, validation) of n samples: the first `train_fraction` trains."""
    if not 0.0 < train_fraction < 1.0:
        raise ValueError(f"train_fraction must be in (0, 1), got {train_fraction}")
    cut = round(n * train_fraction)
    if cut == 0 or cut == n:
        raise ValueError(f"{n} samples cannot be split at {train_fraction}: a side is empty")
    return np.arange(cut), np.arange(cut, n)
