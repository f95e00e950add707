"""A scripted CarRacing driver that plays the 7 key combinations from the track geometry.

Gymnasium's CarRacing has no human at the keyboard here, so the demonstrator is pure pursuit on
the track centre line with a speed schedule from the curvature ahead. It presses keys exactly as
the clone will (one of the 7 classes, brake at PLAY_BRAKE_POWER), so a perfect clone reproduces
it, and no recorded action is lost when the labels are read.

World frame: Box2D's, x right, y up, angles counter-clockwise; lengths are Box2D units, called
metres here. A track tile i is (alpha, beta, x, y): beta is the direction of the centre line
rotated by -90 degrees, so the driving direction is (-sin beta, cos beta), the same convention
as the car hull's angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from chauffeurnet.baselines.actions import (
    ACCELERATE,
    BRAKE,
    COAST,
    LEFT,
    LEFT_BRAKE,
    RIGHT,
    RIGHT_BRAKE,
)


@dataclass(frozen=True)
class ExpertParams:
    """Tuning of the scripted driver, by hand on training seeds 0..2 (see experiments/results)."""

    lookahead_m: float = 10.0  # pure-pursuit target distance at standstill
    lookahead_per_mps_s: float = 0.25  # extra target distance per m/s of speed
    # A steering key is held while the heading error to the pursuit target, predicted
    # `yaw_lead_s` ahead from the yaw rate, exceeds the dead band. The prediction damps the
    # slalom that a bang-bang wheel (0.13 s from centre to full lock) otherwise makes.
    steer_deadband_rad: float = 0.06
    yaw_lead_s: float = 0.1
    lateral_accel_mps2: float = 200.0  # speed in a bend: v = sqrt(a / curvature)
    brake_decel_mps2: float = 80.0  # braking assumed when planning the approach to a bend
    max_speed_mps: float = 120.0
    min_speed_mps: float = 20.0
    brake_margin_mps: float = 5.0  # over-speed tolerated before braking (coast in between)
    curvature_window: int = 3  # tiles averaged for the curvature, smoothing beta's jitter
    horizon_m: float = 90.0  # how far ahead bends are considered


def _wrap(angle_rad: np.ndarray | float) -> np.ndarray | float:
    return (np.asarray(angle_rad) + np.pi) % (2 * np.pi) - np.pi


def signed_curvature_inv_m(xy_m: np.ndarray, window: int) -> np.ndarray:
    """Curvature [N] 1/m of a closed centre line [N, 2], averaged over ``window`` tiles;
    + is a left (counter-clockwise) bend."""
    seg = np.roll(xy_m, -1, axis=0) - xy_m  # [N, 2]
    step_m = float(np.linalg.norm(seg, axis=1).mean())
    heading = np.arctan2(seg[:, 1], seg[:, 0])  # [N] driving direction of each segment
    turn = _wrap(np.roll(heading, -1) - heading)  # [N] rad per segment
    padded = np.concatenate([turn[-window:], turn, turn[:window]])  # the loop is closed
    smooth = np.convolve(padded, np.ones(window) / window, mode="same")[window:-window]
    return smooth / step_m


class TrackExpert:
    """Chooses a class label for each step of one CarRacing episode (call reset per track)."""

    def __init__(self, params: ExpertParams | None = None) -> None:
        self.params = params or ExpertParams()
        self._xy_m = np.zeros((0, 2))
        self._curvature_inv_m = np.zeros(0)
        self._step_m = 1.0
        self._index = 0
        self._track: object = None  # the list last read, to tell a new episode's

    def reset(self, track: list[tuple[float, float, float, float]]) -> None:
        """Reads the centre line of a freshly reset env's `unwrapped.track`."""
        t = np.asarray(track, dtype=np.float64)  # [N, 4] alpha, beta, x, y
        if t.ndim != 2 or t.shape[1] != 4 or len(t) < 10:
            raise ValueError(f"track must be [N >= 10, 4] (alpha, beta, x, y), got {t.shape}")
        self._xy_m = t[:, 2:4]
        seg = np.roll(self._xy_m, -1, axis=0) - self._xy_m  # [N, 2]
        self._step_m = float(np.linalg.norm(seg, axis=1).mean())
        self._curvature_inv_m = np.abs(  # [N] 1/m, either way
            signed_curvature_inv_m(self._xy_m, self.params.curvature_window))
        self._index = 0
        self._track = track

    def reset_if_new(self, track: list[tuple[float, float, float, float]]) -> None:
        """`reset` unless `track` is the list read last: a driver is handed the env's track at
        every step, and a new episode's is a new list."""
        if track is not self._track:
            self.reset(track)

    def nearest_tile(self, pos_m: np.ndarray) -> int:
        """The centre-line tile nearest `pos_m` [2], searched near the last one first."""
        n = len(self._xy_m)
        window = (self._index + np.arange(-10, 30)) % n  # progress is forward, rarely back
        d = np.linalg.norm(self._xy_m[window] - pos_m, axis=1)
        if d.min() > 15.0:  # lost (spun off): search the whole loop
            window = np.arange(n)
            d = np.linalg.norm(self._xy_m - pos_m, axis=1)
        return int(window[int(np.argmin(d))])

    def target_speed_mps(self, index: int) -> float:
        """Highest speed at tile `index` from which every bend within the horizon is makeable."""
        p = self.params
        n_ahead = int(p.horizon_m / self._step_m)
        ahead = (index + np.arange(n_ahead)) % len(self._xy_m)
        dist_m = np.arange(n_ahead) * self._step_m
        k = np.maximum(self._curvature_inv_m[ahead], 1e-6)
        v_bend = np.minimum(np.sqrt(p.lateral_accel_mps2 / k), p.max_speed_mps)
        v_now = np.sqrt(v_bend**2 + 2.0 * p.brake_decel_mps2 * dist_m)
        return float(max(v_now.min(), p.min_speed_mps))

    @property
    def tile_index(self) -> int:
        """The centre-line tile nearest the car at the last `act`."""
        return self._index

    def act(self, pos_m: np.ndarray, angle_rad: float, vel_mps: np.ndarray,
            yaw_rate_radps: float, assumed_speed_mps: float | None = None) -> int:
        """Class label for the car's hull position [2], angle, velocity [2] and yaw rate.

        `assumed_speed_mps` replaces the measured speed in the look-ahead and the pedals (the
        speed-blind check in carracing_speed_blind.py); None uses the velocity's norm.
        """
        p = self.params
        self._index = self.nearest_tile(np.asarray(pos_m, dtype=np.float64))
        speed = float(np.hypot(*vel_mps)) if assumed_speed_mps is None else assumed_speed_mps
        lookahead = p.lookahead_m + p.lookahead_per_mps_s * speed
        target = self._xy_m[(self._index + max(1, round(lookahead / self._step_m)))
                            % len(self._xy_m)]
        to_target = target - pos_m
        forward_heading = angle_rad + math.pi / 2  # hull's local +y is its forward
        error = float(_wrap(math.atan2(to_target[1], to_target[0]) - forward_heading))
        predicted = error - yaw_rate_radps * p.yaw_lead_s  # rad, + is left
        steer = 0 if abs(predicted) < p.steer_deadband_rad else (1 if predicted > 0 else -1)
        v_target = self.target_speed_mps(self._index)
        braking = speed > v_target + p.brake_margin_mps
        if steer > 0:  # counter-clockwise error: the target is on the left
            return LEFT_BRAKE if braking else LEFT
        if steer < 0:
            return RIGHT_BRAKE if braking else RIGHT
        if braking:
            return BRAKE
        return ACCELERATE if speed < v_target else COAST

    def act_env(self, env, assumed_speed_mps: float | None = None) -> int:
        """Class label from a CarRacing env's hull state (`env` may be wrapped)."""
        hull = env.unwrapped.car.hull
        return self.act(np.array(hull.position), float(hull.angle), np.array(hull.linearVelocity),
                        float(hull.angularVelocity), assumed_speed_mps)
