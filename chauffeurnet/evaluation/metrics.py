"""Per-episode closed-loop metrics and the composite score.

The composite follows nuPlan's shape: a product of gates times a weighted mean.
- gates (each 0 or 1): no collision, no off-road tick, no red-light violation, not stuck;
- weighted mean: progress relative to the expert (capped at 1; weight 5), speed-limit
  compliance (share of time at most 5% over the limit; weight 4), comfort (1 when the largest
  longitudinal acceleration is within [-4, 3] m/s^2 and jerk within 6 m/s^3, else the share of
  frames within those bounds; weight 2).
"""

from __future__ import annotations

import numpy as np

from chauffeurnet.evaluation.geometry import fit_to_lanes, project_on_polyline
from chauffeurnet.evaluation.outcomes import Trace, standing_with_free_way_s

SPEED_TOLERANCE = 1.05
ACCEL_BOUNDS_MPS2 = (-4.0, 3.0)
JERK_BOUND_MPS3 = 6.0
SCORE_WEIGHTS = {"progress": 5.0, "speed_limit": 4.0, "comfort": 2.0}


def progress_m(trace: Trace) -> float:
    """Distance made good along the route during the closed-loop part."""
    if len(trace.route_m) < 2 or len(trace.ego) < 2:
        return 0.0
    along, _ = project_on_polyline(trace.route_m, trace.ego[[0, -1], :2])
    return float(max(along[1] - along[0], 0.0))


def route_completion(trace: Trace) -> float:
    """Share of the route left at takeover that was driven (1 when arrived; NaN on a road
    without a destination)."""
    if trace.arrived:
        return 1.0
    if not trace.route_has_end:
        return float("nan")
    if len(trace.route_m) < 2:
        return 0.0
    along, _ = project_on_polyline(trace.route_m, trace.ego[[0, -1], :2])
    total = np.linalg.norm(np.diff(trace.route_m, axis=0), axis=1).sum()
    remaining = total - along[0]
    return float(np.clip((along[1] - along[0]) / max(remaining, 1e-6), 0.0, 1.0))


def episode_metrics(trace: Trace, stuck: bool, expert_progress_m: float | None) -> dict:
    speeds = trace.ego[:, 3]
    dt = trace.dt_s
    accel = np.diff(speeds) / dt if len(speeds) > 1 else np.zeros(0)
    jerk = np.diff(accel) / dt if len(accel) > 1 else np.zeros(0)
    headings = np.unwrap(trace.ego[:, 2])
    yaw_rate = np.diff(headings) / dt if len(headings) > 1 else np.zeros(0)
    lateral_accel = speeds[1:] * yaw_rate if len(yaw_rate) else np.zeros(0)
    fit = fit_to_lanes(trace.the_map, trace.ego[:, :3])
    limited = np.isfinite(fit.speed_limit_mps)
    over = speeds[limited] > fit.speed_limit_mps[limited] * SPEED_TOLERANCE
    compliance = float(1.0 - over.mean()) if limited.any() else 1.0
    in_bounds = np.ones(max(len(accel), 1), bool)
    if len(accel):
        in_bounds = (accel >= ACCEL_BOUNDS_MPS2[0]) & (accel <= ACCEL_BOUNDS_MPS2[1])
        if len(jerk):
            in_bounds[1:] &= np.abs(jerk) <= JERK_BOUND_MPS3
    comfort = float(in_bounds.mean())
    progress = progress_m(trace)
    if expert_progress_m is None:
        relative = float("nan")
    else:
        relative = progress / expert_progress_m if expert_progress_m > 1.0 else 1.0
    gates = (not trace.crashed) and trace.offroad_ticks == 0 and \
        trace.red_light_violations == 0 and not stuck
    parts = {"progress": min(relative, 1.0) if np.isfinite(relative) else 1.0,
             "speed_limit": compliance, "comfort": comfort}
    weighted = sum(SCORE_WEIGHTS[k] * v for k, v in parts.items()) / sum(SCORE_WEIGHTS.values())
    return {
        "collided": bool(trace.crashed),
        "ego_caused_collision": bool(trace.crashed and trace.ego_caused_collision),
        "offroad_time_s": trace.offroad_ticks * trace.sim_dt_s,
        "red_light_violations": int(trace.red_light_violations),
        "route_completion": route_completion(trace),
        "progress_m": progress,
        "progress_vs_expert": relative,
        "speed_limit_compliance": compliance,
        "mean_speed_mps": float(speeds.mean()),
        "max_abs_accel_mps2": float(np.abs(accel).max()) if len(accel) else 0.0,
        "max_abs_jerk_mps3": float(np.abs(jerk).max()) if len(jerk) else 0.0,
        "max_abs_lateral_accel_mps2": float(np.abs(lateral_accel).max())
        if len(lateral_accel) else 0.0,
        "comfort": comfort,
        "mean_abs_lane_offset_m": float(np.nanmean(np.abs(fit.lateral_m)))
        if np.isfinite(fit.lateral_m).any() else float("nan"),
        "standing_free_s": standing_with_free_way_s(trace),
        "score": float(gates) * weighted,
    }
