"""Expert data collection throughput: logged frames per second per scenario, in one process
and with all workers.

    python experiments/benchmarks/collection_throughput.py [--episodes 3] [--workers 2]

Per scenario it prints the median over episodes of frames/s in this process; then it collects
the same episodes for every scenario in a pool of ``--workers`` processes and prints the total
frames/s and its ratio to the single-process rate measured here.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import time

from chauffeurnet.data.collection import EpisodeJob, run_expert_episode
from chauffeurnet.scenario_names import SCENARIOS


def timed(job: EpisodeJob) -> tuple[str, int, float]:
    start = time.perf_counter()
    episode = run_expert_episode(job)
    return job.scenario, len(episode), time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--max-steps", type=int, default=200)
    args = parser.parse_args()
    jobs = [EpisodeJob(name, 5000 + k, {}, args.max_steps)
            for name in SCENARIOS for k in range(args.episodes)]

    print(f"{'scenario':26s} {'frames/s (1 process, median)':>30s}")
    single_frames = single_wall = 0.0
    for name in SCENARIOS:
        rates = []
        for job in (j for j in jobs if j.scenario == name):
            _, frames, wall = timed(job)
            rates.append(frames / wall)
            single_frames += frames
            single_wall += wall
        print(f"{name:26s} {statistics.median(rates):30.1f}")
    single_rate = single_frames / single_wall

    start = time.perf_counter()
    with mp.get_context("spawn").Pool(args.workers) as pool:
        results = pool.map(timed, jobs)
    pool_wall = time.perf_counter() - start
    pool_rate = sum(frames for _, frames, _ in results) / pool_wall
    print(f"all scenarios, 1 process: {single_rate:.1f} frames/s")
    print(f"all scenarios, {args.workers} workers: {pool_rate:.1f} frames/s "
          f"({pool_rate / single_rate:.2f}x the single process, process start-up included)")


if __name__ == "__main__":
    main()
