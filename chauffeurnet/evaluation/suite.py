"""The scenario suite: many seeded rollouts in worker processes, one row each, and the tables."""

from __future__ import annotations

import csv
import math
import os
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from chauffeurnet.atomic import atomic_path, write_json_atomic, write_text_atomic
from chauffeurnet.evaluation.expert_reference import load_expert_progress
from chauffeurnet.evaluation.metrics import episode_metrics, progress_m
from chauffeurnet.evaluation.outcomes import labels_of, outcome
from chauffeurnet.evaluation.parts import PART_RECORD, part_record, record_keys
from chauffeurnet.evaluation.planners import EXPERT, cached_planner, make_planner
from chauffeurnet.evaluation.rollout import Rollout, RolloutConfig, run_rollout
from chauffeurnet.evaluation.statistics import wilson_interval
from chauffeurnet.evaluation.video import raster_panel, side_by_side, write_gif
from chauffeurnet.parallel import map_unordered
from chauffeurnet.planning.driver import Expert
from chauffeurnet.scenario_names import env_id, file_stem

ROW_KEYS = ("scenario", "seed", "outcome")
# A per-episode boolean of the rows: the ego caused a collision.
EGO_CAUSED = "ego_caused_collision"


@dataclass(frozen=True)
class SuiteJob:
    scenario: str
    seed: int
    planner: str
    rollout: RolloutConfig
    video_path: str | None = None
    compare_to_expert: bool = True
    device: str = "cpu"
    threads: int = 1  # torch CPU threads of the process that plans
    expert_progress_m: float | None = None  # from an expert reference: no expert rollout


@dataclass
class SuiteResult:
    rows: list[dict[str, Any]] = field(default_factory=list)
    summary: list[dict[str, Any]] = field(default_factory=list)
    out_dir: Path | None = None


def run_job(job: SuiteJob) -> dict[str, Any]:
    """One row of episodes.csv; an exception becomes an ``error`` row carrying its message."""
    row: dict[str, Any] = {"scenario": job.scenario, "seed": job.seed, "planner": job.planner}
    try:
        planner = cached_planner(job.planner, job.device, job.threads)
        planner.reset(job.scenario, job.seed)
        rollout = run_rollout(job.scenario, job.seed, planner, job.rollout,
                              render=job.video_path is not None)
        expert_progress = None
        if job.planner == EXPERT:
            expert_progress = progress_m(rollout.trace)
        elif job.expert_progress_m is not None:
            expert_progress = job.expert_progress_m
        elif job.compare_to_expert:
            expert_progress = progress_m(run_rollout(job.scenario, job.seed, Expert(),
                                                     job.rollout).trace)
        label = outcome(rollout.trace)
        row["outcome"] = label
        row.update(episode_metrics(rollout.trace, label == "stuck", expert_progress))
        row.update({f"wall_{k}_s": v for k, v in rollout.wall_s.items()})
        row["closed_loop_s"] = float(rollout.trace.times_s[-1] - rollout.trace.times_s[0])
        if job.video_path is not None:
            _write_video(job.video_path, rollout, planner)
        row["error"] = ""
    except Exception as e:  # a scenario that raises is a row, not the end of the run
        row["outcome"] = "error"
        row["error"] = f"{type(e).__name__}: {e} | {traceback.format_exc(limit=3)[-400:]}"
    return row


def _write_video(path: str, rollout: Rollout, planner) -> None:
    from rasterizer.frame import RasterConfig
    from rasterizer.rasterizer import Rasterizer

    rasterizer = getattr(planner, "rasterizer", None) or Rasterizer(RasterConfig.cpu())
    plans = dict(rollout.plans)
    frames = []
    episode = rollout.episode
    for i, sim_rgb in enumerate(rollout.frames_rgb[: len(episode)]):
        scene = episode.scene(i, rasterizer.config.t_pose_s, rasterizer.config.t_scene_s, 0)
        panel = raster_panel(rasterizer, scene, plans.get(i), size_px=360)
        frames.append(side_by_side(sim_rgb, panel))
    write_gif(path, frames, fps=1.0 / episode.dt_s)


def _flag(value: Any) -> bool:
    """A per-episode boolean as a row holds it: a bool, or its text as read back from CSV."""
    if isinstance(value, str):
        text = value.strip().lower()
        if text not in ("true", "false", "1", "0"):
            raise ValueError(f"not a boolean: {value!r}")
        return text in ("true", "1")
    return bool(value)


def _rate_columns(name: str, successes: int, trials: int) -> dict[str, float]:
    """``<name>_pct`` and its 95 % Wilson interval, ``<name>_ci_low_pct`` / ``_ci_high_pct``."""
    if trials == 0:
        return {f"{name}_pct": math.nan, f"{name}_ci_low_pct": math.nan,
                f"{name}_ci_high_pct": math.nan}
    low, high = wilson_interval(successes, trials)
    return {f"{name}_pct": 100.0 * successes / trials, f"{name}_ci_low_pct": 100.0 * low,
            f"{name}_ci_high_pct": 100.0 * high}


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per scenario: episodes, percent of each outcome label with its 95 % Wilson interval, mean
    score and completion; with ``ego_caused_collision`` in the rows, the percent of episodes
    whose ego caused a collision, over the episodes that carry the flag (errors do not)."""
    flagged = any(EGO_CAUSED in r for r in rows)
    out = []
    for scenario in dict.fromkeys(r["scenario"] for r in rows):
        mine = [r for r in rows if r["scenario"] == scenario]
        entry: dict[str, Any] = {"scenario": scenario, "episodes": len(mine)}
        for label in labels_of(scenario):
            entry.update(_rate_columns(label, sum(r["outcome"] == label for r in mine),
                                       len(mine)))
        if flagged:
            flags = [_flag(r[EGO_CAUSED]) for r in mine if r.get(EGO_CAUSED) not in (None, "")]
            entry.update(_rate_columns(EGO_CAUSED, sum(flags), len(flags)))
            entry[f"{EGO_CAUSED}_episodes"] = len(flags)
        scored = [r for r in mine if r["outcome"] != "error"]
        entry["mean_score"] = float(np.mean([r["score"] for r in scored])) if scored else math.nan
        # NaN on a road without a destination (chauffeurnet.stock_envs): no completion to average
        completions = [float(r["route_completion"]) for r in scored]
        entry["mean_route_completion"] = (float(np.nanmean(completions))
                                          if np.isfinite(completions).any() else math.nan)
        out.append(entry)
    return out


def _rate_text(s: dict[str, Any], name: str, label: str = "") -> str:
    """``90% pass [70, 97]``: the percent, what it counts and its 95 % interval."""
    if math.isnan(s[f"{name}_pct"]):  # no episode carries the flag
        return "—"
    what = f" {label}" if label else ""
    return (f"{s[f'{name}_pct']:.0f}%{what} [{s[f'{name}_ci_low_pct']:.0f}, "
            f"{s[f'{name}_ci_high_pct']:.0f}]")


def summary_markdown(summary: list[dict[str, Any]], planner: str) -> str:
    """summary.md: one row per scenario, each rate with its 95 % Wilson interval."""
    ego = any(f"{EGO_CAUSED}_pct" in s for s in summary)
    header = ["scenario", "episodes", "outcomes", *(["ego-caused collisions"] if ego else []),
              "mean score", "route completion"]
    lines = [f"Closed-loop results of `{planner}`: percent of episodes per outcome "
             "[95 % Wilson interval]", "",
             "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for s in summary:
        outcomes = " / ".join(_rate_text(s, label, label) for label in labels_of(s["scenario"])
                              if s[f"{label}_pct"] > 0 or label != "error")
        cells = [s["scenario"], str(s["episodes"]), outcomes]
        if ego:
            flagged = s[f"{EGO_CAUSED}_episodes"]
            cells.append(_rate_text(s, EGO_CAUSED)
                         + (f" (n={flagged})" if flagged != s["episodes"] else ""))
        cells += [f"{s['mean_score']:.2f}", f"{s['mean_route_completion']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    columns = list(dict.fromkeys(k for r in rows for k in r))
    with atomic_path(path) as tmp, tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, columns)
        writer.writeheader()
        writer.writerows(rows)


def evaluate(
    planner: str,
    scenarios: list[str],
    episodes: int,
    out_dir: str | os.PathLike,
    seed_offset: int = 0,
    workers: int = 1,
    videos: int = 1,
    compare_to_expert: bool = True,
    rollout: RolloutConfig | None = None,
    device: str = "cpu",
    progress: bool = True,
    threads: int = 1,
    shard: int = 0,
    shards: int = 1,
    expert_reference: str | os.PathLike | None = None,
) -> SuiteResult:
    """Run every (scenario, seed) and write episodes.csv, summary.csv, summary.md and GIFs of
    the first ``videos`` seeds of each scenario into ``out_dir``. With ``shards`` > 1, only
    shard ``shard``'s share of the jobs (``chauffeurnet.parallel.shard_of``);
    ``evaluation.json`` records what ran, for ``chauffeurnet.evaluate_merge``.
    ``expert_reference``: the folder of an expert evaluation on the same seeds, whose progress
    replaces rolling the expert out again."""
    for name in scenarios:
        env_id(name)  # an unknown scenario fails before any work
    if planner not in (EXPERT, "constant-velocity") and not Path(planner).exists():
        make_planner(planner)  # raises the clear error
    rollout = rollout or RolloutConfig()
    record = part_record(planner, rollout, compare_to_expert, scenarios, episodes, seed_offset,
                         shard, shards)
    keys = record_keys(record)  # a shard outside the shards fails here, before any file
    reference = (load_expert_progress(expert_reference, rollout, keys)
                 if expert_reference is not None and planner != EXPERT else {})
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for stale in ("summary.csv", "summary.md"):  # a killed rerun must not look finished
        (out / stale).unlink(missing_ok=True)
    write_json_atomic(out / PART_RECORD, record)
    jobs = []
    for name, seed in keys:
        video = (str(out / "videos" / f"{file_stem(name, seed)}.gif")
                 if seed - seed_offset < videos else None)
        jobs.append(SuiteJob(name, seed, planner, rollout, video, compare_to_expert, device,
                             threads, reference.get((name, seed))))
    rows: list[dict[str, Any]] = []
    order = {(j.scenario, j.seed): n for n, j in enumerate(jobs)}
    results = map_unordered(run_job, jobs, workers)
    for row in tqdm(results, total=len(jobs), desc="evaluate", unit="ep", disable=not progress):
        rows.append(row)
        rows.sort(key=lambda r: order[(r["scenario"], r["seed"])])
        write_csv(out / "episodes.csv", rows)
    summary = summarise(rows)
    write_csv(out / "summary.csv", summary)
    write_text_atomic(out / "summary.md", summary_markdown(summary, planner))
    return SuiteResult(rows, summary, out)
