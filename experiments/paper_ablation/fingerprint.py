"""The fingerprint of a study's episodes (STUDY/data_fingerprint.json): the train and open-loop
stages check that the episodes they use are the ones the study's runs started on, so a run is
never resumed, nor measured, on other data (a collection redone with another mix or count).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from chauffeurnet.atomic import write_json_atomic
from chauffeurnet.data.collection import list_episodes
from experiments.paper_ablation.layout import StudyLayout

FINGERPRINT_NAME = "data_fingerprint.json"


def episode_digest(path: Path) -> str:
    """A digest of an episode's arrays (names, dtypes, shapes, values): equal for episodes
    collected alike even where the files' bytes are not (another zlib, another numpy)."""
    digest = hashlib.blake2b(digest_size=16)
    with np.load(path, allow_pickle=False) as z:
        for name in sorted(z.files):
            array = np.ascontiguousarray(z[name])
            digest.update(f"{name}:{array.dtype.str}:{array.shape};".encode())
            digest.update(array.tobytes())
    return digest.hexdigest()


def data_fingerprint(data_dir: Path) -> dict[str, str]:
    """Episode file name -> digest, of every episode in ``data_dir``; none is an error."""
    episodes = list_episodes(data_dir)
    if not episodes:
        raise FileNotFoundError(f"no episodes in {data_dir}; run the study's collect stage "
                                f"(or give data_dir=)")
    return {p.name: episode_digest(p) for p in episodes}


def _names(names: list[str]) -> str:
    return ", ".join(names[:3]) + (f" and {len(names) - 3} more" if len(names) > 3 else "")


def check_data(layout: StudyLayout, data_dir: Path, record: bool) -> str:
    """Fail, naming the episodes, where ``data_dir`` is not the data of the study's
    fingerprint (resuming on other data would mix two datasets). Without a fingerprint, or
    with ``record`` (no run has started yet), record this data's instead."""
    path = layout.root / FINGERPRINT_NAME
    now = data_fingerprint(data_dir)
    if record or not path.exists():
        write_json_atomic(path, now)
        return f"recorded the fingerprint of {len(now)} episodes in {path}"
    was: dict[str, str] = json.loads(path.read_text())
    kinds = {"missing": sorted(was.keys() - now.keys()), "extra": sorted(now.keys() - was.keys()),
             "different": sorted(n for n in was.keys() & now.keys() if was[n] != now[n])}
    if any(kinds.values()):
        found = "; ".join(f"{len(v)} {k} ({_names(v)})" for k, v in kinds.items() if v)
        raise RuntimeError(
            f"{data_dir} is not the data the study's runs were trained on ({path}): {found}. "
            f"Collect with the study's study.episodes (and the same data_dir), remove the "
            f"extra episodes, or delete {path} to go on with this data on purpose")
    return f"{len(now)} episodes match {path}"
