"""Who caused a collision: the road user that closed the gap.

At the tick of the crash, each of the two vehicles' velocity is projected on the line between
their centres; the one moving faster towards the other caused it. A follower that runs into its
leader, a car that changes lanes into another's side, and a car that drives into crossing
traffic are to blame; one that is hit from behind or from the side while keeping its lane is
not. A stationary obstacle (a parked car, a wreck) never causes a collision.
"""

from __future__ import annotations

import numpy as np


def ego_caused_collision(env) -> bool:
    """Whether the ego caused the collision it is in (call at the tick its crashed flag rises).

    The other party is the nearest crashed road user or object; with none (the ego left the
    road into something highway-env does not list), the ego is to blame."""
    u = env.unwrapped
    ego = u.vehicle
    others = [v for v in (*u.road.vehicles, *u.road.objects) if v is not ego and v.crashed]
    if not others:
        return True
    other = min(others, key=lambda v: float(np.linalg.norm(v.position - ego.position)))
    towards = other.position - ego.position  # highway-env's frame; only dot products are used
    distance_m = float(np.linalg.norm(towards))
    if distance_m < 1e-6:
        return True
    towards /= distance_m
    ego_closing_mps = float(np.dot(ego.velocity, towards))
    other_velocity = getattr(other, "velocity", np.zeros(2))
    other_closing_mps = float(np.dot(other_velocity, -towards))
    return ego_closing_mps >= other_closing_mps
