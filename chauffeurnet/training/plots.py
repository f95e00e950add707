"""Training curves from a run's metrics.csv: loss terms, and open-loop L2 against constant
velocity on clean and perturbed validation data.

    python -m chauffeurnet.training.plots runs/m2_cpu/metrics.csv curves.png
"""

from __future__ import annotations

import csv
import math
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # after use("Agg"): no display here

LOSS_TERMS = ("waypoint", "subpixel", "heading", "speed", "box", "collision", "on_road",
              "geometry", "road_mask", "perception")


def _series(rows: list[dict[str, str]], key: str) -> tuple[list[int], list[float]]:
    points = [(int(r["step"]), float(r[key])) for r in rows if r.get(key) not in (None, "")]
    points = [(s, v) for s, v in points if math.isfinite(v)]
    return [s for s, _ in points], [v for _, v in points]


def plot_training_curves(metrics_csv: str | os.PathLike, out_png: str | os.PathLike,
                         title: str = "") -> Path:
    with open(metrics_csv) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{metrics_csv} holds no rows")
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
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, out_png, dpi=110)


def save_figure(fig: plt.Figure, out_png: str | os.PathLike, dpi: int) -> Path:
    """Save to a temporary name beside ``out_png``, close the figure, rename into place."""
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.tmp.png")
    fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
    os.replace(tmp, out)
    return out


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        raise SystemExit("usage: python -m chauffeurnet.training.plots METRICS_CSV OUT_PNG [TITLE]")
    print(plot_training_curves(*sys.argv[1:]))
