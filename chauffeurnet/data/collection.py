"""Expert data collection: run seeded episodes with the expert driving, save them, keep a manifest.

Resumable: an episode whose file exists and loads is never collected again nor overwritten; one
that does not load (a crash mid-write leaves only a temp file, but a file damaged later is
possible) is collected again. The manifest, rewritten atomically after every episode, counts the
readable episodes of the folder and names the unreadable ones. One collection at a time holds
the folder, a second is refused; shards of one collection (``collect(shard=, shards=)``) hold
their own.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from chauffeurnet.atomic import read_json_dict, write_json_atomic
from chauffeurnet.config_checks import require_int, require_number
from chauffeurnet.data.episode import Episode, EpisodeFormatError
from chauffeurnet.locking import folder_lock
from chauffeurnet.parallel import map_unordered, shard_files, shard_of
from chauffeurnet.scenario_names import env_id, file_stem
from chauffeurnet.seeds import TRAINING_SEEDS, require_within

MANIFEST_NAME = "manifest.json"


@dataclass(frozen=True)
class EpisodeJob:
    scenario: str
    seed: int
    env_config: dict[str, Any]
    max_steps: int


@dataclass
class EpisodeStats:
    file: str
    scenario: str
    seed: int
    frames: int
    duration_s: float
    collided: bool
    offroad_frames: int
    red_light_violations: int
    wall_s: float | None  # None for episodes found on disk


def plan_jobs(
    mix: Mapping[str, float],
    episodes: int,
    base_seed: int,
    env_config: Mapping[str, Mapping[str, Any]] | None = None,
    max_steps: int = 200,
    purpose: str = "expert collection",
) -> list[EpisodeJob]:
    """Deterministic job list: ``episodes`` split over the mix by weight, seeds counted up.

    Each scenario gets its own seed run base_seed .. base_seed + n - 1, which must lie within
    the training seeds (chauffeurnet.seeds): no episode shares a seed with the evaluation,
    tuning or held-out runs. Bad values raise before any work, naming the option.
    """
    require_int("episodes", episodes, minimum=0)
    require_int("base_seed", base_seed, minimum=0)
    require_int("max_steps", max_steps, minimum=1)
    for name, weight in mix.items():
        require_number(f"mix.{name}", weight, minimum=0.0)
    names = [n for n, w in mix.items() if w > 0]
    if not names:
        raise ValueError(f"scenario mix {dict(mix)} has no scenario with a positive weight")
    for name in names:
        env_id(name)  # fail early on a typo
    weights = np.array([mix[n] for n in names], float)
    # Largest-remainder apportionment: the counts add up to `episodes` exactly.
    exact = episodes * weights / weights.sum()
    counts = np.floor(exact).astype(int)
    for k in np.argsort(-(exact - counts), kind="stable")[: episodes - counts.sum()]:
        counts[k] += 1
    require_within(base_seed, int(counts.max()), TRAINING_SEEDS, purpose)
    env_config = env_config or {}
    return [
        EpisodeJob(name, base_seed + j, dict(env_config.get(name, {})), max_steps)
        for name, count in zip(names, counts, strict=True)
        for j in range(count)
    ]


def run_expert_episode(job: EpisodeJob) -> Episode:
    """One episode with the expert driving, recorded at the policy rate. highway-env's own
    envs (``stock/<id>``) are driven as the evaluation drives them (chauffeurnet.sim.stock:
    our expert as the ego, the env's time limit for the expert to arrive), ``max_steps`` frames
    at most."""
    import gymnasium

    from chauffeurnet.scenario_names import is_ours

    if not is_ours(job.scenario):
        return _stock_expert_episode(job)

    import chauffeurnet.sim  # noqa: F401  (registers the environments)
    from chauffeurnet.data.recorder import Recorder

    env = gymnasium.make(env_id(job.scenario), config={**job.env_config, "ego": "expert"})
    try:
        env.reset(seed=job.seed)
        recorder = Recorder(env)
        recorder.episode.scenario = job.scenario  # the short name, as in file names
        recorder.record()
        for _ in range(job.max_steps):
            _, _, terminated, truncated, _ = env.step(None)
            recorder.record()
            if terminated or truncated:
                break
        return recorder.episode
    finally:
        env.close()


def _stock_expert_episode(job: EpisodeJob) -> Episode:
    from chauffeurnet.evaluation.rollout import RolloutConfig, run_rollout

    episode = run_rollout(job.scenario, job.seed, None,
                          RolloutConfig(env_config=dict(job.env_config))).episode
    return episode if len(episode) <= job.max_steps + 1 else episode.sliced(0, job.max_steps + 1)


def _collect_one(args: tuple[EpisodeJob, str]) -> EpisodeStats:
    job, out_dir = args
    start = time.perf_counter()
    episode = run_expert_episode(job)
    path = Path(out_dir) / _file_name(job)
    episode.save(path)
    return _stats(path, episode, time.perf_counter() - start)


def _stats(path: Path, episode: Episode, wall_s: float | None) -> EpisodeStats:
    times = episode.times_s
    return EpisodeStats(
        file=path.name,
        scenario=episode.scenario,
        seed=int(episode.seed),
        frames=len(episode),
        duration_s=float(times[-1] - times[0]) if len(times) else 0.0,
        collided=bool(episode.crashed.any()),
        offroad_frames=int(episode.offroad.sum()),
        red_light_violations=int(episode.red_light_violation.sum()),
        wall_s=wall_s,
    )


def collect(
    jobs: list[EpisodeJob],
    out_dir: str | os.PathLike,
    workers: int = 1,
    progress: bool = True,
    shard: int = 0,
    shards: int = 1,
) -> dict[str, Any]:
    """Collect every job not already on disk, in ``workers`` processes; returns the manifest.
    Another collection into ``out_dir`` still running makes this one raise FolderBusyError.

    With ``shards`` > 1 (a collection split over machines by a Hydra launcher) this collects
    shard ``shard``'s share of the jobs (chauffeurnet.parallel.shard_of) beside the other
    shards, holding only its own lock and writing its own manifest
    (``manifest.shard-K-of-N.json``); the same command without shards afterwards collects
    nothing more and writes ``manifest.json`` of the whole folder."""
    require_int("workers", workers, minimum=1)
    mine = shard_of(jobs, shard, shards)
    out = Path(out_dir)
    lock, manifest_path = shard_files(out, MANIFEST_NAME, shard, shards)
    with folder_lock(lock, wait=False, purpose="collects episodes"):
        done, unreadable = _episodes_on_disk(out)
        todo = [job for job in mine if _file_name(job) not in done]
        bar = tqdm(total=len(mine), initial=len(mine) - len(todo), desc="collect", unit="ep",
                   disable=not progress)
        for stats in map_unordered(_collect_one, [(job, str(out)) for job in todo], workers):
            done[stats.file] = asdict(stats)
            unreadable.discard(stats.file)
            _write_manifest(manifest_path, done, unreadable, mine)
            bar.update(1)
        bar.close()
        return _write_manifest(manifest_path, done, unreadable, mine)


def _file_name(job: EpisodeJob) -> str:
    return f"{file_stem(job.scenario, job.seed)}.npz"


def _episodes_on_disk(out: Path) -> tuple[dict[str, dict[str, Any]], set[str]]:
    """The stats of every episode file of ``out`` that loads (the collection times of its
    manifests, shards' included, kept), and the names of those that do not."""
    earlier = {e.get("file"): e for manifest in sorted(out.glob("manifest*.json"))
               for e in read_json_dict(manifest).get("episodes", []) if isinstance(e, dict)
               and e.get("wall_s") is not None}
    done: dict[str, dict[str, Any]] = {}
    unreadable: set[str] = set()
    for path in list_episodes(out):
        try:
            episode = Episode.load(path)
        except EpisodeFormatError:
            unreadable.add(path.name)
            continue
        done[path.name] = asdict(_stats(path, episode, earlier.get(path.name, {}).get("wall_s")))
    return done, unreadable


def _write_manifest(
    path: Path, done: dict[str, dict[str, Any]], unreadable: set[str], jobs: list[EpisodeJob]
) -> dict[str, Any]:
    wanted = {_file_name(j) for j in jobs}
    episodes = sorted(done.values(), key=lambda e: (e["scenario"], e["seed"]))
    per_scenario: dict[str, dict[str, Any]] = {}
    for e in episodes:
        s = per_scenario.setdefault(
            e["scenario"],
            {"episodes": 0, "frames": 0, "collisions": 0, "offroad_frames": 0,
             "red_light_violations": 0, "seeds": []},
        )
        s["episodes"] += 1
        s["frames"] += e["frames"]
        s["collisions"] += int(e["collided"])
        s["offroad_frames"] += e["offroad_frames"]
        s["red_light_violations"] += e["red_light_violations"]
        s["seeds"].append(e["seed"])
    manifest = {
        "episodes_total": len(episodes),
        "frames_total": sum(e["frames"] for e in episodes),
        "missing": sorted(wanted - set(done)),
        # outside this job list and not loadable: training over the folder would stop at them
        "unreadable": sorted(unreadable),
        "per_scenario": per_scenario,
        "episodes": episodes,
    }
    write_json_atomic(path, manifest)
    return manifest


def list_episodes(data_dir: str | os.PathLike) -> list[Path]:
    """Episode files of a collection folder, sorted by name (scenario, seed)."""
    return sorted(p for p in Path(data_dir).glob("*.npz") if not p.name.startswith("."))


def training_episodes(data_config: Mapping[str, Any]) -> list[Path]:
    """The episode files a training config reads (its ``data`` section): those of ``dir`` and
    of each of ``extra_dirs`` (more collection folders, e.g. a targeted collection beside the
    main one), sorted by name. Training splits them by name (``split_episodes``), so the same
    name in two folders is refused, naming both files."""
    folders = [data_config["dir"], *(data_config.get("extra_dirs") or [])]
    by_name: dict[str, Path] = {}
    for folder in folders[1:]:
        if not Path(folder).is_dir():
            raise FileNotFoundError(f"data.extra_dirs: {folder} is not a folder")
    for folder in folders:
        for path in list_episodes(folder):
            if path.name in by_name:
                raise ValueError(f"data.extra_dirs: {path} and {by_name[path.name]} have the "
                                 "same name; the train / validation split is by file name")
            by_name[path.name] = path
    return [by_name[name] for name in sorted(by_name)]
