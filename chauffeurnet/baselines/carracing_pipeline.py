"""The three CarRacing steps as plain functions: collect demonstrations, train, evaluate."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from chauffeurnet.baselines.actions import CLASS_NAMES, NUM_CLASSES, action_to_class
from chauffeurnet.baselines.carracing_play import (
    EpisodeResult,
    KeyNoise,
    checkpoint_driver,
    expert_driver,
    make_env,
    print_episode,
    run_episode,
    summarize,
    write_video,
)
from chauffeurnet.baselines.dataset import balance_classes, split_in_time
from chauffeurnet.baselines.demo_file import load_demonstrations, save_demonstrations
from chauffeurnet.baselines.preprocess import preprocess_frames
from chauffeurnet.baselines.trainer import (
    load_checkpoint,
    print_epoch,
    save_checkpoint,
    train_classifier,
)


def collect_demonstrations(
    out_path: str | Path,
    episodes: int,
    base_seed: int,
    noise_rate: float = 0.0,
    noise_max_steps: int = 1,
    progress: bool = True,
) -> dict:
    """The expert drives seeds base_seed.. base_seed+episodes-1; all pairs go to one file.

    With noise_rate > 0 the played keys are perturbed (KeyNoise, seeded per track) and the
    rewards are those of the perturbed drive, not the expert's own.
    """
    if episodes < 1:
        raise ValueError(f"collect.episodes must be >= 1, got {episodes}")
    env = make_env()
    driver = expert_driver()
    results: list[EpisodeResult] = []
    t0 = time.perf_counter()
    for seed in range(base_seed, base_seed + episodes):
        noise = KeyNoise(noise_rate, noise_max_steps, seed) if noise_rate > 0 else None
        r = run_episode(env, driver, seed, record=True, noise=noise)
        results.append(r)
        if progress:
            print_episode(r)
    env.close()
    frames = np.concatenate([r.frames for r in results])
    actions = np.concatenate([r.actions for r in results])
    save_demonstrations(out_path, frames, actions)
    summary = summarize(results)
    summary["frames"] = len(frames)
    summary["wall_s"] = time.perf_counter() - t0
    return summary


def read_training_set(
    path: str | Path,
    accelerate_drop: float,
    braking_repeat: int,
    train_fraction: float,
    seed: int,
    keep_status_bar: bool = False,
):
    """(train frames, train labels, val frames, val labels, class counts before balancing)."""
    frames, actions = load_demonstrations(path)
    labels = action_to_class(actions)
    counts = np.bincount(labels, minlength=NUM_CLASSES)
    idx = balance_classes(labels, accelerate_drop, braking_repeat, np.random.default_rng(seed))
    train_idx, val_idx = split_in_time(len(idx), train_fraction)
    x = preprocess_frames(frames, keep_status_bar)  # [T, 1, 84, 84]: once, before repeats
    return (
        x[idx[train_idx]],
        labels[idx[train_idx]],
        x[idx[val_idx]],
        labels[idx[val_idx]],
        counts,
    )


def train_from_file(
    data_path: str | Path,
    checkpoint_path: str | Path,
    *,
    accelerate_drop: float,
    braking_repeat: int,
    train_fraction: float,
    epochs: int,
    batch_size: int,
    seed: int,
    init_checkpoint: str | Path | None = None,
    keep_status_bar: bool = False,
    progress: bool = True,
) -> dict:
    """Trains the classifier on a demonstration file and writes a checkpoint; with
    `init_checkpoint` it starts from those weights (DAgger's warm start), else from scratch.
    `keep_status_bar` is the speed-bar experiment of preprocess.py, recorded in the checkpoint."""
    t0 = time.perf_counter()
    xt, yt, xv, yv, counts = read_training_set(
        data_path, accelerate_drop, braking_repeat, train_fraction, seed, keep_status_bar
    )
    if progress:
        print(
            "classes before balancing: "
            + ", ".join(f"{n} {c}" for n, c in zip(CLASS_NAMES, counts, strict=True))
        )
        print(f"after balancing: {len(yt)} train, {len(yv)} validation samples", flush=True)

    log = print_epoch if progress else None
    init_model = None if init_checkpoint is None else load_checkpoint(init_checkpoint)[0]
    result = train_classifier(xt, yt, xv, yv, epochs, batch_size, seed, log, init_model)
    meta = {
        "data": str(data_path),
        "init_checkpoint": None if init_checkpoint is None else str(init_checkpoint),
        "accelerate_drop": accelerate_drop,
        "braking_repeat": braking_repeat,
        "train_fraction": train_fraction,
        "epochs": epochs,
        "batch_size": batch_size,
        "seed": seed,
        "keep_status_bar": keep_status_bar,
        "class_counts": counts.tolist(),
        "history": [vars(s) for s in result.history],
    }
    save_checkpoint(checkpoint_path, result.model, meta)
    return {
        "history": meta["history"],
        "train_samples": len(yt),
        "val_samples": len(yv),
        "class_counts": meta["class_counts"],
        "wall_s": time.perf_counter() - t0,
    }


def evaluate(
    driver_name: str,
    seeds: list[int],
    checkpoint_path: str | Path | None = None,
    video_path: str | Path | None = None,
    progress: bool = True,
) -> dict:
    """Reward mean/std and full-lap share of 'clone' or 'expert' over seeds; GIF of a lap.

    The video replays the first seed whose lap was full (the drivers are deterministic).
    """
    if driver_name == "clone":
        if checkpoint_path is None:
            raise ValueError("evaluate.checkpoint is needed for driver=clone")
        driver = checkpoint_driver(checkpoint_path)
    elif driver_name == "expert":
        driver = expert_driver()
    else:
        raise ValueError(f"evaluate.driver must be 'clone' or 'expert', got {driver_name!r}")
    t0 = time.perf_counter()
    env = make_env()
    results = []
    for seed in seeds:
        r = run_episode(env, driver, seed)
        results.append(r)
        if progress:
            print_episode(r)
    env.close()
    summary = summarize(results)
    summary["driver"] = driver_name
    summary["wall_s"] = time.perf_counter() - t0
    if video_path is not None and results:
        lap = next((r for r in results if r.full_lap), max(results, key=lambda r: r.reward))
        video_env = make_env(render_video=True)
        replay = run_episode(video_env, driver, lap.seed, video=True)
        video_env.close()
        write_video(video_path, replay.video)
        summary["video"] = {
            "path": str(video_path),
            "seed": lap.seed,
            "reward": round(replay.reward, 1),
        }
    return summary
