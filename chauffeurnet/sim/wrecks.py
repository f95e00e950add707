"""Clearing wrecks of traffic: two traffic cars that collide stay where they stopped, and their
wreck would block the ego until the time limit (highway-env's lane keeping makes such crashes
among traffic on the two-lane roundabout ring and among intersection-v1's crossing traffic).
The ego and anything it hit are never removed."""

from __future__ import annotations

WRECK_CLEARED_S = 1.0


def clear_wrecks(road, ego, time_s: float, crashed_since_s: dict[int, float]) -> None:
    """Remove traffic that crashed at least ``WRECK_CLEARED_S`` ago, unless the ego crashed
    (then the scene is kept as it is). ``crashed_since_s`` (id -> time of the crash) is the
    caller's, kept across calls for one episode."""
    if ego.crashed:
        return
    kept = []
    for vehicle in road.vehicles:
        if vehicle is not ego and vehicle.crashed:
            since_s = crashed_since_s.setdefault(id(vehicle), time_s)
            if time_s - since_s >= WRECK_CLEARED_S:
                continue
        kept.append(vehicle)
    road.vehicles = kept
