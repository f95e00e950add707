from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys

import pytest

from chauffeurnet.locking import FolderBusyError, folder_lock

HOLD = """
import sys, time
from chauffeurnet.locking import folder_lock
with folder_lock(sys.argv[1]):
    print("held", flush=True)
    time.sleep(60)
"""


def test_a_held_folder_is_refused_without_waiting_and_freed_when_its_holder_dies(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(tmp_path)],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(FolderBusyError, match=str(tmp_path)), \
                folder_lock(tmp_path, wait=False):
            pass
    finally:
        holder.kill()
        holder.wait()
    with folder_lock(tmp_path, wait=False):  # a killed holder leaves no stale lock
        assert list(tmp_path.iterdir()) == []  # nor a lock file


HOLD_WITH_CHILD = """
import multiprocessing, sys, time
from chauffeurnet.locking import folder_lock
def child_main(started):
    started.set()  # the fork hooks ran before this: the child has closed its copies
    time.sleep(60)
with folder_lock(sys.argv[1]):
    fork = multiprocessing.get_context("fork")
    started = fork.Event()
    child = fork.Process(target=child_main, args=(started,))
    child.start()  # as a DataLoader worker is forked from a trainer holding its out_dir
    started.wait(30)
    print(child.pid, flush=True)
    time.sleep(60)
"""


def test_a_killed_holders_orphaned_child_does_not_hold_the_lock(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", HOLD_WITH_CHILD, str(tmp_path)],
                              stdout=subprocess.PIPE, text=True)
    child_pid = int(holder.stdout.readline())
    try:
        with pytest.raises(FolderBusyError), folder_lock(tmp_path, wait=False):
            pass  # the holder itself still holds it
        holder.kill()  # kill -9: the forked child lives on, orphaned
        holder.wait()
        os.kill(child_pid, 0)  # still running
        with folder_lock(tmp_path, wait=False):  # a rerun is not refused
            pass
    finally:
        holder.kill()
        holder.wait()
        with contextlib.suppress(ProcessLookupError):
            os.kill(child_pid, signal.SIGKILL)
