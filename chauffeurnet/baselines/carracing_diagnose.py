"""Per-step logs of a CarRacing driver for diagnosing the clone (not part of the pipeline).

``python -m chauffeurnet.baselines.carracing_diagnose CHECKPOINT SEED [SEED ...]`` drives the
scripted expert and the clone on each seed and prints, per track, how the expert steers in
bends (duty cycle and run lengths of its steering keys), how the clone labels the expert's own
frames there (offline: softmax of the clone on the frames the expert saw), and where the clone,
driving itself, first leaves the road, with the keys of both drivers at those tiles.

Why: the expert presses discrete keys, so in a steady bend it alternates a steering key with
accelerate (pulse-width modulation). If look-alike frames carry both labels, the clone's arg-max
picks the more frequent one and under-steers where the expert's steering duty is below one half.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, replace

import numpy as np
import torch

from chauffeurnet.baselines.actions import (
    BRAKING_CLASSES,
    LEFT,
    LEFT_BRAKE,
    RIGHT,
    RIGHT_BRAKE,
    class_to_action,
)
from chauffeurnet.baselines.carracing_expert import ExpertParams, signed_curvature_inv_m
from chauffeurnet.baselines.carracing_play import (
    Driver,
    clone_driver,
    expert_driver,
    load_clone,
    make_env,
)
from chauffeurnet.baselines.network import BCNet
from chauffeurnet.baselines.preprocess import preprocess_frames

ROAD_HALF_WIDTH_M = 40 / 6.0  # CarRacing's TRACK_WIDTH (half the road's width)
DUTY_WINDOW_STEPS = 25  # centred window for a steering duty cycle (0.5 s)
DIAGNOSIS_CURVATURE_WINDOW = 5  # tiles averaged for the bends' curvature
BEND_CURVATURE_INV_M = 0.01  # a tile is "in a bend" above this |curvature| (radius < 100 m)


@dataclass
class StepLog:
    """Per-step arrays [T] of one drive."""

    tile: np.ndarray  # nearest centre-line tile
    offset_m: np.ndarray  # signed distance from the centre line, + is left of it
    speed_mps: np.ndarray
    label: np.ndarray  # class played
    frames: np.ndarray  # [T, 96, 96, 3] frames the driver acted on
    reward: float
    tiles_visited: int


def _locate(xy_m: np.ndarray, pos_m: np.ndarray) -> tuple[int, float]:
    """(nearest tile, signed lateral offset m) of a position."""
    i = int(np.argmin(np.linalg.norm(xy_m - pos_m, axis=1)))
    direction = xy_m[(i + 1) % len(xy_m)] - xy_m[i]
    rel = pos_m - xy_m[i]
    cross = direction[0] * rel[1] - direction[1] * rel[0]
    return i, float(cross / (np.linalg.norm(direction) + 1e-9))


def drive_logged(driver: Driver, seed: int) -> StepLog:
    """One 1000-step episode with the per-step state the diagnosis needs."""
    env = make_env()
    frame, _ = env.reset(seed=seed)
    xy = np.asarray(env.unwrapped.track)[:, 2:4]
    rows: list[tuple[int, float, float, int]] = []
    frames, total = [], 0.0
    while True:
        label = driver(env, frame)
        hull = env.unwrapped.car.hull
        tile, offset = _locate(xy, np.array(hull.position))
        rows.append((tile, offset, float(np.hypot(*hull.linearVelocity)), label))
        frames.append(frame)
        frame, reward, terminated, truncated, _ = env.step(class_to_action(label))
        total += float(reward)
        if terminated or truncated:
            break
    visited = int(env.unwrapped.tile_visited_count)
    env.close()
    tile, offset, speed, lab = (np.array(c) for c in zip(*rows, strict=True))
    return StepLog(tile, offset, speed, lab.astype(int), np.stack(frames), total, visited)


def steer_sign(labels: np.ndarray) -> np.ndarray:
    """+1 for a left key, -1 for a right key, 0 otherwise (per step)."""
    return np.isin(labels, (LEFT, LEFT_BRAKE)).astype(int) - np.isin(
        labels, (RIGHT, RIGHT_BRAKE)
    ).astype(int)


def duty_toward(labels: np.ndarray, bend_sign: np.ndarray) -> np.ndarray:
    """Share [T] of steps in the centred window that steer toward the bend's side."""
    toward = (steer_sign(labels) * bend_sign > 0).astype(float)
    kernel = np.ones(DUTY_WINDOW_STEPS) / DUTY_WINDOW_STEPS
    return np.convolve(toward, kernel, mode="same")


def run_lengths(mask: np.ndarray) -> np.ndarray:
    """Lengths of the runs of True in a bool array."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)


@torch.no_grad()
def clone_probs(model: BCNet, frames: np.ndarray, keep_status_bar: bool = False) -> np.ndarray:
    """Softmax [T, 7] of the clone on frames [T, 96, 96, 3]."""
    out = [
        torch.softmax(
            model(torch.from_numpy(preprocess_frames(frames[i : i + 256], keep_status_bar))), 1
        )
        for i in range(0, len(frames), 256)
    ]
    return torch.cat(out).numpy()


def _mean_row(name: str, value: str, mask: np.ndarray, columns: dict[str, np.ndarray]) -> dict:
    """{name: value, frames, mean of each column over mask}; {} when mask selects nothing."""
    if not mask.any():
        return {}
    means = {k: round(float(v[mask].mean()), 3) for k, v in columns.items()}
    return {name: value, "frames": int(mask.sum()), **means}


def report_expert_bends(log: StepLog, curvature: np.ndarray, probs: np.ndarray) -> dict:
    """The expert's steering duty in bends against the clone's labels of the same frames."""
    k = curvature[log.tile]
    bend = np.abs(k) > BEND_CURVATURE_INV_M
    side = np.sign(k)
    duty = duty_toward(log.label, side)
    toward = steer_sign(log.label) * side > 0
    clone_label = probs.argmax(1)
    clone_toward = steer_sign(clone_label) * side > 0
    p_toward = np.where(side > 0, probs[:, LEFT] + probs[:, LEFT_BRAKE],
                        probs[:, RIGHT] + probs[:, RIGHT_BRAKE])
    columns = {"expert_toward": toward, "clone_argmax_toward": clone_toward,
               "clone_p_toward": p_toward}
    agree = {**columns, "agree": clone_label == log.label}
    rows = [
        _mean_row("duty", f"{lo:.1f}-{min(hi, 1.0):.1f}", bend & (duty >= lo) & (duty < hi), agree)
        for lo, hi in ((0.0, 0.2), (0.2, 0.4), (0.4, 0.6), (0.6, 0.8), (0.8, 1.01))
    ]
    radius = 1.0 / np.maximum(np.abs(k), 1e-6)
    by_radius = [
        _mean_row("radius_m", f"{lo:.0f}-{hi:.0f}", (radius >= lo) & (radius < hi), columns)
        for lo, hi in ((0.0, 25.0), (25.0, 50.0), (50.0, 100.0))
    ]
    runs = run_lengths(toward & bend)
    return {
        "bend_share": round(float(bend.mean()), 3),
        "expert_duty_in_bends": round(float(toward[bend].mean()), 3),
        "clone_duty_on_expert_frames_in_bends": round(float(clone_toward[bend].mean()), 3),
        "steer_run_steps_median": float(np.median(runs)) if len(runs) else 0.0,
        "steer_run_steps_p90": float(np.percentile(runs, 90)) if len(runs) else 0.0,
        "steer_runs_in_bends": len(runs),
        "by_duty": [r for r in rows if r],
        "by_radius": [r for r in by_radius if r],
    }


def report_clone_exit(clone: StepLog, expert: StepLog, curvature: np.ndarray,
                      lead_steps: int = 60) -> dict:
    """Where the clone first leaves the road, and both drivers' keys at the tiles before."""
    off = np.abs(clone.offset_m) > ROAD_HALF_WIDTH_M + 1.0
    if not off.any():
        return {"left_road": False}
    t_off = int(np.argmax(off))
    window = np.arange(max(0, t_off - lead_steps), t_off)
    tiles = np.unique(clone.tile[window])
    side = np.sign(curvature[clone.tile[window]])
    c_toward = float((steer_sign(clone.label[window]) * side > 0).mean())
    at_tiles = np.isin(expert.tile, tiles)
    e_side = np.sign(curvature[expert.tile[at_tiles]])
    e_toward = float((steer_sign(expert.label[at_tiles]) * e_side > 0).mean())
    return {
        "left_road": True,
        "step": t_off,
        "tile": int(clone.tile[t_off]),
        "bend_radius_m": round(1.0 / max(float(np.abs(curvature[tiles]).max()), 1e-6), 1),
        "clone_speed_mps": round(float(clone.speed_mps[window].mean()), 1),
        "expert_speed_mps": round(float(expert.speed_mps[at_tiles].mean()), 1),
        "clone_duty_toward": round(c_toward, 3),
        "expert_duty_toward": round(e_toward, 3),
        "clone_keys": "".join("-LR"[s] for s in steer_sign(clone.label[window])),
        "expert_keys": "".join("-LR"[s] for s in steer_sign(expert.label[at_tiles])),
    }


def track_curvature(seed: int) -> np.ndarray:
    """Signed curvature [N] 1/m of the track of a seed."""
    env = make_env()
    env.reset(seed=seed)
    curvature = signed_curvature_inv_m(np.asarray(env.unwrapped.track)[:, 2:4],
                                       DIAGNOSIS_CURVATURE_WINDOW)
    env.close()
    return curvature


def expert_bend_stats(params: ExpertParams, seeds: list[int]) -> dict:
    """Reward and steering duty in bends of the expert with `params` over `seeds`."""
    rewards, duties, ambiguous, runs, steer_share = [], [], [], [], []
    for seed in seeds:
        log = drive_logged(expert_driver(params), seed)
        curvature = track_curvature(seed)[log.tile]  # [T] at the tile of each step
        side = np.sign(curvature)
        bend = np.abs(curvature) > BEND_CURVATURE_INV_M
        toward = steer_sign(log.label) * side > 0
        duty = duty_toward(log.label, side)
        rewards.append(log.reward)
        duties.append(toward[bend].mean())
        ambiguous.append(((duty > 0.25) & (duty < 0.75))[bend].mean())
        runs.extend(run_lengths(toward & bend))
        steer_share.append((steer_sign(log.label) != 0).mean())
        print(f"  seed {seed}: reward {log.reward:.1f} in {len(log.label)} steps, duty in bends "
              f"{duties[-1]:.2f}, ambiguous {ambiguous[-1]:.2f}, speed p50/p90 "
              f"{np.median(log.speed_mps):.0f}/{np.percentile(log.speed_mps, 90):.0f} m/s",
              flush=True)
    return {
        "reward_mean": round(float(np.mean(rewards)), 1),
        "reward_std": round(float(np.std(rewards)), 1),
        "duty_in_bends": round(float(np.mean(duties)), 3),
        "ambiguous_bend_share": round(float(np.mean(ambiguous)), 3),
        "steer_run_median": float(np.median(runs)),
        "steer_share": round(float(np.mean(steer_share)), 3),
    }


def clone_drive_stats(model: BCNet, seeds: list[int], keep_status_bar: bool = False) -> dict:
    """The clone's rewards on `seeds` (the evaluate command's episodes) with per-track logs:
    steps off the road, steps stopped, share of braking keys, median speed."""
    rows = []
    for seed in seeds:
        log = drive_logged(clone_driver(model, keep_status_bar), seed)
        row = {
            "seed": seed,
            "reward": round(log.reward, 1),
            "tiles": log.tiles_visited,
            "off_road_steps": int((np.abs(log.offset_m) > ROAD_HALF_WIDTH_M + 1.0).sum()),
            "stopped_steps": int((log.speed_mps < 2.0).sum()),
            "braking_share": round(float(np.isin(log.label, BRAKING_CLASSES).mean()), 3),
            "speed_p50_mps": round(float(np.median(log.speed_mps)), 1),
        }
        rows.append(row)
        print("  ", row, flush=True)
    rewards = np.array([r["reward"] for r in rows])
    return {"reward_mean": round(float(rewards.mean()), 1),
            "reward_std": round(float(rewards.std()), 1), "per_seed": rows}


def _params(text: str) -> ExpertParams:
    """ExpertParams from "name=value,name=value" (empty: the defaults)."""
    pairs = [kv.split("=") for kv in text.split(",") if kv]
    return replace(ExpertParams(), **{k: type(getattr(ExpertParams(), k))(v) for k, v in pairs})


def main(argv: list[str]) -> None:
    torch.set_num_threads(1)
    if argv[0] == "expert":  # expert NAME=VALUE,... SEED ...
        print(argv[1], expert_bend_stats(_params(argv[1]), [int(s) for s in argv[2:]]))
        return
    model, keep_status_bar = load_clone(argv[0])
    for seed in (int(s) for s in argv[1:]):
        expert = drive_logged(expert_driver(), seed)
        curvature = track_curvature(seed)
        probs = clone_probs(model, expert.frames, keep_status_bar)
        clone = drive_logged(clone_driver(model, keep_status_bar), seed)
        braking = float(np.isin(clone.label, BRAKING_CLASSES).mean())
        print(f"seed {seed}: expert {expert.reward:.1f}, clone {clone.reward:.1f} "
              f"(brakes {braking:.1%} of steps)")
        print(" expert bends:", report_expert_bends(expert, curvature, probs))
        print(" clone exit:", report_clone_exit(clone, expert, curvature), flush=True)
        if math.isnan(clone.reward):
            raise RuntimeError("reward is NaN")


if __name__ == "__main__":
    main(sys.argv[1:])
