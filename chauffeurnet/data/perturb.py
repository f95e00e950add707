"""Trajectory perturbation synthesis (the paper's section 5.1), on Scenes in the world frame.

The oldest past pose and the last future pose stay fixed; the current pose is jittered; a smooth
trajectory through the three replaces the past the network sees and the future it must imitate.

Our choices where the paper is silent (each a field of ``PerturbationConfig``):
- The fit is a time-parameterised piecewise cubic Hermite spline (scipy's CubicHermiteSpline)
  with knots at the oldest past pose, the present and the last future pose. Positions are pinned
  at the knots; velocities are pinned too: at the ends to the logged ones, at the present to the
  logged speed along the jittered heading. Timing is kept, so speeds stay those of the log and
  headings are the tangent of the curve.
- Where the fit rejoins the log: ``rejoin_s`` (default 1.0 s) ahead, at the logged pose pinned
  with its logged velocity; the logged future follows unchanged, as a driver who corrects within
  about a second would, and the last future pose stays fixed. ``rejoin_s=None`` rejoins only at
  the last future pose (the whole 2 s future one cubic from the jittered present: the slowest
  smooth return there is; what the runs before this option used). Why: M4's plans from an
  offset returned too slowly for the car, replanned every 0.2 s, to get back to the lane
  centre. Measured on M4 continued 2,000 steps from the same checkpoint with and without it:
  recovery 45 % against 30 % of seeds 0..19, 10 against 6 of the tuning seeds 100..119
  (the average plan profile changed little, so the gain is measured but its mechanism is not
  shown).
- The jitter is drawn in the agent frame (longitudinal and lateral, +-0.5 m) and heading
  (+-pi/3), uniformly, as in the paper.
- A share of the draws (``small_share``, default 0: the paper's draws only) comes instead from a
  small range: a lateral offset alone (+-``small_max_lateral_m``, 1.0 m) and a heading within
  +-``small_max_heading_rad`` (5 degrees). Why: the paper's range is mostly large turns (the
  mean |heading| is 30 degrees), while a planner that replans every 0.2 s drifts in closed loop
  by a few tenths of a metre and one or two degrees, where its plans must correct at once; the
  paper's draws seldom show such states.
- A fit is rejected when its curvature anywhere exceeds ``max_curvature_per_m`` (default 0.2 /m,
  a 5 m radius: about what a car's steering allows) or its speed drops below half of the
  slowest logged speed at the knots (a cusp or a reversal); up to ``attempts`` draws, then the
  clean sample is used. Scenes slower than ``min_speed_mps`` are never perturbed: a standing car
  has no heading to recover from.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from rasterizer.scene import Scene


@dataclass(frozen=True)
class PerturbationConfig:
    max_offset_m: float = 0.5  # uniform in [-x, x] on both agent-frame axes
    max_heading_rad: float = np.pi / 3  # uniform in [-x, x]
    max_curvature_per_m: float = 0.2
    attempts: int = 5
    min_speed_mps: float = 2.0
    curvature_samples_per_s: int = 25
    rejoin_s: float | None = 1.0  # None: rejoin at the last future pose (the whole horizon)
    small_share: float = 0.0  # share of draws from the small range below instead
    small_max_lateral_m: float = 1.0  # uniform in [-x, x], lateral only
    small_max_heading_rad: float = np.deg2rad(5.0)  # uniform in [-x, x]

    def __post_init__(self) -> None:
        if self.rejoin_s is not None and self.rejoin_s <= 0:
            raise ValueError(f"PerturbationConfig.rejoin_s must be positive or None, "
                             f"got {self.rejoin_s}")
        if not 0.0 <= self.small_share <= 1.0:
            raise ValueError(f"PerturbationConfig.small_share must lie in [0, 1], "
                             f"got {self.small_share}")


@dataclass
class PerturbationResult:
    scene: Scene
    perturbed: bool
    attempts: int


def _velocity(heading_rad: float, speed_mps: float) -> np.ndarray:
    return speed_mps * np.array([np.cos(heading_rad), np.sin(heading_rad)])


def _wrap(angle_rad: np.ndarray) -> np.ndarray:
    return (angle_rad + np.pi) % (2 * np.pi) - np.pi


def rejoin_index(n_future: int, dt_s: float, rejoin_s: float | None) -> int:
    """Index into the future poses [N] where the fit rejoins the log (N - 1: the last pose)."""
    if rejoin_s is None:
        return n_future - 1
    return int(np.clip(round(rejoin_s / dt_s) - 1, 0, n_future - 1))


def fit_trajectory(
    scene: Scene, current_pose: np.ndarray, rejoin_s: float | None
) -> tuple[CubicHermiteSpline, np.ndarray, np.ndarray]:
    """The spline through the oldest past pose, ``current_pose`` [3] and the logged future pose
    where it rejoins the log (the last one, or ``rejoin_s`` ahead; see the module docstring).

    Returns the spline (world x, y over time, t=0 the present, defined up to the rejoin), the
    past times [P] and the future times [N].
    """
    dt = scene.dt_s
    past, future = scene.past_poses, scene.future_poses
    if future is None or len(future) == 0:
        raise ValueError("perturbation needs the scene's future poses")
    past_t = dt * (np.arange(len(past)) - (len(past) - 1))
    future_t = dt * np.arange(1, len(future) + 1)
    speed_now = scene.ego_speed_mps
    r = rejoin_index(len(future), dt, rejoin_s)
    knots_t = [0.0, future_t[r]]
    knots_p = [current_pose[:2], future[r, :2]]
    knots_v = [_velocity(current_pose[2], speed_now), _velocity(future[r, 2], future[r, 3])]
    if len(past) > 1:
        # The logged start velocity: the first past step's displacement over dt.
        start_v = (past[1, :2] - past[0, :2]) / dt
        knots_t.insert(0, past_t[0])
        knots_p.insert(0, past[0, :2])
        knots_v.insert(0, start_v)
    spline = CubicHermiteSpline(np.array(knots_t), np.array(knots_p), np.array(knots_v), axis=0)
    return spline, past_t, future_t


def curvature_per_m(spline: CubicHermiteSpline, t: np.ndarray) -> np.ndarray:
    """Signed curvature [T] of the spline at times t (1/m; positive turns left)."""
    d1, d2 = spline(t, 1), spline(t, 2)
    speed = np.linalg.norm(d1, axis=1)
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    return cross / np.maximum(speed, 1e-6) ** 3


def _poses_at(spline: CubicHermiteSpline, t: np.ndarray) -> np.ndarray:
    """World x, y, heading (tangent), speed at times t: [T, 4]."""
    p, v = spline(t), spline(t, 1)
    return np.concatenate([p, np.arctan2(v[:, 1], v[:, 0])[:, None],
                           np.linalg.norm(v, axis=1)[:, None]], 1)


def perturb_scene(
    scene: Scene, rng: np.random.Generator, config: PerturbationConfig = PerturbationConfig()
) -> PerturbationResult:
    """A perturbed copy of ``scene`` (or the scene itself when no draw passes the checks)."""
    future = scene.future_poses
    if future is None or len(future) == 0 or scene.ego_speed_mps < config.min_speed_mps:
        return PerturbationResult(scene, False, 0)
    x, y, heading = scene.ego_pose
    cos_h, sin_h = np.cos(heading), np.sin(heading)
    r = rejoin_index(len(future), scene.dt_s, config.rejoin_s)
    min_knot_speed = min(scene.ego_speed_mps, float(future[r, 3]))
    # drawn only when asked for, so that configs without the small range keep their streams
    small = config.small_share > 0 and rng.random() < config.small_share
    for attempt in range(1, config.attempts + 1):
        if small:
            lon = 0.0
            lat = rng.uniform(-config.small_max_lateral_m, config.small_max_lateral_m)
            dheading = rng.uniform(-config.small_max_heading_rad, config.small_max_heading_rad)
        else:
            lon, lat = rng.uniform(-config.max_offset_m, config.max_offset_m, 2)
            dheading = rng.uniform(-config.max_heading_rad, config.max_heading_rad)
        current = np.array([x + lon * cos_h - lat * sin_h, y + lon * sin_h + lat * cos_h,
                            _wrap(heading + dheading)])
        spline, past_t, future_t = fit_trajectory(scene, current, config.rejoin_s)
        span = future_t[r] - past_t[0]
        dense_t = np.linspace(past_t[0], future_t[r],
                              max(8, int(span * config.curvature_samples_per_s)))
        dense_speed = np.linalg.norm(spline(dense_t, 1), axis=1)
        if dense_speed.min() < 0.5 * min_knot_speed:
            continue
        if np.abs(curvature_per_m(spline, dense_t)).max() > config.max_curvature_per_m:
            continue
        past = _poses_at(spline, past_t)[:, :3]
        past[-1] = current  # exact, not re-derived: the knot is the jittered pose itself
        new_future = future.copy()  # the log from the rejoin on
        new_future[:r] = _poses_at(spline, future_t[:r])
        return PerturbationResult(
            replace(scene, ego_pose=current, past_poses=past, future_poses=new_future),
            True,
            attempt,
        )
    return PerturbationResult(scene, False, config.attempts)


def drop_past_motion(scene: Scene) -> Scene:
    """Past motion dropout: the past-poses channel keeps only the current pose."""
    return replace(scene, past_poses=scene.past_poses[-1:].copy())
