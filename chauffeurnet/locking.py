"""Exclusive locks on folders among processes: flock on the folder itself, so no lock file is
left behind, and a killed holder releases its lock with its descriptors.

A forked child (a DataLoader worker) shares the lock's descriptor: kept, it would hold the lock
for as long as the child lives, and a rerun right after a kill -9 of the holder would be refused
until the orphaned children exit. Each child therefore closes its copies as it starts, which
leaves the holder's lock in place (flock is released when the last descriptor of the holder's
open file closes). flock is local to one machine: on NFS it may not exclude another machine's
processes."""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

_HELD_FDS: set[int] = set()  # descriptors of the locks this process holds


def _close_in_child() -> None:
    for fd in _HELD_FDS:
        os.close(fd)
    _HELD_FDS.clear()


os.register_at_fork(after_in_child=_close_in_child)


class FolderBusyError(RuntimeError):
    """Another process holds the folder's lock."""


@contextmanager
def folder_lock(folder: str | os.PathLike, wait: bool = True, purpose: str = "") -> Iterator[None]:
    """Hold an exclusive lock on ``folder`` (created if missing) while the block runs.

    ``wait=False``: raise FolderBusyError at once if another process holds it; ``purpose``
    says in that error what the holder is doing (``"trains a model"``)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder, os.O_RDONLY)
    owner_pid = os.getpid()
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            doing = f" {purpose}" if purpose else " holds it"
            raise FolderBusyError(
                f"{folder} is locked: another process{doing} there; wait for it or stop it"
            ) from None
        _HELD_FDS.add(fd)
        yield
    finally:
        # a forked child that runs this block's end has closed its copy already (and the
        # number may name another file by now)
        if os.getpid() == owner_pid:
            _HELD_FDS.discard(fd)
            os.close(fd)  # closing the descriptor releases the lock
