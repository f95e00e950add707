"""Carry an unfinished study to another machine, without its episodes, and check that the
episodes collected there again are the ones its runs were trained on.

A study at the defaults takes longer than one machine may be held (README, Cost). Its runs
resume from last.pt, and its collection is seeded, so a new machine needs only the study's
small files: the record, the runs' resumable checkpoints and the later stages' results. The
episodes are collected again by the study's own collect stage, and the train and open-loop
stages compare them with the fingerprint of the data the runs started on
(STUDY/data_fingerprint.json) before they use them.

    # on the machine that stops
    python -m experiments.paper_ablation.handover export --study outputs/paper_ablation \\
        --to experiments/results/paper_ablation_handover
    # on the next one, before the study command runs there (it writes study.json)
    python -m experiments.paper_ablation.handover import \\
        --from experiments/results/paper_ablation_handover --study outputs/paper_ablation
    python -m experiments.paper_ablation.run --study outputs/paper_ablation ...   # continues

What is carried: study.json, data_fingerprint.json, every run's last.pt (a finished run's with its
planning weights only: chauffeurnet.training.export), metrics.csv, best.pt (planning weights
only) and the snapshots its pick compares,
the picks' CSVs and inputs, the open-loop JSON, and the closed-loop CSVs and sources (not the
GIFs). Paths inside them name the study's folder, so import into a folder of the same absolute path;
elsewhere the study finds its picks and evaluations stale (they name other checkpoints) and
makes them again.
"""

from __future__ import annotations

import argparse
import filecmp
import hashlib
import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from chauffeurnet.atomic import atomic_dir, atomic_path, write_json_atomic
from chauffeurnet.data.collection import list_episodes
from chauffeurnet.training.checkpoint import load_checkpoint
from chauffeurnet.training.export import export_for_planning
from experiments.paper_ablation import stages as st
from experiments.paper_ablation.layout import StudyLayout, pick_rows
from experiments.pick_checkpoint import INPUTS_NAME

FINGERPRINT_NAME = "data_fingerprint.json"
# The later stages' results that are small and that a resumed study would otherwise redo.
RESULT_PATTERNS = ("pick/*/pick.csv", f"pick/*/{INPUTS_NAME}", "open_loop/*.json",
                   "closed_loop/**/*.csv", f"closed_loop/**/{st.SOURCE_NAME}")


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
                                f"(or give --data)")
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
            f"Collect with the study's --episodes (and the same --data), remove the extra "
            f"episodes, or delete {path} to go on with this data on purpose")
    return f"{len(now)} episodes match {path}"


def _options(layout: StudyLayout) -> dict[str, Any]:
    record = json.loads(layout.record.read_text()) if layout.record.exists() else {}
    return record.get("options", {})


def pick_snapshots(run_dir: Path, steps: int, snapshot_every: int, pick_last: int) -> list[Path]:
    """The run's snapshots that its pick compares once it reaches ``steps``: the last
    ``pick_last`` multiples of ``snapshot_every``."""
    if pick_last <= 0 or snapshot_every <= 0:
        return []
    candidates = range(snapshot_every, steps + 1, snapshot_every)[-pick_last:]
    if not candidates:
        return []
    return sorted((p for p in (run_dir / "snapshots").glob("step_*.pt")
                   if st.snapshot_step(p) >= candidates[0]), key=st.snapshot_step)


def _picked_from(pick_dir: Path, root: Path) -> list[Path]:
    """The checkpoints a pick ranks that lie in the study folder."""
    named = [Path(r["checkpoint"]) for r in pick_rows(pick_dir)]
    return [p for p in named if p.is_relative_to(root) and p.exists()]


def carried_files(layout: StudyLayout) -> list[Path]:
    """The files ``export`` copies, relative to the study folder."""
    root, options = layout.root, _options(layout)
    defaults = st.StudyOptions(root)

    def option(name: str) -> int:
        return int(options.get(name, getattr(defaults, name)))

    files = {p for p in (layout.record, root / FINGERPRINT_NAME) if p.exists()}
    for run_dir in (p for p in layout.runs.glob("*") if p.is_dir()):
        files |= {run_dir / n for n in ("last.pt", "best.pt", "metrics.csv")
                  if (run_dir / n).exists()}
        files |= set(pick_snapshots(run_dir, option("steps"), option("snapshot_every"),
                                    option("pick_last")))
    for pattern in RESULT_PATTERNS:
        files |= set(root.glob(pattern))
    for pick_csv in root.glob(RESULT_PATTERNS[0]):
        files |= set(_picked_from(pick_csv.parent, root))
    return sorted(p.relative_to(root) for p in files)


def _data_dir(layout: StudyLayout) -> Path:
    data_dir = _options(layout).get("data_dir")
    return Path(data_dir) if data_dir else layout.data


def finished(last: Path, steps: int) -> bool:
    """``last`` has reached both the study's latest ``steps`` and the steps it was trained
    toward (a run the study once trained longer is not finished at a later, shorter
    --steps)."""
    state = load_checkpoint(last)
    step = int(state["step"])
    return step >= steps and step >= int(state.get("config", {}).get("steps", steps))


def export(study: Path, to: Path) -> list[Path]:
    """Copy the carried files of ``study`` into the new folder ``to``, made whole: a
    temporary folder beside it, renamed at the end. A study without a data fingerprint (one
    that began training before there were fingerprints) gets one of its data folder."""
    layout = StudyLayout(study)
    if not layout.record.exists():
        raise FileNotFoundError(f"{layout.record}: not a study folder (no study.json)")
    if to.exists():
        raise FileExistsError(f"{to} exists; export into a new folder")
    files = carried_files(layout)
    steps = int(_options(layout).get("steps", st.StudyOptions(study).steps))
    with atomic_dir(to) as tmp:
        for rel in files:
            (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
            if rel.parts[0] == "runs" and (rel.name == "best.pt" or (
                    rel.name == "last.pt" and finished(study / rel, steps))):
                # Nothing resumes from best.pt, nor the study from a finished run's last.pt
                # (which tells it the run is trained): their planning weights are all they need,
                # a quarter of a resumable last.pt. Training refuses to resume such a file.
                export_for_planning(study / rel, tmp / rel)
            else:
                shutil.copy2(study / rel, tmp / rel)
        if not (tmp / FINGERPRINT_NAME).exists():
            write_json_atomic(tmp / FINGERPRINT_NAME, data_fingerprint(_data_dir(layout)))
            files.append(Path(FINGERPRINT_NAME))
    return files


def import_(source: Path, study: Path) -> tuple[list[Path], str]:
    """Copy an export into ``study``, each file whole, and a note about its folder. A file the
    study has with other contents stops it before anything is copied; the same contents are
    skipped, so an interrupted import can be run again."""
    if not (source / "study.json").exists():
        raise FileNotFoundError(f"{source}: not an export of a study (no study.json)")
    files = sorted(p.relative_to(source) for p in source.rglob("*") if p.is_file())
    clashes = [rel for rel in files if (study / rel).exists()
               and not filecmp.cmp(source / rel, study / rel, shallow=False)]
    if clashes:
        raise FileExistsError(f"{study} already has other {_names([str(c) for c in clashes])}; "
                              f"import into a folder before the study command runs there")
    for rel in files:
        if not (study / rel).exists():
            with atomic_path(study / rel) as tmp:
                shutil.copy2(source / rel, tmp)
    exported_from = _options(StudyLayout(source)).get("root")
    note = ("" if exported_from in (None, str(study)) else
            f"; it was exported from {exported_from}, which its picks and evaluations name, so "
            f"the study makes them again here")
    return files, note


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m experiments.paper_ablation.handover",
                                description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = p.add_subparsers(dest="command", required=True)
    out = commands.add_parser("export", help="copy a study's small files into a new folder")
    out.add_argument("--study", type=Path, required=True)
    out.add_argument("--to", type=Path, required=True)
    back = commands.add_parser("import", help="copy an export into a study folder")
    back.add_argument("--from", dest="source", type=Path, required=True)
    back.add_argument("--study", type=Path, required=True)
    a = p.parse_args(argv)
    if a.command == "export":
        to = a.to.resolve()
        files = export(a.study.resolve(), to)
        size_mb = sum((to / f).stat().st_size for f in files) / 1e6
        print(f"exported {len(files)} files ({size_mb:.1f} MB) to {to}")
    else:
        files, note = import_(a.source.resolve(), a.study.resolve())
        print(f"imported {len(files)} files into {a.study}{note}")


if __name__ == "__main__":
    main()
