"""Exclusive locks on folders among processes: flock on the folder itself, so no lock file is
left behind, and a killed holder releases its lock with its descriptors.

Children forked while a lock is held (DataLoader workers) share its descriptor, so the lock
lasts until they have ended too; a killed trainer's workers end within seconds. flock is
local to one machine: on NFS it may not exclude another machine's processes."""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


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
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            doing = f" {purpose}" if purpose else " holds it"
            raise FolderBusyError(
                f"{folder} is locked: another process{doing} there; wait for it or stop it"
            ) from None
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock
