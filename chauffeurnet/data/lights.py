"""Which stop lines a light controls, and whether one holds the ego: shared by the outcome
rules (standing at a red light is waiting, not being stuck) and the training samples (a frame
whose light turns green within the label horizon)."""

from __future__ import annotations

import numpy as np

from rasterizer.scene import LightState, MapData

CORRIDOR_HALF_WIDTH_M = 2.5  # half the width of the ego's way ahead
LIGHT_AHEAD_M = 25.0  # a red stop line this far ahead holds the ego


def signalled_stops(the_map: MapData) -> list[tuple[np.ndarray, int]]:
    """(centre [2] world, light index) of each stop line on a map lane that a light controls;
    the map does not move, so this is computed once per episode, not per frame."""
    lane_ids = {lane.lane_id for lane in the_map.lanes}
    stops = []
    for stop in the_map.stop_lines:
        if stop.lane_id not in lane_ids:
            continue
        light = next((k for k, light in enumerate(the_map.lights)
                      if stop.lane_id in light.controlled_lane_ids), None)
        if light is not None:
            stops.append((stop.points_m.mean(0), light))
    return stops


HOLDING = (LightState.RED, LightState.YELLOW)


def lights_ahead(
    pose: np.ndarray,  # [3] world x_m, y_m, heading_rad of the ego
    stops: list[tuple[np.ndarray, int]],  # signalled_stops of the map
) -> list[int]:
    """The lights of the stop lines up to ``LIGHT_AHEAD_M`` ahead of the ego, inside its
    corridor, whatever they show."""
    x, y, heading = pose[:3]
    c, s = np.cos(heading), np.sin(heading)
    ahead_lights = []
    for centre, light in stops:
        rel = centre - [x, y]
        ahead = c * rel[0] + s * rel[1]
        side = -s * rel[0] + c * rel[1]
        if 0 < ahead < LIGHT_AHEAD_M and abs(side) < CORRIDOR_HALF_WIDTH_M:
            ahead_lights.append(light)
    return ahead_lights


def held_by_light(
    pose: np.ndarray,  # [3] world x_m, y_m, heading_rad of the ego
    light_states: np.ndarray,  # [L] LightState of each map light
    stops: list[tuple[np.ndarray, int]],  # signalled_stops of the map
) -> bool:
    """Whether a stop line whose light is red or yellow lies up to ``LIGHT_AHEAD_M`` ahead of
    the ego, inside its corridor (standing there is waiting, not being stuck)."""
    return bool(np.isin(light_states[lights_ahead(pose, stops)], HOLDING).any())


def released_by_light_mask(
    ego: np.ndarray,  # [F, 6] world ego track of an episode
    light_states: np.ndarray,  # [F, L] LightState per frame and map light
    stops: list[tuple[np.ndarray, int]],  # signalled_stops of the episode's map
    future_steps: int,
) -> np.ndarray:
    """[F - future_steps] bool: frame i is held by a light (``held_by_light``) that stops
    holding the ego's pose of frame i within the next ``future_steps`` frames, i.e. turns
    green while the label still runs. The input of frame i shows a red or yellow light only,
    so the part of its label after the change cannot be foreseen from it."""
    count = len(ego) - future_steps
    released = np.zeros(max(count, 0), bool)
    if not stops:
        return released
    for i in range(count):
        ahead = lights_ahead(ego[i, :3], stops)
        # [future_steps + 1] whether those lights hold pose i at frames i .. i + future_steps
        holding = np.isin(light_states[i: i + future_steps + 1][:, ahead], HOLDING).any(axis=1)
        released[i] = holding[0] and not holding[1:].all()
    return released
