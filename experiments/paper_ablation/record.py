"""study.json: what a study ran, where, with which commit and seeds, and how long each stage took.

The file is rewritten atomically (temporary file in the same folder, then rename) after every
stage, so a study killed at any point leaves the last complete record, never a torn one.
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


class StudyRecord:
    """The contents of study.json; every stage attempt (ran, skipped or failed) is appended."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.data: dict[str, Any] = (json.loads(self.path.read_text()) if self.path.exists()
                                     else {"created_at": now_iso(), "invocations": [],
                                           "stages": {}})

    def start_invocation(self, argv: list[str], options: dict[str, Any],
                         seeds: dict[str, Any]) -> None:
        """A new run of the study command: this machine and commit become the current ones;
        earlier ones stay in ``invocations`` (a study resumed elsewhere shows both)."""
        invocation = {"started_at": now_iso(), "argv": argv, "git": git_state(),
                      "machine": machine_info()}
        self.data["invocations"].append(invocation)
        self.data.update(git=invocation["git"], machine=invocation["machine"], options=options,
                         seeds=seeds)
        self.save()

    def add_attempt(self, stage: str, status: str, wall_s: float, commands: list[str],
                    note: str = "") -> None:
        self.data["stages"].setdefault(stage, []).append(
            {"status": status, "finished_at": now_iso(), "wall_s": round(wall_s, 2),
             "commands": commands, "note": note})
        self.save()

    def save(self) -> Path:
        return write_json_atomic(self.path, self.data)
