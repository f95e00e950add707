"""The study's report from its folders: Figure 7 (table, CSV, chart), Figure 8 (plot, table),
the whole suite beside the reference planners, training curves and the study record, all
linked from ``report.md``. Missing parts are reported as missing, never fail the report."""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from chauffeurnet.atomic import write_text_atomic
from chauffeurnet.evaluation.suite import write_csv
from chauffeurnet.training.plots import plot_training_curves
from experiments.paper_ablation.figures import figure7_chart, figure8_plot
from experiments.paper_ablation.layout import ModelSources
from experiments.paper_ablation.paper import DEFINITIONS, MODELS, model_title
from experiments.paper_ablation.record import REPO
from experiments.paper_ablation.results import read_episodes, read_open_loop, summaries
from experiments.paper_ablation.tables import (
    figure7_csv_rows,
    figure7_entries,
    figure7_markdown,
    open_loop_markdown,
    suite_markdown,
)


def _link(path: Path, out_dir: Path) -> str:
    """A link target that survives moving the repository with its study inside."""
    return os.path.relpath(path, out_dir)


def _shown(path: Path) -> str:
    """A path as a reader wants it: from the repository root when it is inside it."""
    path = path.resolve()
    return str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)


def _last_step(metrics_csv: Path | None) -> int | None:
    if metrics_csv is None or not metrics_csv.exists():
        return None
    with metrics_csv.open() as f:
        steps = [int(r["step"]) for r in csv.DictReader(f) if r.get("step")]
    return max(steps, default=None)


def _same_constant_velocity(open_loop: Mapping[str, Mapping[str, Mapping[str, float]]]) -> bool:
    """Whether every model was measured on the same validation samples: constant velocity's
    error depends on the data only."""
    for split in ("clean", "perturbed"):
        values = [m[split]["cv_l2_px_mean"] for m in open_loop.values()]
        if not all(math.isclose(v, values[0], rel_tol=1e-5) for v in values):
            return False
    return True


def _models_section(models: Mapping[str, ModelSources], out_dir: Path) -> list[str]:
    lines = ["| model | definition (Table 3) | checkpoint | steps logged | source |",
             "|---|---|---|---|---|"]
    for model in MODELS:
        src = models.get(model)
        if src is None:
            lines.append(f"| {model_title(model)} | {DEFINITIONS[model]} | — | — | "
                         "not in this study |")
            continue
        present = src.checkpoint.exists()
        checkpoint = f"`{_shown(src.checkpoint)}`" + ("" if present else " (missing)")
        step = _last_step(src.metrics_csv)
        given = [part.replace("_", " ") for part in ("run", "open_loop", "closed_loop")
                 if part in src.given]
        source = f"given: {', '.join(given)}" if given else "this study"
        if src.pick_csv is not None:
            checkpoint += f" ([picked]({_link(src.pick_csv, out_dir)}))"
        lines.append(f"| {model_title(model)} | {DEFINITIONS[model]} | {checkpoint} | "
                     f"{'—' if step is None else step} | {source} |")
    return lines


def _record_section(study: Mapping[str, Any]) -> list[str]:
    git = study.get("git", {})
    machine = study.get("machine", {})
    lines = ["## Study record", "",
             f"- commit `{git.get('commit')}`"
             + (f" with uncommitted changes to {', '.join(git['changed_files'])}"
                if git.get("dirty") else ""),
             f"- machine: {machine.get('platform')}, {machine.get('processor')}, "
             f"{machine.get('cpu_count')} CPUs"
             + (f", {', '.join(machine['cuda_devices'])}" if machine.get("cuda_devices") else "")
             + f"; Python {machine.get('python')}, torch {machine.get('torch')}",
             f"- invocations: {len(study.get('invocations', []))} (the first "
             f"{study.get('created_at')})",
             f"- seeds: {', '.join(f'{k} {v}' for k, v in study.get('seeds', {}).items())}"]
    if study.get("stages"):
        lines += ["", "| stage | attempt | status | wall | command(s) |", "|---|---|---|---|---|"]
    for stage, attempts in study.get("stages", {}).items():
        for k, a in enumerate(attempts, 1):
            commands = "<br>".join(f"`{c}`" for c in a["commands"]) or a.get("note", "")
            lines.append(f"| {stage} | {k} | {a['status']} | {a['wall_s']:.0f} s | "
                         f"{commands} |")
    lines += ["", "Everything above, in full: `study.json`."]
    return lines


def build_report(out_dir: Path, models: Mapping[str, ModelSources],
                 references: Mapping[str, list[Path]],
                 study: Mapping[str, Any] | None = None) -> Path:
    """Write report.md and its parts into ``out_dir``; returns report.md's path.

    ``models``: m0..m4 -> their files (a model left out is shown as missing);
    ``references``: planner name (expert, constant velocity, ...) -> its evaluation folders.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    ours = {m: summaries(read_episodes(src.closed_loop_dirs)) for m, src in models.items()}
    entries = figure7_entries(ours)
    looked_in = {m: [Path(_shown(d)) for d in src.closed_loop_dirs] for m, src in models.items()}
    write_text_atomic(out_dir / "figure7.md", figure7_markdown(entries, looked_in))
    write_csv(out_dir / "figure7.csv", figure7_csv_rows(entries))
    figure7_chart(entries, out_dir / "figure7.png")

    lines = ["# The paper's ablation (M0..M4) on highway-env", "",
             "ChauffeurNet's Table 3 models trained and evaluated as the paper's Figure 7 and "
             "Figure 8 do; the paper's numbers are the transcription in "
             "`experiments/paper_ablation/paper.py`.", "", "## Models", "",
             *_models_section(models, out_dir), "",
             "A picked checkpoint won a closed-loop comparison of the run's last snapshots on "
             "tuning seeds (its pick.csv); the others are best.pt, the lowest validation "
             "loss.", "",
             "## Closed loop: the paper's Figure 7", "",
             (out_dir / "figure7.md").read_text(), "![Figure 7](figure7.png)", "",
             "Long format: [figure7.csv](figure7.csv).", "",
             "## Open loop: the paper's Figure 8", ""]

    open_loop = {m: r for m, src in models.items()
                 if (r := read_open_loop(src.open_loop_json)) is not None}
    absent = [model_title(m) for m in MODELS if m not in open_loop]
    if open_loop:
        figure8_plot(open_loop, out_dir / "figure8.png")
        write_text_atomic(out_dir / "open_loop.md", open_loop_markdown(open_loop))
        lines += ["![Figure 8](figure8.png)", "", "Mean L2 over waypoints w0..w9:", "",
                  (out_dir / "open_loop.md").read_text(),
                  "The paper prints no numbers for Figure 8; it reports M0 best on clean "
                  "data and M1 best on perturbed data."]
        if not _same_constant_velocity(open_loop):
            lines.append("Constant velocity's error differs between models: they were not "
                         "measured on the same validation samples, so compare with care.")
    if absent:
        lines.append(f"No open-loop metrics for {', '.join(absent)}.")

    planners = {name: summaries(read_episodes(dirs)) for name, dirs in references.items()}
    planners.update({model_title(m): s for m, s in ours.items()})
    write_text_atomic(out_dir / "suite.md", suite_markdown(planners))
    lines += ["", "## The whole scenario suite", "", (out_dir / "suite.md").read_text(),
              "Per planner, the folders read:", ""]
    folders = {**references, **{model_title(m): src.closed_loop_dirs
                                for m, src in models.items()}}
    for name, dirs in folders.items():
        links = [f"[{_shown(d)}]({_link(d / 'summary.md', out_dir)})"
                 for d in dirs if (d / "summary.md").exists()]
        lines.append(f"- {name}: {', '.join(links) or 'none found'}")

    curves = []
    for model, src in models.items():
        if src.metrics_csv is None or not src.metrics_csv.exists():
            continue
        try:
            png = plot_training_curves(src.metrics_csv, out_dir / f"curves_{model}.png",
                                       f"{model_title(model)}: {_shown(src.metrics_csv)}")
        except ValueError as e:  # a run that has not logged yet
            curves.append(f"{model_title(model)}: {e}")
            continue
        curves.append(f"![{model_title(model)} training curves]({png.name})")
    lines += ["", "## Training curves", "", *(curves or ["No metrics.csv found."]), ""]
    if study:
        lines += _record_section(study)
    report = out_dir / "report.md"
    write_text_atomic(report, "\n".join(lines) + "\n")
    return report
