"""Run independent jobs in worker processes, results as they finish; split jobs into shards for
processes on other machines (Hydra launchers)."""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import TypeVar

from chauffeurnet.config_checks import ConfigError, require_int

T = TypeVar("T")
R = TypeVar("R")


def map_unordered(fn: Callable[[T], R], items: Iterable[T], workers: int) -> Iterator[R]:
    """``fn`` over ``items`` in ``workers`` processes (in this one when workers <= 1 or there is
    at most one item), yielding results in completion order.

    spawn, not fork: workers start clean (no inherited highway-env class patches, no torch
    threads); ``fn`` must therefore be importable at module level.
    """
    items = list(items)
    if workers <= 1 or len(items) <= 1:
        yield from map(fn, items)
        return
    with mp.get_context("spawn").Pool(workers) as pool:
        yield from pool.imap_unordered(fn, items)


def shard_of(jobs: list[T], shard: int, shards: int) -> list[T]:
    """Shard ``shard`` of ``shards``: every shards-th job from the shard-th on. Striding gives
    each shard a share of every scenario, so shards take about as long as each other however
    much the scenarios' episodes differ in cost."""
    require_int("shards", shards, minimum=1)
    if require_int("shard", shard, minimum=0) >= shards:
        raise ConfigError(f"shard={shard} shards={shards}: expected shard in 0 .. shards - 1")
    return jobs[shard::shards]


def shard_files(folder: Path, manifest_name: str, shard: int, shards: int) -> tuple[Path, Path]:
    """Where a job that fills ``folder`` in shard ``shard`` of ``shards`` holds its lock and
    writes its manifest: the folder and ``manifest_name`` itself when unsharded, else a lock
    folder and a manifest of the shard's own (``round.json`` -> ``round.shard-K-of-N.json``),
    so that shards run side by side and the unsharded rerun merges them."""
    if shards == 1:
        return folder, folder / manifest_name
    part = f"shard-{shard}-of-{shards}"
    stem, dot, suffix = manifest_name.partition(".")
    return folder / f".{part}", folder / f"{stem}.{part}{dot}{suffix}"
