"""Where a study keeps what, and which files stand for each model (the study's own or given).

    STUDY/study.json                     the record (record.py)
    STUDY/data/                          collected expert episodes (manifest.json)
    STUDY/runs/m0 .. m4/                 training runs: metrics.csv, best.pt, last.pt
    STUDY/multirun/                      Hydra's sweep folder (configs and logs per job)
    STUDY/pick/m0 .. m4/                 the closed-loop pick of each run's checkpoint (pick.csv)
    STUDY/open_loop/m0.json ..           open-loop metrics (the Figure 8 data)
    STUDY/closed_loop/m0/paper, /rest    closed-loop suites: the paper's three scenarios, the rest
    STUDY/closed_loop/expert, ...        the reference planners, when the study evaluates them
    STUDY/report/                        report.md and its tables and figures
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

SUITE_PARTS = ("paper", "rest")
# The planner spec of each reference the study can evaluate itself (the BC clone needs its
# own training pipeline, chauffeurnet/baselines: its folder is given with --reference).
REFERENCE_PLANNERS = {"expert": "expert", "constant velocity": "constant-velocity"}


@dataclass(frozen=True)
class StudyLayout:
    root: Path

    @property
    def record(self) -> Path:
        return self.root / "study.json"

    @property
    def data(self) -> Path:
        return self.root / "data"

    @property
    def runs(self) -> Path:
        return self.root / "runs"

    @property
    def multirun(self) -> Path:
        return self.root / "multirun"

    @property
    def report(self) -> Path:
        return self.root / "report"

    def logs(self, stage: str) -> Path:
        return self.root / "logs" / stage

    def run_dir(self, model: str) -> Path:
        return self.runs / model

    def pick(self, model: str) -> Path:
        return self.root / "pick" / model

    def open_loop(self, model: str) -> Path:
        return self.root / "open_loop" / f"{model}.json"

    def closed_loop(self, planner: str, part: str | None = None) -> Path:
        folder = self.root / "closed_loop" / planner.replace(" ", "-")
        return folder / part if part else folder


@dataclass
class ModelSources:
    """The files standing for one model; ``given`` marks the parts supplied by hand, which
    the study neither trains, evaluates nor overwrites."""

    checkpoint: Path
    metrics_csv: Path | None
    open_loop_json: Path
    closed_loop_dirs: list[Path]
    given: set[str] = field(default_factory=set)  # of "run", "open_loop", "closed_loop"
    pick_csv: Path | None = None  # the closed-loop pick that chose ``checkpoint``, if one did


def checkpoint_and_metrics(path: Path) -> tuple[Path, Path | None]:
    """A run folder (its best.pt and metrics.csv) or a checkpoint file (and a metrics.csv
    beside it, if there is one)."""
    if path.is_dir():
        return path / "best.pt", path / "metrics.csv"
    metrics = path.parent / "metrics.csv"
    return path, metrics if metrics.exists() else None


def pick_rows(pick_dir: Path) -> list[dict[str, str]]:
    """The rows of pick_dir/pick.csv (chauffeurnet.pick's), none before a pick."""
    try:
        with (pick_dir / "pick.csv").open() as f:
            return list(csv.DictReader(f))
    except OSError:
        return []


def picked_checkpoint(pick_dir: Path) -> Path | None:
    """The checkpoint pick.csv marks as picked, or None before a pick."""
    picked = [r["checkpoint"] for r in pick_rows(pick_dir) if r.get("picked") == "True"]
    return Path(picked[0]) if picked else None


def model_sources(layout: StudyLayout, model: str, run: Path | None = None,
                  open_loop: Path | None = None,
                  closed_loop: list[Path] | None = None, use_pick: bool = True
                  ) -> ModelSources:
    """The study's own files for ``model``, with any of them replaced by given ones. The
    study's own checkpoint is the one its pick chose (unless ``use_pick`` is false: the pick
    is out of date or not wanted), else best.pt."""
    run_dir = layout.run_dir(model)
    checkpoint, metrics = (checkpoint_and_metrics(run) if run
                           else (run_dir / "best.pt", run_dir / "metrics.csv"))
    picked = None if run or not use_pick else picked_checkpoint(layout.pick(model))
    given = {name for name, value in (("run", run), ("open_loop", open_loop),
                                      ("closed_loop", closed_loop)) if value}
    return ModelSources(
        checkpoint=picked or checkpoint,
        metrics_csv=metrics,
        open_loop_json=open_loop or layout.open_loop(model),
        closed_loop_dirs=list(closed_loop or [layout.closed_loop(model, p) for p in SUITE_PARTS]),
        given=given,
        pick_csv=layout.pick(model) / "pick.csv" if picked else None,
    )
