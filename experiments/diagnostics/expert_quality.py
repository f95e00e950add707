"""Measure the expert: N seeded episodes per scenario, then a table of what went wrong.

    python experiments/diagnostics/expert_quality.py --episodes 50 --workers 2

Columns: episodes; collisions (and how many the ego caused: chauffeurnet.sim.blame);
episodes with any off-road frame and the number of such frames;
red-light violations; completion (reached the destination before the time limit).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time

import gymnasium as gym

import chauffeurnet  # noqa: F401  (registers the envs)
from chauffeurnet.sim import SCENARIOS
from chauffeurnet.sim.blame import ego_caused_collision


def run_episode(job: tuple[str, int]) -> dict:
    env_id, seed = job
    env = gym.make(env_id, config={"ego": "expert"})
    _, info = env.reset(seed=seed)
    out = {"env_id": env_id, "seed": seed, "crashed": False, "ego_caused": False,
           "offroad_frames": int(info["offroad"]), "red": 0, "arrived": False, "frames": 1}
    while True:
        _, _, terminated, truncated, info = env.step(None)
        out["frames"] += 1
        out["offroad_frames"] += int(info["offroad"])
        out["red"] += int(info["red_light_violation"])
        if info["crashed"]:
            out["crashed"] = True
            out["ego_caused"] = ego_caused_collision(env)
        if terminated or truncated:
            out["arrived"] = bool(info["arrived"])
            env.close()
            return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10, help="seeds 0..N-1 per scenario")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args()
    jobs = [(env_id, args.first_seed + k) for env_id in args.scenarios
            for k in range(args.episodes)]
    start = time.time()
    if args.workers > 1:
        with mp.get_context("spawn").Pool(args.workers) as pool:
            results = pool.map(run_episode, jobs, chunksize=1)
    else:
        results = [run_episode(job) for job in jobs]
    header = (f"| {'scenario':40s} | episodes | collisions (ego-caused) | off-road episodes "
              f"(frames) | red-light violations | completion |")
    print(header)
    print("|" + "|".join("-" * len(column) for column in header.split("|")[1:-1]) + "|")
    for env_id in args.scenarios:
        rows = [r for r in results if r["env_id"] == env_id]
        n = len(rows)
        crashes = sum(r["crashed"] for r in rows)
        caused = sum(r["ego_caused"] for r in rows)
        off_eps = sum(r["offroad_frames"] > 0 for r in rows)
        off_frames = sum(r["offroad_frames"] for r in rows)
        red = sum(r["red"] for r in rows)
        done = sum(r["arrived"] for r in rows)
        print(f"| {env_id:40s} | {n:8d} | {crashes:4d} ({caused:d}) {'':13s} | "
              f"{off_eps:4d} ({off_frames:d}) {'':15s} | {red:20d} | {100.0 * done / n:9.0f}% |")
        failed = [r["seed"] for r in rows if r["crashed"] or not r["arrived"] or r["red"]
                  or r["offroad_frames"]]
        if failed:
            print(f"|   seeds with a problem: {failed}")
    frames = sum(r["frames"] for r in results)
    print(f"\n{len(results)} episodes, {frames} frames in {time.time() - start:.0f} s "
          f"with {args.workers} worker(s)")


if __name__ == "__main__":
    main()
