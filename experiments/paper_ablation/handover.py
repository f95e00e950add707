"""Carry an unfinished study to another machine, without its episodes, and check that the
episodes collected there again are the ones its runs were trained on.

A study at the defaults takes longer than one machine may be held (README, Cost). Its runs
resume from last.pt, and its collection is seeded, so a new machine needs only the study's
small files: the record, the runs' resumable checkpoints and the later stages' results. The
episodes (tens of MB) are collected again by the study's own collect stage, and the train
stage compares them with the fingerprint of the data the runs started on
(STUDY/data_fingerprint.json) before it trains.

    # on the machine that stops
    python -m experiments.paper_ablation.handover export --study outputs/paper_ablation \\
        --to experiments/results/paper_ablation_handover
    # on the next one: bring the files back, then the study's usual command continues it
    python -m experiments.paper_ablation.handover import \\
        --from experiments/results/paper_ablation_handover --study outputs/paper_ablation
    python -m experiments.paper_ablation.run --study outputs/paper_ablation ...

What is carried: study.json, data_fingerprint.json, every run's last.pt, best.pt and
metrics.csv and the snapshots its pick will still compare, the picks' CSVs, the open-loop
JSON and the closed-loop CSVs (not the GIFs). Paths inside them name the study's folder, so
import into a folder of the same absolute path; elsewhere the study finds its picks and
evaluations stale (they name other checkpoints) and makes them again.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from chauffeurnet.atomic import write_json_atomic
from chauffeurnet.data.collection import list_episodes
from experiments.paper_ablation import stages as st
from experiments.paper_ablation.layout import StudyLayout

FINGERPRINT_NAME = "data_fingerprint.json"
# The later stages' results that are small and that a resumed study would otherwise redo.
RESULT_PATTERNS = ("pick/*/*.csv", "open_loop/*.json", "closed_loop/**/*.csv",
                   "closed_loop/**/*.json")


def episode_digest(path: Path) -> str:
    """A digest of an episode's arrays (names, dtypes, shapes, values): equal for episodes
    collected alike, whatever the npz file's own bytes (zip timestamps)."""
    digest = hashlib.blake2b(digest_size=16)
    with np.load(path, allow_pickle=False) as z:
        for name in sorted(z.files):
            array = np.ascontiguousarray(z[name])
            digest.update(f"{name}:{array.dtype.str}:{array.shape};".encode())
            digest.update(array.tobytes())
    return digest.hexdigest()


def data_fingerprint(data_dir: Path) -> dict[str, str]:
    """Episode file name -> digest, of every episode in ``data_dir``."""
    return {p.name: episode_digest(p) for p in list_episodes(data_dir)}


def check_or_record_data(layout: StudyLayout, data_dir: Path) -> str:
    """Before training: the first time, record the data's fingerprint; later, fail, naming
    the episodes, where the data is not the one recorded (a resumed run would otherwise mix
    two datasets)."""
    path = layout.root / FINGERPRINT_NAME
    now = data_fingerprint(data_dir)
    if not path.exists():
        write_json_atomic(path, now)
        return f"recorded the fingerprint of {len(now)} episodes in {path}"
    recorded: dict[str, str] = json.loads(path.read_text())
    differ = sorted(name for name in recorded.keys() | now.keys()
                    if recorded.get(name) != now.get(name))
    if differ:
        shown = ", ".join(differ[:5]) + (f" and {len(differ) - 5} more" if len(differ) > 5 else "")
        raise RuntimeError(
            f"{data_dir} is not the data the study's runs were trained on ({path}): "
            f"{len(differ)} episode(s) missing, extra or different: {shown}. Collect with the "
            f"study's own options, or start a new study folder")
    return f"{len(now)} episodes match {path}"


def carried_files(layout: StudyLayout) -> list[Path]:
    """The files ``export`` copies, relative to the study folder."""
    root = layout.root
    record = json.loads(layout.record.read_text()) if layout.record.exists() else {}
    options = record.get("options", {})
    files = [p for p in (layout.record, root / FINGERPRINT_NAME) if p.exists()]
    for run_dir in sorted(p for p in layout.runs.glob("*") if p.is_dir()):
        files += [run_dir / name for name in ("last.pt", "best.pt", "metrics.csv")
                  if (run_dir / name).exists()]
        files += pick_snapshots(run_dir, int(options.get("steps", st.StudyOptions.steps)),
                                int(options.get("snapshot_every", st.StudyOptions.snapshot_every)),
                                int(options.get("pick_last", st.StudyOptions.pick_last)))
    for pattern in RESULT_PATTERNS:
        files += sorted(root.glob(pattern))
    return [p.relative_to(root) for p in files]


def pick_snapshots(run_dir: Path, steps: int, snapshot_every: int, pick_last: int) -> list[Path]:
    """The run's snapshots that its pick will compare once it reaches ``steps``."""
    first = steps - (pick_last - 1) * snapshot_every
    return [p for p in sorted((run_dir / "snapshots").glob("step_*.pt"))
            if pick_last > 0 and st.snapshot_step(p) >= first]


def export(study: Path, to: Path) -> list[Path]:
    """Copy the carried files of ``study`` into the new folder ``to`` (made whole: a
    temporary folder beside it, renamed at the end)."""
    layout = StudyLayout(study)
    if not layout.record.exists():
        raise FileNotFoundError(f"{layout.record}: not a study folder (no study.json)")
    if to.exists():
        raise FileExistsError(f"{to} exists; export into a new folder")
    files = carried_files(layout)
    to.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=to.parent, prefix=f".{to.name}."))
    try:
        for rel in files:
            (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(study / rel, tmp / rel)
        tmp.rename(to)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return files


def import_(source: Path, study: Path) -> list[Path]:
    """Copy an export into ``study``; a file the study already has stops it, before anything
    is copied (nothing is overwritten)."""
    if not (source / "study.json").exists():
        raise FileNotFoundError(f"{source}: not an export of a study (no study.json)")
    files = sorted(p.relative_to(source) for p in source.rglob("*") if p.is_file())
    clashes = [rel for rel in files if (study / rel).exists()]
    if clashes:
        raise FileExistsError(f"{study} already has {', '.join(map(str, clashes[:5]))}"
                              f"{' ...' if len(clashes) > 5 else ''}; import into a new study "
                              f"folder")
    for rel in files:
        (study / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source / rel, study / rel)
    return files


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
        files = export(a.study.resolve(), a.to.resolve())
        size_mb = sum((a.to / f).stat().st_size for f in files) / 1e6
        print(f"exported {len(files)} files ({size_mb:.1f} MB) to {a.to}")
    else:
        files = import_(a.source.resolve(), a.study.resolve())
        print(f"imported {len(files)} files into {a.study}")


if __name__ == "__main__":
    main()
