"""Closed-loop data aggregation (DAgger, Ross et al. 2011): the planner drives, the expert labels.

A round rolls a planner out in closed loop on training seeds. Every ``fork_every_s`` of its
drive the simulation is forked (deep-copied: ``Simulation.fork``) and the expert drives the copy
on from the planner's own state. Each fork is saved as one episode: ``history_s`` of the
planner's drive up to the fork (the past the planner saw) and the expert's drive after it (the
imitation target, and the other agents' futures for the perception and collision targets). Its
frames from the fork on are its training samples (``Episode.sample_from_frame``): their futures
are the expert's. A fork is counted and not saved when its copy ends before its labels are
complete (the expert collides, arrives or meets the time limit first) or when they end off the
road (the planner left the car where the expert cannot bring it back within the horizon).

A round is resumable: its manifest (``round.json``, rewritten after every rollout) lists the
rollouts done and their files; a rerun does the rest, and the same planner, seeds and settings
give the same files. Over machines, shards of a round run side by side (``run_round(shard=,
shards=)``, ``python -m chauffeurnet.aggregate -m shard=...``).
"""

from __future__ import annotations

import json
import time
from collections import Counter
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from chauffeurnet.atomic import file_sha256, read_json_dict, write_json_atomic
from chauffeurnet.config_checks import ConfigError, require_int, require_number
from chauffeurnet.data.collection import EpisodeJob, plan_jobs
from chauffeurnet.data.episode import Episode
from chauffeurnet.evaluation.outcomes import outcome
from chauffeurnet.evaluation.rollout import RolloutConfig, Simulation, run_rollout
from chauffeurnet.locking import folder_lock
from chauffeurnet.parallel import map_unordered, shard_files, shard_of
from chauffeurnet.planning.driver import Driver
from chauffeurnet.scenario_names import file_stem
from chauffeurnet.sim.control import hand_back

ROUND_MANIFEST = "round.json"


@dataclass(frozen=True)
class AggregationConfig:
    """One round's settings; conf/train.yaml's ``aggregation`` block (without ``rounds``)."""

    mix: Mapping[str, float] = field(default_factory=lambda: {"nudge": 1.0})
    rollouts: int = 8  # planner rollouts per round, split over ``mix`` by weight
    base_seed: int = 5000  # each scenario's seeds from here (training seeds only)
    fork_every_s: float = 0.4  # of the planner's drive between forks
    samples_per_fork: int = 1  # frames from the fork on that are samples
    future_steps: int = 10  # the label horizon: the raster's future waypoints
    history_s: float = 8.0  # of the planner's drive kept before the fork (>= the raster's past)
    workers: int = 1  # rollout processes
    device: str = "cpu"  # of the planner

    def __post_init__(self) -> None:
        object.__setattr__(self, "mix", {str(k): float(v) for k, v in dict(self.mix).items()})
        require_int("aggregation.rollouts", self.rollouts, minimum=1)
        require_int("aggregation.samples_per_fork", self.samples_per_fork, minimum=1)
        require_int("aggregation.future_steps", self.future_steps, minimum=1)
        require_int("aggregation.workers", self.workers, minimum=1)
        require_number("aggregation.fork_every_s", self.fork_every_s, minimum=1e-9)
        require_number("aggregation.history_s", self.history_s, minimum=0.0)

    def jobs(self, round_index: int) -> list[EpisodeJob]:
        """The rollouts of round ``round_index``: each round its own seeds, counted up from
        ``base_seed + round_index * rollouts``."""
        return plan_jobs(self.mix, self.rollouts, self.base_seed + round_index * self.rollouts,
                         purpose="closed-loop aggregation")


@dataclass
class RolloutForks:
    """What one planner rollout gave: its labelled episodes and what became of its forks."""

    episodes: list[tuple[int, Episode]]  # (fork frame of the rollout, episode)
    forks: int = 0
    cut_short: int = 0  # the copy ended before its labels were complete
    ends_offroad: int = 0  # the labels end off the road
    outcome: str = ""  # the planner's own outcome on the rollout


def aggregate_rollout(scenario: str, seed: int, driver: Driver, rollout: RolloutConfig,
                      config: AggregationConfig) -> RolloutForks:
    """One closed-loop rollout of ``driver`` with the expert forked off every
    ``config.fork_every_s`` of it; the episodes of the forks whose labels are complete."""
    every = max(1, round(config.fork_every_s / rollout.plan_dt_s))
    label_frames = config.future_steps + config.samples_per_fork - 1
    history_frames = round(config.history_s / rollout.plan_dt_s)
    result = RolloutForks(episodes=[])
    frames_driven = 0

    def fork_here(sim: Simulation) -> None:
        nonlocal frames_driven
        frames_driven += 1
        if (frames_driven - 1) % every:
            return
        result.forks += 1
        fork = sim.fork()
        hand_back(fork.env)
        start = len(fork.episode) - 1  # the fork's frame: the planner's state
        ended = False
        while len(fork.episode) - 1 < start + label_frames and not ended:
            ended = fork.step(None, in_control=False)
        if fork.crashed or len(fork.episode) - 1 < start + label_frames:
            result.cut_short += 1
            return
        if fork.episode.offroad[-1]:
            result.ends_offroad += 1
            return
        fork.episode.sample_from_frame = start  # it ends where the last sample's future does
        result.episodes.append((start, fork.episode.sliced(max(start - history_frames, 0))))

    driver.reset(scenario, seed)
    done = run_rollout(scenario, seed, driver, rollout, on_frame=fork_here)
    result.outcome = outcome(done.trace)
    return result


def fork_file_name(scenario: str, seed: int, frame: int) -> str:
    return f"{file_stem(scenario, seed)}_f{frame:04d}.npz"


@dataclass(frozen=True)
class _RoundJob:
    job: EpisodeJob
    planner: str
    rollout: RolloutConfig
    config: AggregationConfig
    out_dir: str


def _run_round_job(work: _RoundJob) -> dict[str, Any]:
    from chauffeurnet.evaluation.planners import cached_planner

    start = time.perf_counter()
    driver = cached_planner(work.planner, work.config.device)
    forks = aggregate_rollout(work.job.scenario, work.job.seed, driver, work.rollout,
                              work.config)
    files, frames = [], 0
    for frame, episode in forks.episodes:
        name = fork_file_name(work.job.scenario, work.job.seed, frame)
        episode.save(Path(work.out_dir) / name)
        files.append(name)
        frames += len(episode)
    return {"scenario": work.job.scenario, "seed": work.job.seed, "outcome": forks.outcome,
            "forks": forks.forks, "cut_short": forks.cut_short,
            "ends_offroad": forks.ends_offroad, "files": files,
            "samples": len(files) * work.config.samples_per_fork, "frames_saved": frames,
            "wall_s": time.perf_counter() - start}


def run_round(planner: str, out_dir: str | Path, round_index: int, config: AggregationConfig,
              rollout: RolloutConfig | None = None, progress: bool = True, shard: int = 0,
              shards: int = 1) -> dict[str, Any]:
    """Round ``round_index`` of ``planner`` (a checkpoint) into ``out_dir``; returns its
    manifest. A folder holding a round of another planner or other settings is refused.

    With ``shards`` > 1 (a round split over machines by a Hydra launcher) this rolls out shard
    ``shard``'s share (chauffeurnet.parallel.shard_of) beside the other shards, under its own
    lock and manifest (``round.shard-K-of-N.json``); the round without shards afterwards finds
    their rollouts done and writes ``round.json`` of the whole round."""
    rollout = rollout or RolloutConfig()
    out = Path(out_dir)
    jobs = shard_of(config.jobs(round_index), shard, shards)
    # what decides the round's files (not how many processes or which device make them)
    settings = {k: v for k, v in asdict(config).items() if k not in ("workers", "device")}
    identity = {"planner_sha256": file_sha256(planner), "round": round_index,
                "aggregation": _jsonable(settings), "rollout": _jsonable(asdict(rollout))}
    lock, manifest_path = shard_files(out, ROUND_MANIFEST, shard, shards)
    with folder_lock(lock, wait=False, purpose="aggregates a round"):
        done: dict[str, dict[str, Any]] = {}
        for path in sorted(out.glob("round*.json")):  # unreadable: its rollouts are redone
            manifest = read_json_dict(path)
            if manifest and {k: manifest.get(k) for k in identity} != identity:
                raise ConfigError(f"{path} holds a round of another planner or other "
                                  "settings; aggregate into another folder")
            done.update({r["file_stem"]: r for r in manifest.get("rollouts", [])
                         if all((out / f).exists() for f in r["files"])})
        stems = [file_stem(j.scenario, j.seed) for j in jobs]
        todo = [j for j, stem in zip(jobs, stems, strict=True) if stem not in done]
        bar = tqdm(total=len(jobs), initial=len(jobs) - len(todo), desc=f"round {round_index}",
                   unit="rollout", disable=not progress)
        works = [_RoundJob(j, planner, rollout, config, str(out)) for j in todo]
        manifest = _write_round(manifest_path, identity, planner, done, stems)
        for row in map_unordered(_run_round_job, works, config.workers):
            done[file_stem(row["scenario"], row["seed"])] = row
            manifest = _write_round(manifest_path, identity, planner, done, stems)
            bar.update(1)
        bar.close()
        return manifest


def _jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value, default=dict))


def _write_round(path: Path, identity: dict[str, Any], planner: str,
                 done: dict[str, dict[str, Any]], stems: list[str]) -> dict[str, Any]:
    """The manifest of the rollouts ``stems`` (a shard's or the whole round's)."""
    rows = sorted(({**done[stem], "file_stem": stem} for stem in stems if stem in done),
                  key=lambda r: (r["scenario"], r["seed"]))
    manifest = {
        **identity,
        "planner": str(planner),
        "complete": len(rows) == len(stems),
        "rollouts_done": len(rows),
        "rollouts_planned": len(stems),
        "episodes": sum(len(r["files"]) for r in rows),
        "samples": sum(r["samples"] for r in rows),
        "cut_short": sum(r["cut_short"] for r in rows),
        "ends_offroad": sum(r["ends_offroad"] for r in rows),
        "outcomes": dict(sorted(Counter(r["outcome"] for r in rows).items())),
        "rollouts": rows,
    }
    write_json_atomic(path, manifest)
    return manifest


