"""Closed-loop evaluation speed: episodes per minute per scenario of a suite, where the time goes,
and the same episodes through all workers.

    python experiments/benchmarks/closed_loop_speed.py [--suite generalization]
        [--scenarios nudge slow-car] [--planner expert|constant-velocity|PATH.pt ...]
        [--checkpoint PATH.pt] [--baseline constant-velocity|expert] [--episodes 2]
        [--repeats 3] [--workers 2]

Each episode runs as the evaluation runs it (``suite.run_job``, no expert comparison, no video).
In one process, every repeat runs every planner on the same (scenario, seed) episodes in turn;
the script prints per scenario the median over repeats of episodes per minute, its ratio to the
baseline planner's in the same repeat, simulated seconds per wall second (episodes end early on
a crash, so episodes per minute alone flatters a planner that crashes), and the share of the
time in simulation, planning (render + model), recording (the Recorder's frames) and the rest
(making the env, outcome and metrics). Then it runs each planner's episodes through
``--workers`` processes (``chauffeurnet.parallel.map_unordered``, as ``evaluate workers=N``
does) and prints the median episodes per minute against one process, with and without the
start-up of a pool (spawned processes import torch and highway-env; measured on its own).
Episodes that raise are left out of the figures and listed at the end.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

from omegaconf import OmegaConf

from chauffeurnet.evaluation.parts import suite_keys
from chauffeurnet.evaluation.planners import EXPERT
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.evaluation.suite import SuiteJob, run_job
from chauffeurnet.parallel import map_unordered
from chauffeurnet.seeds import TUNING_SEEDS

SUITES = Path(__file__).resolve().parents[2] / "conf" / "suite"
SPLIT = ("simulation", "planning", "other")  # Rollout.wall_s; "other" is the recording
SPLIT_NAMES = ("simulation", "planning", "recording", "rest")


def timed_job(job: SuiteJob) -> dict[str, float | str]:
    """One episode: its wall seconds, simulated seconds and seconds in each of Rollout.wall_s;
    or, where it raised, only ``error``: the timing of half an episode measures nothing."""
    start = time.perf_counter()
    row = run_job(job)
    wall_s = time.perf_counter() - start
    if row["outcome"] == "error":
        message = str(row["error"]).split(" | ")[0]  # without the traceback's tail
        return {"error": f"{label(job.planner)}, {job.scenario} seed {job.seed}: {message}"}
    return {"wall": wall_s, "simulated": job.rollout.warmup_s + float(row["closed_loop_s"]),
            **{part: float(row[f"wall_{part}_s"]) for part in SPLIT}}


def pool_ready(_: int) -> int:
    """Nothing: a pool that has run it has started and imported this module's imports."""
    return os.getpid()


def one_process(jobs: list[SuiteJob], errors: set[str]) -> dict[str, dict[str, float]]:
    """Per scenario, and over all as "all": episodes and their summed seconds (wall, simulated,
    each part); the episodes that raised go to ``errors`` instead."""
    totals: dict[str, dict[str, float]] = {}
    for job in jobs:
        timing = timed_job(job)
        if "error" in timing:
            errors.add(timing["error"])
            continue
        for key in (job.scenario, "all"):
            entry = totals.setdefault(key, dict.fromkeys(("episodes", *timing), 0.0))
            entry["episodes"] += 1
            for part, seconds in timing.items():
                entry[part] += seconds
    return totals


def label(spec: str) -> str:
    """A planner's name in the tables: its spec, or a checkpoint's file name."""
    return spec if spec in (EXPERT, "constant-velocity") else Path(spec).name


def per_minute(entry: dict[str, float]) -> float:
    return 60.0 * entry["episodes"] / entry["wall"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="generalization", help="a conf/suite/ name")
    parser.add_argument("--scenarios", nargs="+", help="these instead of the suite's")
    parser.add_argument("--planner", nargs="+", help="expert, constant-velocity or PATH.pt "
                        "(default: constant-velocity, and --checkpoint if given)")
    parser.add_argument("--checkpoint", type=Path, help="a ChauffeurNet checkpoint to add")
    # Constant velocity: the cost of closed loop without a model, against which a model's
    # planning shows; the expert (no controller, no planning) is the other floor.
    parser.add_argument("--baseline", default="constant-velocity",
                        help="the planner the ratios divide by")
    parser.add_argument("--episodes", type=int, default=2, help="seeds per scenario")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2, help="1: skip the pool")
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args()

    scenarios = args.scenarios or list(OmegaConf.load(SUITES / f"{args.suite}.yaml").scenarios)
    measured = args.planner or ["constant-velocity"]
    if args.checkpoint is not None:
        measured.append(str(args.checkpoint))
    measured = [p if p in (EXPERT, "constant-velocity") else str(Path(p).resolve())
                for p in measured]
    planners = list(dict.fromkeys([args.baseline, *measured]))
    # Speed only, no outcome is read: tuning seeds, leaving the held-out ones untouched.
    keys = suite_keys(scenarios, args.episodes, TUNING_SEEDS.start)
    jobs = {spec: [SuiteJob(name, seed, spec, RolloutConfig(), compare_to_expert=False,
                            device=args.device, threads=1) for name, seed in keys]
            for spec in planners}
    print(f"suite {args.suite}: {len(scenarios)} scenarios x {args.episodes} episodes (seeds "
          f"{keys[0][1]}..{keys[-1][1]}), median of {args.repeats} repeats, 1 torch thread a "
          f"process, load average {os.getloadavg()[0]:.1f} at the start")
    for spec in planners:  # not timed: model loading, lazy imports, the first map tiles
        timed_job(jobs[spec][0])
    errors: set[str] = set()
    runs: dict[str, list[dict[str, dict[str, float]]]] = {spec: [] for spec in planners}
    for _ in range(args.repeats):
        for spec in planners:
            runs[spec].append(one_process(jobs[spec], errors))

    for spec in planners:
        is_baseline = spec == args.baseline
        against = " (baseline)" if is_baseline else f", against {label(args.baseline)}"
        print(f"\n{label(spec)}{against}, one process")
        ratio = "" if is_baseline else f"{'vs baseline':>13s}"
        print(f"{'scenario':26s}{'episodes/min':>13s}{ratio}{'x real time':>12s}"
              + "".join(f"{part:>11s}" for part in SPLIT_NAMES))
        for key in [*scenarios, "all"]:
            if any(key not in r for r in runs[spec]):
                print(f"{key:26s}  every episode raised (below)")
                continue
            line = f"{key:26s}{statistics.median(per_minute(r[key]) for r in runs[spec]):13.1f}"
            if not is_baseline and any(key not in r for r in runs[args.baseline]):
                line += f"{'-':>13s}"
            elif not is_baseline:
                ratios = [per_minute(mine[key]) / per_minute(base[key])
                          for mine, base in zip(runs[spec], runs[args.baseline], strict=True)]
                line += f"{statistics.median(ratios):12.2f}x"
            real_time = statistics.median(r[key]["simulated"] / r[key]["wall"] for r in runs[spec])
            line += f"{real_time:12.1f}"
            wall_s = sum(r[key]["wall"] for r in runs[spec])
            parts_s = [sum(r[key][part] for r in runs[spec]) for part in SPLIT]
            shares = [*(s / wall_s for s in parts_s), 1.0 - sum(parts_s) / wall_s]
            print(line + "".join(f"{share:11.0%}" for share in shares))

    if args.workers > 1:
        print(f"\nall scenarios through {args.workers} workers, against one process")
        for spec in measured:
            rates, startups_s, steady = [], [], []
            for _ in range(args.repeats):
                start = time.perf_counter()
                list(map_unordered(pool_ready, range(args.workers), args.workers))
                startups_s.append(time.perf_counter() - start)
                start = time.perf_counter()
                done = list(map_unordered(timed_job, jobs[spec], args.workers))
                elapsed_s = time.perf_counter() - start
                errors.update(d["error"] for d in done if "error" in d)
                done = [d for d in done if "error" not in d]
                rates.append(60.0 * len(done) / elapsed_s)
                steady.append(60.0 * len(done) / max(elapsed_s - startups_s[-1], 1e-9))
            single = statistics.median(per_minute(r["all"]) for r in runs[spec])
            pool, startup_s = statistics.median(rates), statistics.median(startups_s)
            print(f"{label(spec):26s}{pool:13.1f} episodes/min ({pool / single:.2f}x), "
                  f"{statistics.median(steady):.1f} without the pool's {startup_s:.1f} s "
                  f"start-up ({statistics.median(steady) / single:.2f}x)")
    if errors:
        print(f"\nleft out, {len(errors)} episode(s) that raised:")
        for message in sorted(errors):
            print(f"  {message}")


if __name__ == "__main__":
    main()
