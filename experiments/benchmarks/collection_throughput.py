"""Expert data collection throughput: logged frames per second per scenario, in one process
and with all workers.

    python experiments/benchmarks/collection_throughput.py [--episodes 3] [--workers 2] \
        [--mix collect_interactive]

Per scenario it prints the median over episodes of frames/s in this process; then it collects
the same episodes for every scenario in a pool of ``--workers`` processes and prints the total
frames/s and its ratio to the single-process rate measured here. ``--mix`` names the collection
config whose mix is timed (conf/collect.yaml by default; conf/collect_interactive.yaml adds
highway-env's own envs and the harder variants).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import time
from pathlib import Path

from hydra import compose, initialize_config_dir

from chauffeurnet.data.collection import EpisodeJob, run_expert_episode

CONF = Path(__file__).resolve().parents[2] / "conf"


def mix_scenarios(config_name: str) -> list[str]:
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        mix = compose(config_name).mix
    return [name for name, weight in mix.items() if weight > 0]


def timed(job: EpisodeJob) -> tuple[str, int, float]:
    start = time.perf_counter()
    episode = run_expert_episode(job)
    return job.scenario, len(episode), time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--max-steps", type=int, default=200)
    parser.add_argument("--mix", default="collect", help="a collection config of conf/")
    args = parser.parse_args()
    scenarios = mix_scenarios(args.mix)
    jobs = [EpisodeJob(name, 5000 + k, {}, args.max_steps)
            for name in scenarios for k in range(args.episodes)]

    print(f"{'scenario':26s} {'frames/s (1 process, median)':>30s}")
    single_frames = single_wall = 0.0
    for name in scenarios:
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
