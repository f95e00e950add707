"""study.json: what a study ran, where, with which commit and seeds, and how long each stage took.

The file is rewritten atomically (temporary file in the same folder, then rename) after every
stage, so a study killed at any point leaves the last complete record, never a torn one. Two
invocations may work on one study at once (one model evaluated while others train): each save
re-reads the file under a lock on the study folder and adds what this invocation did since its
last save, so neither erases the other's record.
"""

from __future__ import annotations

import datetime as dt
import json
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

from chauffeurnet.atomic import write_json_atomic
from chauffeurnet.locking import folder_lock

REPO = Path(__file__).resolve().parents[2]


def git_state(repo: Path = REPO) -> dict[str, Any]:
    """The commit checked out and the tracked files that differ from it (None outside git)."""
    def git(*args: str) -> str | None:
        try:
            return subprocess.run(["git", "-C", str(repo), *args], capture_output=True,
                                  text=True, check=True).stdout
        except (OSError, subprocess.CalledProcessError):
            return None

    commit = git("rev-parse", "HEAD")
    commit = commit and commit.strip()
    status = git("status", "--porcelain", "--untracked-files=no")
    changed = None if status is None else [line[3:] for line in status.splitlines()]
    return {"commit": commit, "dirty": None if changed is None else bool(changed),
            "changed_files": changed}


def machine_info() -> dict[str, Any]:
    info: dict[str, Any] = {
        "node": platform.node(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "python": sys.version.split()[0],
    }
    try:
        import torch

        info["torch"] = torch.__version__
        if torch.cuda.is_available():
            info["cuda_devices"] = [torch.cuda.get_device_name(k)
                                    for k in range(torch.cuda.device_count())]
    except ImportError:
        pass
    return info


def now_iso() -> str:
    return dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")


def new_record() -> dict[str, Any]:
    return {"created_at": now_iso(), "invocations": [], "stages": {}}


class StudyRecord:
    """The contents of study.json; every stage attempt (ran, skipped or failed) is appended.
    ``data`` is the file as this invocation last wrote it, other invocations' entries included."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.data: dict[str, Any] = self._read()
        # What this invocation added since its last save (written by the next one).
        self._new_invocations: list[dict[str, Any]] = []
        self._new_attempts: list[tuple[str, dict[str, Any]]] = []

    def _read(self) -> dict[str, Any]:
        return json.loads(self.path.read_text()) if self.path.exists() else new_record()

    def start_invocation(self, argv: list[str], options: dict[str, Any],
                         seeds: dict[str, Any]) -> None:
        """A new run of the study command: this machine and commit become the current ones;
        earlier ones stay in ``invocations`` (a study resumed elsewhere shows both)."""
        self._new_invocations.append(
            {"started_at": now_iso(), "argv": argv, "git": git_state(), "machine": machine_info(),
             "options": options, "seeds": seeds})
        self.save()

    def add_attempt(self, stage: str, status: str, wall_s: float, commands: list[str],
                    note: str = "") -> None:
        self._new_attempts.append(
            (stage, {"status": status, "finished_at": now_iso(), "wall_s": round(wall_s, 2),
                     "commands": commands, "note": note}))
        self.save()

    def save(self) -> Path:
        with folder_lock(self.path.parent):
            data = self._read()
            data["invocations"].extend(self._new_invocations)
            for stage, attempt in self._new_attempts:
                data["stages"].setdefault(stage, []).append(attempt)
            if self._new_invocations:  # the latest invocation started is the current one
                latest = self._new_invocations[-1]
                data.update({key: latest[key] for key in ("git", "machine", "options", "seeds")})
            write_json_atomic(self.path, data)
        self.data = data
        self._new_invocations, self._new_attempts = [], []
        return self.path
