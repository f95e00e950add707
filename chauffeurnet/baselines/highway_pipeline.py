"""highway-env half of the baseline: expert episodes -> (frame, class) set -> trained clone."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

import numpy as np

from chauffeurnet.baselines.actions import CLASS_NAMES, NUM_CLASSES
from chauffeurnet.baselines.dataset import balance_classes, split_in_time
from chauffeurnet.baselines.highway_frames import episode_frames, make_rasterizer, network_input
from chauffeurnet.baselines.highway_labels import LabelConfig, motion_labels
from chauffeurnet.baselines.trainer import print_epoch, save_checkpoint, train_classifier
from chauffeurnet.data.episode import Episode

CHECKPOINT_KIND = "bc-highway"


def read_episodes(paths: Sequence[str | Path], labels: LabelConfig,
                  frame_stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """(frames uint8 [N, 84, 84], labels int64 [N]) of every `frame_stride`-th labelled frame.

    Episodes are read in the order of `paths`; an episode's last frame has no next frame to
    label and is left out.
    """
    if frame_stride < 1:
        raise ValueError(f"frame_stride must be >= 1, got {frame_stride}")
    rasterizer = make_rasterizer()
    frames, classes = [], []
    for path in paths:
        episode = Episode.load(path)
        if len(episode) < 2:
            continue
        y = motion_labels(episode.ego, episode.dt_s, labels)  # [F-1]
        idx = np.arange(0, len(y), frame_stride)
        frames.append(episode_frames(rasterizer, episode, idx))
        classes.append(y[idx])
    if not frames:
        raise ValueError(f"no episode with 2 or more frames among {len(paths)} files")
    return np.concatenate(frames), np.concatenate(classes)


def collection_order(paths: Sequence[str | Path]) -> list[Path]:
    """Episode files interleaved by seed (`<scenario>_<seed>.npz`), then by scenario.

    The collector counts seeds up per scenario, so this is roughly the order of collection:
    the time-order split then validates on every scenario, not only on the alphabetically last.
    """
    def key(p: Path) -> tuple[int, str]:
        scenario, _, seed = p.stem.rpartition("_")
        return (int(seed) if seed.isdigit() else -1, scenario)

    return sorted((Path(p) for p in paths), key=key)


def train_from_episodes(episode_dir: str | Path, checkpoint_path: str | Path, *,
                        labels: LabelConfig, accelerate_drop: float, braking_repeat: int,
                        train_fraction: float, epochs: int, batch_size: int, seed: int,
                        frame_stride: int = 1, progress: bool = True) -> dict:
    """Trains BCNet on the episodes `episode_dir/*.npz` and writes a checkpoint."""
    t0 = time.perf_counter()
    paths = collection_order(Path(episode_dir).glob("*.npz"))
    frames, y = read_episodes(paths, labels, frame_stride)
    read_s = time.perf_counter() - t0
    counts = np.bincount(y, minlength=NUM_CLASSES)
    idx = balance_classes(y, accelerate_drop, braking_repeat, np.random.default_rng(seed))
    train_idx, val_idx = split_in_time(len(idx), train_fraction)
    x = network_input(frames)  # [N, 1, 84, 84], once per frame, before the repeats
    if progress:
        print(f"{len(paths)} episodes, {len(y)} frames read in {read_s:.0f} s; classes: "
              + ", ".join(f"{n} {c}" for n, c in zip(CLASS_NAMES, counts, strict=True)))
        print(f"after balancing: {len(train_idx)} train, {len(val_idx)} validation", flush=True)

    log = print_epoch if progress else None
    result = train_classifier(x[idx[train_idx]], y[idx[train_idx]], x[idx[val_idx]],
                              y[idx[val_idx]], epochs, batch_size, seed, log)
    meta = {
        "kind": CHECKPOINT_KIND,
        "episodes": str(episode_dir),
        "episode_count": len(paths),
        "labels": asdict(labels),
        "accelerate_drop": accelerate_drop,
        "braking_repeat": braking_repeat,
        "train_fraction": train_fraction,
        "frame_stride": frame_stride,
        "epochs": epochs,
        "batch_size": batch_size,
        "seed": seed,
        "class_counts": counts.tolist(),
        "history": [vars(s) for s in result.history],
    }
    save_checkpoint(checkpoint_path, result.model, meta)
    return {"history": meta["history"], "class_counts": meta["class_counts"],
            "frames": len(y), "train_samples": len(train_idx), "val_samples": len(val_idx),
            "read_s": read_s, "wall_s": time.perf_counter() - t0}
