"""Training curves from a run's metrics.csv: loss terms, and open-loop L2 against constant
velocity on clean and perturbed validation data.

    python -m chauffeurnet.training.plots runs/m2_cpu/metrics.csv curves.png [--title T]
    python -m chauffeurnet.training.plots runs/m0/metrics.csv runs/m0_more/metrics.csv curves.png
    python -m chauffeurnet.training.plots runs/m0/metrics.csv runs/m0_more/metrics.csv \
        --join models/m0_metrics.csv

Several CSVs are one model trained in stages (a run started with ``init_from`` the one before):
each stage's steps continue the previous stage's last step, and a dotted line marks each start.
``--join`` writes them as one CSV with a STAGE column, which draws the same figure.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
from collections.abc import Sequence
from itertools import pairwise
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # after use("Agg"): no display here

from chauffeurnet.atomic import atomic_path

STAGE = "stage"  # the column of a joined CSV: 1, 2, ... for the stages in order
LOSS_TERMS = ("waypoint", "subpixel", "heading", "speed", "box", "collision", "on_road",
              "geometry", "road_mask", "perception")


def _series(rows: list[dict[str, str]], key: str) -> tuple[list[int], list[float]]:
    points = [(int(r["step"]), float(r[key])) for r in rows if r.get(key) not in (None, "")]
    points = [(s, v) for s, v in points if math.isfinite(v)]
    return [s for s, _ in points], [v for _, v in points]


def read_stages(metrics_csvs: Sequence[str | os.PathLike]) -> tuple[list[dict], list[int]]:
    """Rows of each stage's CSV with "step" counted from the first stage's start, and the step
    at which each later stage starts (a joined CSV's stages included)."""
    rows: list[dict[str, str]] = []
    starts: list[int] = []
    offset = 0
    for k, path in enumerate(metrics_csvs):
        with open(path) as f:
            stage = list(csv.DictReader(f))
        if not stage:
            raise ValueError(f"{path} holds no rows")
        if k:
            starts.append(offset)
        starts += [int(before["step"]) + offset for before, row in pairwise(stage)
                   if row.get(STAGE) != before.get(STAGE)]
        rows += [{**r, "step": str(int(r["step"]) + offset)} for r in stage]
        offset += max(int(r["step"]) for r in stage)
    return rows, starts


def join_stages(metrics_csvs: Sequence[str | os.PathLike], out_csv: str | os.PathLike) -> Path:
    """The stages' CSVs as one, steps counted on as read_stages counts them, with a STAGE
    column; a joined CSV among them keeps its own stages, numbered on."""
    rows: list[dict[str, str]] = []
    offset, before = 0, 0
    for path in metrics_csvs:
        stage, _ = read_stages([path])
        own = {label: k for k, label in enumerate(dict.fromkeys(r.get(STAGE) for r in stage))}
        rows += [{**r, "step": str(int(r["step"]) + offset),
                  STAGE: str(before + own[r.get(STAGE)] + 1)} for r in stage]
        offset += max(int(r["step"]) for r in stage)
        before += len(own)
    columns = list(dict.fromkeys(["step", STAGE, *(k for r in rows for k in r)]))
    with atomic_path(out_csv) as tmp, tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, columns)
        writer.writeheader()
        writer.writerows(rows)
    return Path(out_csv)


def plot_training_curves(metrics_csv: str | os.PathLike | Sequence[str | os.PathLike],
                         out_png: str | os.PathLike, title: str = "") -> Path:
    """``metrics_csv``: one run's CSV, or the CSVs of its stages in order (see the module)."""
    stages = [metrics_csv] if isinstance(metrics_csv, (str, os.PathLike)) else list(metrics_csv)
    rows, starts = read_stages(stages)
    fig, (ax_loss, ax_l2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for term in LOSS_TERMS:
        steps, values = _series(rows, f"train/{term}")
        if steps and max(values) > 0:
            ax_loss.plot(steps, values, label=term, lw=1)
    ax_loss.set_yscale("log")
    ax_loss.set_xlabel("step")
    ax_loss.set_title("training loss terms (unweighted, batch mean)")
    ax_loss.legend(fontsize=7, ncol=2)
    for split, style in (("val_clean", "-"), ("val_perturbed", "--")):
        for who, colour in (("model", "tab:blue"), ("cv", "tab:gray")):
            steps, values = _series(rows, f"{split}/{who}_l2_m_mean")
            if steps:
                name = "model" if who == "model" else "constant velocity"
                ax_l2.plot(steps, values, style, color=colour, marker="o", ms=3,
                           label=f"{name}, {split.removeprefix('val_')}")
    ax_l2.set_xlabel("step")
    ax_l2.set_ylabel("mean L2 over waypoints 1..10 [m]")
    ax_l2.set_title("open-loop validation error")
    ax_l2.legend(fontsize=8)
    ax_l2.set_ylim(bottom=0)
    for start in starts:
        for ax in (ax_loss, ax_l2):
            ax.axvline(start, color="black", ls=":", lw=1)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, out_png, dpi=110)


def save_figure(fig: plt.Figure, out_png: str | os.PathLike, dpi: int) -> Path:
    """Save to a temporary name beside ``out_png``, close the figure, rename into place."""
    out = Path(out_png)
    try:
        with atomic_path(out, suffix=".png") as tmp:
            fig.savefig(tmp, dpi=dpi)
    finally:
        plt.close(fig)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description="training curves of a run (or of its stages)")
    parser.add_argument("paths", nargs="+", type=Path,
                        help="one CSV per stage, in order, then the PNG (none with --join)")
    parser.add_argument("--title", default="")
    parser.add_argument("--join", type=Path, default=None, metavar="OUT_CSV",
                        help="write the stages as one CSV instead of drawing them")
    args = parser.parse_args()
    if args.join is not None:
        print(join_stages(args.paths, args.join))
    elif len(args.paths) < 2:
        parser.error("give the metrics CSV(s) and the PNG to write")
    else:
        print(plot_training_curves(args.paths[:-1], args.paths[-1], args.title))


if __name__ == "__main__":
    main()
