"""Run independent jobs in worker processes, results as they finish."""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Iterable, Iterator
from typing import TypeVar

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
