"""Outcome rules: one label per closed-loop episode, from what was recorded after takeover.

Precedence (first that applies): ``error`` (the code raised) > ``collide`` > ``offroad`` >
``violation`` > ``stuck`` > the scenario's success label. Definitions:

- collide: the ego's crashed flag is set at any simulation tick after takeover.
- offroad: the ego's centre is on no lane at any tick after takeover (nudge and slow-car have
  no off-road label in the paper: there an excursion counts as ``collide`` only if it hits
  something, else the episode is judged on passing / following).
- violation (signalized intersection only): the ego's front crossed a stop line while its
  light was red.
- stuck: the ego stood still (under 0.5 m/s) for 5 s or more in a row while its way was free
  (no road user in its corridor up to 20 m ahead, no red or yellow stop line within 25 m
  ahead; the corridor runs along the lane the ego stands in, not along its nose), or it
  missed the scenario's own goal by the time limit: nudge, not past the parked car;
  signalized intersection and highway-env's own envs with a destination
  (chauffeurnet.stock_envs), not arrived by the time limit; recovery, not back on a lane
  centre.
- success: nudge ``pass`` (the ego's rear is past the parked car's front); recovery ``recover``
  (over the last 2 s, within 0.5 m of a lane centre and 0.1 rad of its heading); slow car
  ``slow`` (no collision and never stuck); signalized intersection and the rest ``pass``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from chauffeurnet.data.lights import CORRIDOR_HALF_WIDTH_M, held_by_light, signalled_stops
from chauffeurnet.evaluation.geometry import fit_to_lanes, project_on_polyline
from chauffeurnet.scenario_names import judged_as
from rasterizer.scene import MapData

STANDING_SPEED_MPS = 0.5
STUCK_STANDING_S = 5.0
FREE_AHEAD_M = 20.0
RECOVERED_LATERAL_M = 0.5
RECOVERED_HEADING_RAD = 0.1
RECOVERED_WINDOW_S = 2.0

SUCCESS = {"nudge": "pass", "recovery": "recover", "slow-car": "slow"}
LABELS = {
    "nudge": ("pass", "collide", "stuck"),
    "recovery": ("recover", "stuck", "offroad", "collide"),
    "slow-car": ("slow", "collide", "stuck"),
    "signalized-intersection": ("pass", "violation", "stuck", "collide", "offroad"),
}
GENERIC_LABELS = ("pass", "collide", "offroad", "stuck")


def labels_of(scenario: str) -> tuple[str, ...]:
    return (*LABELS.get(judged_as(scenario), GENERIC_LABELS), "error")


def success_of(scenario: str) -> str:
    """The outcome label that counts as success on a scenario."""
    return SUCCESS.get(judged_as(scenario), "pass")


@dataclass
class Trace:
    """The closed-loop part of an episode, 5 Hz frames from takeover on, plus tick flags."""

    scenario: str
    the_map: MapData
    route_m: np.ndarray  # [R, 2] world
    times_s: np.ndarray  # [F]
    ego: np.ndarray  # [F, 6] x, y, heading, speed, length, width (world)
    agents: np.ndarray  # [F, A, 6] like ego, NaN where absent
    agents_valid: np.ndarray  # [F, A]
    agent_kinds: list[str]  # [A]
    light_states: np.ndarray  # [F, L]
    crashed: bool  # at any tick after takeover
    offroad_ticks: int
    red_light_violations: int
    arrived: bool
    dt_s: float = 0.2  # between frames
    sim_dt_s: float = 0.1  # between ticks
    ego_caused_collision: bool = False  # the ego closed the gap (chauffeurnet.sim.blame)
    must_arrive: bool = False  # stuck unless it arrived (stock envs with a destination)
    route_has_end: bool = True  # False: no destination, route completion is not defined


def standing_with_free_way_s(trace: Trace) -> float:
    """The longest run of frames (in seconds) standing still with nothing in the way."""
    stops = signalled_stops(trace.the_map)
    standing = np.flatnonzero(trace.ego[:, 3] < STANDING_SPEED_MPS)
    free = np.zeros(len(trace.times_s), bool)
    if len(standing):
        corridor_heading = _lane_heading(trace.the_map, trace.ego[standing, :3])
        for i, heading in zip(standing, corridor_heading, strict=True):
            free[i] = _way_is_free(trace, i, heading, stops)
    longest = run = 0
    for is_free in free:
        run = run + 1 if is_free else 0
        longest = max(longest, run)
    return longest * trace.dt_s


def _lane_heading(the_map: MapData, poses: np.ndarray) -> np.ndarray:
    """[P] the heading of the lane each pose [P, 3] stands in (its own where no lane agrees):
    the way ahead runs along the lane, so a car that stopped a few degrees askew behind a
    queue or a red line still has them ahead of it."""
    heading_error = fit_to_lanes(the_map, poses).heading_error_rad
    return poses[:, 2] - np.nan_to_num(heading_error, nan=0.0)


def _way_is_free(
    trace: Trace, i: int, heading: float, stops: list[tuple[np.ndarray, int]]
) -> bool:
    x, y = trace.ego[i, :2]
    c, s = np.cos(heading), np.sin(heading)
    valid = trace.agents_valid[i]
    if valid.any():
        rel = trace.agents[i, valid, :2] - [x, y]
        ahead = c * rel[:, 0] + s * rel[:, 1]
        side = -s * rel[:, 0] + c * rel[:, 1]
        if np.any((ahead > 0) & (ahead < FREE_AHEAD_M) & (np.abs(side) < CORRIDOR_HALF_WIDTH_M)):
            return False
    return not held_by_light(np.array([x, y, heading]), trace.light_states[i], stops)


def passed_parked_car(trace: Trace) -> bool:
    """Nudge: the ego's rear is past the front of every parked car on its route."""
    parked = [a for a, kind in enumerate(trace.agent_kinds) if kind == "parked"]
    if not parked or len(trace.route_m) < 2:
        return False
    ego_along, _ = project_on_polyline(trace.route_m, trace.ego[-1:, :2])
    ego_rear = ego_along[0] - trace.ego[-1, 4] / 2
    for a in parked:
        frames = np.flatnonzero(trace.agents_valid[:, a])
        if not len(frames):
            continue
        state = trace.agents[frames[0], a]
        along, lateral = project_on_polyline(trace.route_m, state[None, :2])
        if abs(lateral[0]) < 6.0 and ego_rear < along[0] + state[4] / 2:
            return False
    return True


def recovered(trace: Trace) -> bool:
    """Recovery: on a lane centre (offset and heading) over the last 2 s."""
    window = max(1, round(RECOVERED_WINDOW_S / trace.dt_s))
    fit = fit_to_lanes(trace.the_map, trace.ego[-window:, :3])
    return bool(np.all(np.abs(fit.lateral_m) < RECOVERED_LATERAL_M)
                and np.all(np.abs(fit.heading_error_rad) < RECOVERED_HEADING_RAD))


def outcome(trace: Trace) -> str:
    """The label of one episode (see the module docstring for the rules; a harder variant is
    judged by its parent's)."""
    scenario = judged_as(trace.scenario)
    if trace.crashed:
        return "collide"
    if trace.offroad_ticks and scenario not in ("nudge", "slow-car"):
        return "offroad"
    if scenario == "signalized-intersection" and trace.red_light_violations:
        return "violation"
    stuck = standing_with_free_way_s(trace) >= STUCK_STANDING_S
    if scenario == "nudge":
        stuck = stuck or not passed_parked_car(trace)
    elif scenario == "signalized-intersection" or trace.must_arrive:
        stuck = stuck or not trace.arrived
    elif scenario == "recovery":
        stuck = stuck or not recovered(trace)
    if stuck:
        return "stuck"
    return success_of(scenario)
