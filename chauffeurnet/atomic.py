"""Files that appear whole or not at all: write to a temporary name beside the target, then
rename onto it (``os.replace`` is atomic within one file system). A killed run leaves the old
file, or none, never half a new one. Beside them, reading such files back."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

# mkstemp makes files readable by their owner only; the renamed file gets the usual mode.
_UMASK = os.umask(0)
os.umask(_UMASK)


@contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = "") -> Iterator[Path]:
    """A fresh temporary path beside ``path`` (its folder created) to write to. It is renamed
    onto ``path`` when the block ends, and removed when the block raises. ``suffix`` ends the
    temporary name, for writers that pick the format from it (``.png``, ``.gif``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=f".tmp{suffix}")
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextmanager
def atomic_dir(path: str | os.PathLike) -> Iterator[Path]:
    """A fresh temporary folder beside ``path`` to fill; renamed onto ``path`` when the block
    ends (which fails if ``path`` is a folder with files), removed with its contents when the
    block raises."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_UMASK)  # mkdtemp's folder is its owner's only
        os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_json_atomic(path: str | os.PathLike, data: Any) -> Path:
    """``data`` as indented JSON with a final newline."""
    return write_text_atomic(path, json.dumps(data, indent=1) + "\n")


def torch_save_atomic(path: str | os.PathLike, obj: Any) -> Path:
    """``torch.save(obj)`` to a temporary name, renamed onto ``path``. It writes through an open
    file: given a path, torch names the zip's root folder after the file, here the random
    temporary name, so the same state gave different bytes each time (git saw every re-export of
    unchanged weights as a change); through a file object the root is torch's fixed ``archive``."""
    import torch  # here, not at the top: most users of this module never need torch

    with atomic_path(path) as tmp, tmp.open("wb") as f:
        torch.save(obj, f)
    return Path(path)


def read_json_dict(path: str | os.PathLike) -> dict[str, Any]:
    """The JSON object in ``path``; {} when the file is missing, unreadable or not an object
    (a manifest that its folder's files can rebuild)."""
    try:
        value = json.loads(Path(path).read_text())
    except (FileNotFoundError, json.JSONDecodeError, UnicodeDecodeError):
        return {}
    return value if isinstance(value, dict) else {}


def file_sha256(path: str | os.PathLike) -> str:
    digest = hashlib.sha256()
    with Path(path).open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
