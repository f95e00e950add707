"""Whether a planner runs wide in bends, closed loop: its lane offset towards each bend's outside.

    python experiments/diagnostics/bend_offset.py PLANNER [--scenario recovery]
        [--seeds 100..139] [--settle-s 4] [--workers 2] [--out bend_offset.txt]

Drives PLANNER (a checkpoint, ``expert`` or ``constant-velocity``) from take-over on, under the
settings it carries, and splits each episode's frames after the first ``--settle-s``
(recovery's own return from its starting offset) by the curvature of the ego's own path
(heading change per metre over 1 s): a bend where it exceeds ``--min-curvature-per-m``, else
straight. Per episode it prints the outcome, the mean offset from the lane centre towards the
bend's outside in bends (positive: wide) and the mean signed offset on straights (positive:
left), and the largest offset over the last 2 s, which recovery's verdict reads; then the means
over episodes with 95 % t intervals. A planner whose plans lean outwards in bends settles at an
offset where its correction balances the lean; ``expert`` gives the reference on the same seeds.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
from scipy import stats

from chauffeurnet.atomic import write_text_atomic
from chauffeurnet.evaluation.geometry import fit_to_lanes
from chauffeurnet.evaluation.outcomes import RECOVERED_WINDOW_S, outcome, success_of
from chauffeurnet.evaluation.planners import cached_planner, planner_rollout
from chauffeurnet.evaluation.rollout import RolloutConfig, run_rollout
from chauffeurnet.parallel import map_unordered
from chauffeurnet.scenario_names import judged_as

CURVATURE_WINDOW_S = 1.0


@dataclass(frozen=True)
class BendOffsets:
    seed: int
    outcome: str
    bend_share: float  # of the frames after settling
    wide_m: float  # mean offset towards the bend's outside over bend frames (NaN: no bend)
    straight_left_m: float  # mean signed offset over straight frames (NaN: none)
    last_max_m: float  # largest |offset| over the last RECOVERED_WINDOW_S


def path_curvature_per_m(ego: np.ndarray, dt_s: float) -> np.ndarray:
    """Signed curvature [F] (1/m, positive: turning left) of the path of poses ``ego`` [F, >=3]:
    the heading change over CURVATURE_WINDOW_S centred on each frame, over the distance driven."""
    half = max(1, round(CURVATURE_WINDOW_S / dt_s / 2))
    heading = np.unwrap(ego[:, 2])
    step_m = np.concatenate([[0.0], np.linalg.norm(np.diff(ego[:, :2], axis=0), axis=1)])
    arc_m = np.cumsum(step_m)
    ahead = np.minimum(np.arange(len(ego)) + half, len(ego) - 1)
    behind = np.maximum(np.arange(len(ego)) - half, 0)
    distance_m = arc_m[ahead] - arc_m[behind]
    turned = heading[ahead] - heading[behind]
    return np.where(distance_m > 0.5, turned / np.maximum(distance_m, 1e-9), 0.0)


def bend_offsets(trace, seed: int, min_curvature_per_m: float, settle_s: float) -> BendOffsets:
    lateral = fit_to_lanes(trace.the_map, trace.ego[:, :3]).lateral_m  # [F] positive: left
    curvature = path_curvature_per_m(trace.ego, trace.dt_s)
    settled = trace.times_s - trace.times_s[0] >= settle_s
    bend = settled & (np.abs(curvature) > min_curvature_per_m)
    straight = settled & ~bend
    wide = -np.sign(curvature) * lateral  # towards the outside: right of a left bend
    window = max(1, round(RECOVERED_WINDOW_S / trace.dt_s))
    return BendOffsets(
        seed=seed, outcome=outcome(trace), bend_share=float(bend.sum() / max(settled.sum(), 1)),
        wide_m=float(np.nanmean(wide[bend])) if bend.any() else float("nan"),
        straight_left_m=float(np.nanmean(lateral[straight])) if straight.any() else float("nan"),
        last_max_m=float(np.nanmax(np.abs(lateral[-window:]))))


def drive(seed: int, planner: str, config: RolloutConfig, scenario: str,
          min_curvature_per_m: float, settle_s: float) -> BendOffsets:
    rollout = run_rollout(scenario, seed, cached_planner(planner), config)
    return bend_offsets(rollout.trace, seed, min_curvature_per_m, settle_s)


def seed_range(text: str) -> list[int]:
    """``100..139`` (both ends included) -> [100, ..., 139]."""
    start, sep, end = text.partition("..")
    if not sep or not start.isdigit() or not end.isdigit() or int(end) < int(start):
        raise argparse.ArgumentTypeError(f"--seeds: expected FIRST..LAST, got {text!r}")
    return list(range(int(start), int(end) + 1))


def mean_with_interval(values: list[float]) -> str:
    x = np.array([v for v in values if np.isfinite(v)])
    if len(x) < 2:
        return f"n={len(x)}"
    low, high = stats.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=stats.sem(x))
    return f"{x.mean():+.3f} m [{low:+.3f}, {high:+.3f}] (n={len(x)})"


def report(planner: str, scenario: str, rows: list[BendOffsets], min_curvature: float,
           settle_s: float) -> str:
    lines = [f"# {planner} on {scenario}: lane offsets from {settle_s:g} s after take-over on "
             f"(bends: path curvature over {min_curvature:g} /m)",
             "seed outcome bend_share wide_in_bends_m straight_left_m last_2s_max_m"]
    for r in sorted(rows, key=lambda r: r.seed):
        lines.append(f"{r.seed} {r.outcome} {r.bend_share:.2f} {r.wide_m:+.3f} "
                     f"{r.straight_left_m:+.3f} {r.last_max_m:.3f}")
    failed = ([r for r in rows if r.outcome != success_of(scenario)]
              if judged_as(scenario) == "recovery" else [])
    lines += [f"mean wide in bends: {mean_with_interval([r.wide_m for r in rows])}",
              f"mean left on straights: {mean_with_interval([r.straight_left_m for r in rows])}",
              f"mean largest offset over the last 2 s: "
              f"{mean_with_interval([r.last_max_m for r in rows])}"]
    if failed:
        lines.append(f"not recovered: {len(failed)} of {len(rows)}, wide in bends "
                     f"{mean_with_interval([r.wide_m for r in failed])}")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("planner")
    parser.add_argument("--scenario", default="recovery")
    parser.add_argument("--seeds", type=seed_range, default=seed_range("100..139"))
    parser.add_argument("--min-curvature-per-m", type=float, default=0.005)
    parser.add_argument("--settle-s", type=float, default=4.0)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    # the settings the planner carries, read once here rather than once per episode
    job = partial(drive, planner=args.planner, config=planner_rollout(args.planner),
                  scenario=args.scenario, min_curvature_per_m=args.min_curvature_per_m,
                  settle_s=args.settle_s)
    rows = list(map_unordered(job, args.seeds, args.workers))
    text = report(args.planner, args.scenario, rows, args.min_curvature_per_m, args.settle_s)
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)


if __name__ == "__main__":
    main()
