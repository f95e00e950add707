"""Plan tracking: pure pursuit for steering, a speed-profile follower for acceleration.

Runs at the simulation rate between replans. The plan was made in the agent frame of the pose
at planning time; each tick the current pose is expressed in that frame, so the controller
keeps tracking the same path while the ego moves along it.

Steering is for highway-env's kinematic bicycle (axles L/2 before and behind the centre, slip
angle beta = atan(tan(delta) / 2) at the centre). The sign convention here is the right-handed
one (positive steers left); ``chauffeurnet.sim`` converts to highway-env's.

The rear axle pursues the rear axle's path: the planned centre poses moved half a length back
along their planned headings. On a curve that path runs inside the centre's (the centre slips
outwards by beta), so pursuing the centre's path with the rear axle put the car ~0.1-0.2 m
outside every curve. Tuning (seeds 100..119 of recovery, disjoint from the evaluation seeds
0..19; experiments/diagnostics/controller_tuning.py): with the expert's own logged future as
the plan, the mean lane offset fell from 0.23 m (0.8 s look-ahead, centre path) to 0.13 m
(0.4 s, rear path; the expert itself 0.09 m), and a ChauffeurNet M0 recovered in 18 of 20
episodes instead of 13. It rewards plans whose headings agree with their path: the weaker M4 of
3,500 steps recovered in 5 instead of 8, since the rear-axle path turns heading noise into
lateral noise (0.1 rad -> 0.25 m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from chauffeurnet.planning.plan import Plan


@dataclass(frozen=True)
class ControllerConfig:
    # Look-ahead distance = speed * lookahead_time_s, clipped, beyond half a length. 0.4 s / 3 m
    # against 0.8 s / 4 m: tuned on recovery seeds 100..119, disjoint from the evaluation seeds;
    # see the module docstring.
    lookahead_time_s: float = 0.4
    min_lookahead_m: float = 3.0
    max_lookahead_m: float = 25.0
    speed_time_constant_s: float = 0.5  # close the speed error over this time
    speed_preview_s: float = 0.3  # read the planned speed this far ahead
    max_steering_rad: float = np.pi / 4
    max_acceleration_mps2: float = 3.0
    max_deceleration_mps2: float = 6.0
    vehicle_length_m: float = 5.0  # highway-env's Vehicle.LENGTH
    # Pursue with the rear axle along the rear axle's own path (the planned centre poses moved
    # half a length back along their headings) rather than along the centre's path.
    rear_axle_path: bool = True
    # Which headings move the poses back: "planned" (the plan's predicted headings) or "path"
    # (the tangent of the planned path itself, blind to heading predictions that disagree with it).
    rear_axle_headings: str = "planned"
    # Where the look-ahead point goes beyond the plan's end: "segment", along the path's last
    # segment; "heading" (ours), along the last pose's heading (the one rear_axle_headings
    # picks). A plan to stop clusters its last waypoints a few cm apart, and their rear-axle
    # poses, moved back along headings that differ by a few degrees, make that segment point
    # anywhere (backwards, in traces of stops at red lines): the car swung 10 deg off its lane
    # in its last metre. The heading of a stopping plan stays close to the lane's.
    beyond_plan_end: str = "segment"
    # Standstill hold (ours; 0 turns it off): below stand_hold_speed_mps, a plan whose last
    # waypoint lies under stand_hold_motion_m away is a plan to stand, and the car is held
    # still rather than crept along at the speed head's few tenths of a m/s. The training data
    # calls a frame standing by the same test (chauffeurnet.data.dataset.standing_mask, 0.5 m).
    stand_hold_motion_m: float = 0.0
    stand_hold_speed_mps: float = 0.5

    def __post_init__(self) -> None:
        for name in ("stand_hold_motion_m", "stand_hold_speed_mps"):
            if getattr(self, name) < 0:
                raise ValueError(f"ControllerConfig.{name} must be >= 0, got {getattr(self, name)}")
        if self.rear_axle_headings not in ("planned", "path"):
            raise ValueError(f"ControllerConfig.rear_axle_headings must be 'planned' or 'path', "
                             f"got {self.rear_axle_headings!r}")
        if self.beyond_plan_end not in ("segment", "heading"):
            raise ValueError(f"ControllerConfig.beyond_plan_end must be 'segment' or 'heading', "
                             f"got {self.beyond_plan_end!r}")


@dataclass(frozen=True)
class Control:
    steering_rad: float  # right-handed: positive steers left
    acceleration_mps2: float


def to_plan_frame(plan_origin: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """World pose [3] (x, y, heading) expressed in the agent frame of ``plan_origin`` [3]."""
    dx, dy = pose[0] - plan_origin[0], pose[1] - plan_origin[1]
    c, s = np.cos(plan_origin[2]), np.sin(plan_origin[2])
    heading = (pose[2] - plan_origin[2] + np.pi) % (2 * np.pi) - np.pi
    return np.array([c * dx + s * dy, -s * dx + c * dy, heading])


def path_tangent_rad(path: np.ndarray) -> np.ndarray:
    """Headings [N+1] of a path [N+1, 2] that starts at the planning pose (heading 0 there):
    central differences inside, the last segment's direction at the end."""
    ahead = np.concatenate([path[2:], path[-1:]]) - np.concatenate([path[:-2], path[-2:-1]])
    tangent = np.arctan2(ahead[:, 1], ahead[:, 0])
    return np.concatenate([[0.0], tangent])


def _path_headings(plan: Plan, headings: str) -> np.ndarray:
    """Headings [N+1] of the poses of the path that starts at the planning pose: the planned
    ones, or with ``headings="path"`` the path's own tangent."""
    if headings == "path":
        return path_tangent_rad(np.concatenate([np.zeros((1, 2)), plan.waypoints_m], 0))
    return np.concatenate([[0.0], plan.headings_rad])


def _path_with_origin(
    plan: Plan, behind_m: float = 0.0, headings: str = "planned"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The path [N+1, 2] starting at the planning pose, its arc length [N+1] and its poses'
    headings [N+1] (``_path_headings``); with ``behind_m``, the path of the point that far
    behind the centre along each heading (the rear axle's path, for a plan of the centre's
    poses)."""
    path = np.concatenate([np.zeros((1, 2)), plan.waypoints_m], 0)
    heading = _path_headings(plan, headings)
    if behind_m:
        path = path - behind_m * np.stack([np.cos(heading), np.sin(heading)], 1)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    return path, arc, heading


def lookahead_point(
    plan: Plan, pose: np.ndarray, distance_m: float, behind_m: float = 0.0,
    headings: str = "planned", beyond_end: str = "segment",
) -> np.ndarray:
    """The point ``distance_m`` ahead along the plan (shifted ``behind_m`` back along its
    headings, see ``_path_with_origin``) from the pose's projection onto it (plan frame [2]);
    beyond its end the plan goes on in a straight line, along its last segment or with
    ``beyond_end="heading"`` along its last pose's heading."""
    path, arc, heading = _path_with_origin(plan, behind_m, headings)
    if arc[-1] < 1e-3:  # a plan to stand still: aim straight ahead, the speed does the rest
        return pose[:2] + distance_m * np.array([np.cos(pose[2]), np.sin(pose[2])])
    # Project the pose onto the polyline: nearest point over all segments.
    seg = np.diff(path, axis=0)  # [N, 2]
    seg_len2 = np.maximum((seg**2).sum(1), 1e-9)
    t = np.clip(((pose[:2] - path[:-1]) * seg).sum(1) / seg_len2, 0.0, 1.0)
    nearest = path[:-1] + t[:, None] * seg
    k = int(np.argmin(np.linalg.norm(nearest - pose[:2], axis=1)))
    s_target = arc[k] + t[k] * np.sqrt(seg_len2[k]) + distance_m
    if s_target <= arc[-1]:
        return np.array([np.interp(s_target, arc, path[:, 0]),
                         np.interp(s_target, arc, path[:, 1])])
    if beyond_end == "heading":
        direction = np.array([np.cos(heading[-1]), np.sin(heading[-1])])
    else:
        last = next((i for i in range(len(seg) - 1, -1, -1) if seg_len2[i] > 1e-6), len(seg) - 1)
        direction = seg[last] / np.sqrt(seg_len2[last])
    return path[-1] + direction * (s_target - arc[-1])


def planned_speed(plan: Plan, t_s: float, speed_now_mps: float) -> float:
    """The plan's speed at ``t_s`` after planning (linear between steps, held after the end)."""
    times = plan.dt_s * np.arange(0, len(plan.speeds_mps) + 1)
    speeds = np.concatenate([[speed_now_mps], plan.speeds_mps])
    return float(np.interp(t_s, times, speeds))


class PurePursuitController:
    def __init__(self, config: ControllerConfig = ControllerConfig()) -> None:
        self.config = config

    def control(
        self,
        plan: Plan,
        plan_origin: np.ndarray,  # [3] world pose at planning time
        pose: np.ndarray,  # [3] world pose now
        speed_mps: float,
        elapsed_s: float,  # time since the plan was made
        speed_at_plan_mps: float,
    ) -> Control:
        cfg = self.config
        local = to_plan_frame(plan_origin, pose)
        # Pure pursuit from the rear axle, which moves along the heading without slip (the
        # centre does not: it slips by beta), so the classic geometry holds: the rear axle's
        # path curvature is tan(delta) / L for highway-env's bicycle with the axles L/2 off
        # the centre.
        half_length_m = cfg.vehicle_length_m / 2
        forward = np.array([np.cos(local[2]), np.sin(local[2])])
        rear = local[:2] - half_length_m * forward
        distance_m = float(np.clip(speed_mps * cfg.lookahead_time_s, cfg.min_lookahead_m,
                                   cfg.max_lookahead_m))
        behind_m = half_length_m if cfg.rear_axle_path else 0.0
        target = lookahead_point(plan, np.array([*rear, local[2]]), distance_m + half_length_m,
                                 behind_m, cfg.rear_axle_headings, cfg.beyond_plan_end)
        dx, dy = target - rear
        y_v = -forward[1] * dx + forward[0] * dy
        curvature = 2.0 * y_v / max(dx**2 + dy**2, 1e-6)
        steering = np.arctan(curvature * cfg.vehicle_length_m)
        steering = float(np.clip(steering, -cfg.max_steering_rad, cfg.max_steering_rad))

        wanted = planned_speed(plan, elapsed_s + cfg.speed_preview_s, speed_at_plan_mps)
        if (speed_mps < cfg.stand_hold_speed_mps
                and np.linalg.norm(plan.waypoints_m[-1]) < cfg.stand_hold_motion_m):
            wanted = 0.0
        acceleration = (max(wanted, 0.0) - speed_mps) / cfg.speed_time_constant_s
        acceleration = float(np.clip(acceleration, -cfg.max_deceleration_mps2,
                                     cfg.max_acceleration_mps2))
        return Control(steering, acceleration)
