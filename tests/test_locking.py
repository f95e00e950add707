from __future__ import annotations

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
