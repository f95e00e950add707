"""What the closed loop needs from the simulator: the ego's pose each tick, the hand-over from
the expert to external control and back, and the controls in highway-env's steering sign."""

from __future__ import annotations

import numpy as np

from chauffeurnet.sim.frame import heading_to_world, xy_to_world


def ego_state(env) -> np.ndarray:
    """World x_m, y_m, heading_rad, speed_mps of the ego: [4]."""
    ego = env.unwrapped.vehicle
    x_m, y_m = xy_to_world(ego.position)
    return np.array([x_m, y_m, heading_to_world(ego.heading), float(ego.speed)])


def take_over(env) -> None:
    """From now on the ego follows external commands (the expert stops driving it)."""
    u = env.unwrapped
    u.config["ego"] = "external"
    u.vehicle.mode = "external"


def hand_back(env) -> None:
    """From now on the expert drives the ego again, from wherever external control left it:
    it keeps to the lane it is closest to now (a lane change it had begun is forgotten) and
    goes on along its route from there, or, off its route, along a new one to the same end."""
    u = env.unwrapped
    u.config["ego"] = "expert"
    ego = u.vehicle
    ego.mode = "expert"
    ego.target_lane_index = ego.lane_index
    route = list(getattr(ego, "route", None) or [])
    here = [k for k, step in enumerate(route) if tuple(step[:2]) == tuple(ego.lane_index[:2])]
    if here:
        ego.route = route[here[0]:]
    elif route:
        ego.plan_route_to(route[-1][1])


def action_from(steering_left_rad: float, acceleration_mps2: float) -> dict[str, float]:
    """The env's action for a right-handed steering angle (positive steers left)."""
    return {"steering": -float(steering_left_rad), "acceleration": float(acceleration_mps2)}
