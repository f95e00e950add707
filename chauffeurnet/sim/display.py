"""A runtime directory for SDL, so that rendering stays quiet on machines without a desktop.

highway-env draws with pygame; SDL's video initialisation prints "error: XDG_RUNTIME_DIR is
invalid or not set in the environment." when the variable is missing (containers, cron, ssh),
which a user reads as a failure although the frames are fine. SDL_VIDEODRIVER=dummy would also
silence it but renders black frames, so we give SDL a private directory instead.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path


def ensure_runtime_dir() -> None:
    """Point XDG_RUNTIME_DIR at a private per-user directory (mode 0700) when it is unset."""
    if os.environ.get("XDG_RUNTIME_DIR"):
        return
    path = Path(tempfile.gettempdir()) / f"chauffeurnet-runtime-{os.getuid()}"
    try:
        path.mkdir(mode=0o700, exist_ok=True)
        info = path.lstat()
        # A directory someone else made (or a link) under the shared temp dir is not ours to use
        private = (stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid()
                   and stat.S_IMODE(info.st_mode) == 0o700)
    except OSError:
        private = False
    os.environ["XDG_RUNTIME_DIR"] = str(path if private else tempfile.mkdtemp(prefix="sdl-"))
