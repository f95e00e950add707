"""How well can a CarRacing driver do that cannot see its speed? The expert, made speed-blind.

The clone's input (preprocess.py) crops the status bar, and with it the only speed display, so
no frame it sees shows how fast the car goes (the camera follows the hull; skid marks are not
drawn in state frames). This check gives the scripted expert the same handicap and measures
what it costs: the expert first drives each track as usual and its speed is recorded per
centre-line tile; then it drives the track again with that profile, times a scale, in place of
its speedometer (for the pedals and the look-ahead; steering keeps the yaw rate). It is an
optimistic speed-blind driver: it knows the speed the expert had at each tile, which a clone can
only infer from the view, yet a deviation from the profile is never corrected.

``python -m chauffeurnet.baselines.carracing_speed_blind FIRST_SEED COUNT [--scales 1,0.8]
[--report FILE.json]`` prints per track the expert's reward and each scale's, and the means.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

from chauffeurnet.atomic import write_json_atomic
from chauffeurnet.baselines.carracing_expert import ExpertParams, TrackExpert
from chauffeurnet.baselines.carracing_play import Driver, EpisodeResult, make_env, run_episode


def speed_profile_by_tile(tiles: np.ndarray, speeds_mps: np.ndarray, n_tiles: int) -> np.ndarray:
    """Mean speed [n_tiles] m/s at each centre-line tile from per-step tiles [T] and speeds
    [T]; tiles never reached are interpolated around the closed loop."""
    if len(tiles) == 0 or len(tiles) != len(speeds_mps):
        raise ValueError(f"need equal, non-empty tiles and speeds, got {len(tiles)}, "
                         f"{len(speeds_mps)}")
    total = np.bincount(tiles, weights=speeds_mps, minlength=n_tiles)
    count = np.bincount(tiles, minlength=n_tiles)
    seen = count > 0
    idx = np.arange(n_tiles)
    return np.interp(idx, idx[seen], total[seen] / count[seen], period=n_tiles)


def record_speed_profile(env: gym.Env, seed: int,
                         params: ExpertParams | None = None) -> tuple[EpisodeResult, np.ndarray]:
    """The expert's drive of track `seed` and its speed profile [n_tiles] m/s."""
    expert = TrackExpert(params)
    tiles, speeds = [], []

    def drive(env: gym.Env, frame: np.ndarray) -> int:
        expert.reset_if_new(env.unwrapped.track)
        label = expert.act_env(env)
        tiles.append(expert.tile_index)
        speeds.append(float(np.hypot(*env.unwrapped.car.hull.linearVelocity)))
        return label

    result = run_episode(env, drive, seed)
    return result, speed_profile_by_tile(np.array(tiles), np.array(speeds), result.tiles_total)


def speed_blind_driver(profile_mps: np.ndarray, params: ExpertParams | None = None) -> Driver:
    """The expert with `profile_mps[tile]` in place of its measured speed."""
    expert = TrackExpert(params)

    def drive(env: gym.Env, frame: np.ndarray) -> int:
        expert.reset_if_new(env.unwrapped.track)
        hull = env.unwrapped.car.hull
        # The tile is found first, from the position alone, to look up the assumed speed.
        tile = expert.nearest_tile(np.array(hull.position))
        return expert.act_env(env, assumed_speed_mps=float(profile_mps[tile]))

    return drive


def compare(seeds: list[int], scales: list[float]) -> dict:
    """Per track: the expert's reward and tiles, then each scaled speed-blind drive's."""
    env = make_env()
    rows = []
    for seed in seeds:
        expert_run, profile = record_speed_profile(env, seed)
        row = {"seed": seed, "expert": round(expert_run.reward, 1)}
        for scale in scales:
            r = run_episode(env, speed_blind_driver(profile * scale), seed)
            row[f"blind_x{scale:g}"] = round(r.reward, 1)
            row[f"blind_x{scale:g}_tiles"] = f"{r.tiles_visited}/{r.tiles_total}"
        rows.append(row)
        print(row, flush=True)
    env.close()
    keys = ["expert"] + [f"blind_x{s:g}" for s in scales]
    means = {k: round(float(np.mean([row[k] for row in rows])), 1) for k in keys}
    stds = {k: round(float(np.std([row[k] for row in rows])), 1) for k in keys}
    return {"seeds": seeds, "scales": scales, "reward_mean": means, "reward_std": stds,
            "per_seed": rows}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("first_seed", type=int)
    parser.add_argument("count", type=int)
    parser.add_argument("--scales", default="1.0,0.9,0.8,0.7",
                        help="comma-separated factors on the recorded speed profile")
    parser.add_argument("--report", help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    try:
        scales = [float(s) for s in args.scales.split(",")]
    except ValueError as e:
        parser.error(f"--scales must be comma-separated numbers, got {args.scales!r} ({e})")
    if args.count < 1 or any(s <= 0 for s in scales):
        parser.error(f"need count >= 1 and positive scales, got {args.count}, {scales}")
    report = compare(list(range(args.first_seed, args.first_seed + args.count)), scales)
    print("mean", report["reward_mean"], "std", report["reward_std"])
    if args.report:
        write_json_atomic(args.report, report)


if __name__ == "__main__":
    main()
