"""The 7 classes of the baseline on highway-env: expert motion -> class, class -> command.

Labels come from what the expert's car *did* over the next 0.2 s frame (the heading change per
metre travelled and the speed change), not from the logged controls. The logged controls are
the last command of the frame only, and at low speed they are noisy: in `nudge` the expert
often holds full lock while standing still (44 % of frames above 0.3 rad, correlation 0.19 with
the curvature driven), which would label a standing car "left". The motion is what the picture
of the next frame shows, so it is also what a pixel clone can learn.

Curvature is turned into the equivalent steering angle of highway-env's kinematic bicycle
(slip beta = arctan(tan(delta) / 2), heading rate = v sin(beta) / (L / 2)), so thresholds and
commands share one unit. Steering here is right-handed: positive steers left (counter-clockwise
seen from above), the world frame's sign; `chauffeurnet.sim.control.action_from` flips it for
the env.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from chauffeurnet.baselines.actions import (
    ACCELERATE,
    BRAKE,
    LEFT,
    LEFT_BRAKE,
    NUM_CLASSES,
    PLAY_BRAKE_POWER,
    RIGHT,
    RIGHT_BRAKE,
    classes_from_keys,
)

# Below this distance per frame the heading change says nothing about steering (standing car).
MIN_TRAVEL_M = 0.05


@dataclass(frozen=True)
class LabelConfig:
    """Commands the classes play and the thresholds that read motion as a class.

    Each threshold is half its command, as CarRacing reads a key from half deflection, so a
    class played for one frame reads back as itself.
    """

    steer_rad: float = 0.05  # left/right command; 0.05 rad at 20 m/s turns 0.2 rad/s
    steer_threshold_rad: float = 0.025
    accelerate_mps2: float = 1.5
    accelerate_threshold_mps2: float = 0.75
    max_brake_mps2: float = 6.0  # the env's strongest command (EgoVehicle.MAX_COMMAND_ACC_MPS2)
    brake_power: float = PLAY_BRAKE_POWER  # a brake plays -brake_power * max_brake_mps2
    brake_threshold_mps2: float = 0.9

    def __post_init__(self) -> None:
        if not 0 < self.steer_threshold_rad <= self.steer_rad:
            raise ValueError(f"need 0 < steer_threshold_rad <= steer_rad, got {self}")
        if not 0 < self.accelerate_threshold_mps2 <= self.accelerate_mps2:
            raise ValueError(f"need 0 < accelerate_threshold <= accelerate_mps2, got {self}")
        if not 0 < self.brake_threshold_mps2 <= self.brake_power * self.max_brake_mps2:
            raise ValueError(f"need 0 < brake_threshold <= brake_power * max_brake, got {self}")


def steering_of_curvature(curvature_inv_m: np.ndarray, length_m: np.ndarray) -> np.ndarray:
    """Steering angle (rad, + left) of the bicycle that drives curvature (1/m, + left)."""
    sin_beta = np.clip(np.asarray(curvature_inv_m) * np.asarray(length_m) / 2, -1.0, 1.0)
    return np.arctan(2 * np.tan(np.arcsin(sin_beta)))


def curvature_of_steering(steering_rad: np.ndarray, length_m: np.ndarray) -> np.ndarray:
    """Curvature (1/m, + left) the bicycle drives at steering angle (rad, + left)."""
    return 2 * np.sin(np.arctan(np.tan(np.asarray(steering_rad)) / 2)) / np.asarray(length_m)


def classify(steering_rad: np.ndarray, acceleration_mps2: np.ndarray,
             config: LabelConfig) -> np.ndarray:
    """Class labels [...] int64 of (equivalent) steering (+ left) and acceleration [...].

    Braking wins over accelerating and steering over accelerating, as in CarRacing's reading:
    accelerating while steering is not a class.
    """
    steer = np.asarray(steering_rad)
    accel = np.asarray(acceleration_mps2)
    return classes_from_keys(steer >= config.steer_threshold_rad,
                             steer <= -config.steer_threshold_rad,
                             accel <= -config.brake_threshold_mps2,
                             accel >= config.accelerate_threshold_mps2)


def motion_labels(ego: np.ndarray, dt_s: float, config: LabelConfig) -> np.ndarray:
    """Labels [F - 1] of frames 0..F-2 from the ego's motion to the next frame.

    ego [F, 6] EGO_FIELDS (x_m, y_m, heading_rad, speed_mps, length_m, width_m), world frame.
    """
    ego = np.asarray(ego, dtype=np.float64)
    if ego.ndim != 2 or ego.shape[1] < 5 or len(ego) < 2:
        raise ValueError(f"ego must be [F >= 2, 6] EGO_FIELDS, got {ego.shape}")
    turn_rad = np.angle(np.exp(1j * np.diff(ego[:, 2])))  # [F-1] wrapped, + left
    travel_m = np.linalg.norm(np.diff(ego[:, :2], axis=0), axis=1)  # [F-1]
    moving = travel_m >= MIN_TRAVEL_M
    curvature = np.where(moving, turn_rad / np.maximum(travel_m, MIN_TRAVEL_M), 0.0)
    steering = steering_of_curvature(curvature, ego[:-1, 4])
    accel = np.diff(ego[:, 3]) / dt_s
    return classify(steering, accel, config)


def class_command(label: int, config: LabelConfig) -> tuple[float, float]:
    """(steering_left_rad, acceleration_mps2) that class `label` plays in highway-env."""
    if not 0 <= int(label) < NUM_CLASSES:
        raise ValueError(f"class label must be in [0, {NUM_CLASSES}), got {label}")
    steer = {LEFT: 1.0, LEFT_BRAKE: 1.0, RIGHT: -1.0, RIGHT_BRAKE: -1.0}.get(int(label), 0.0)
    if label in (BRAKE, LEFT_BRAKE, RIGHT_BRAKE):
        accel = -config.brake_power * config.max_brake_mps2
    elif label == ACCELERATE:
        accel = config.accelerate_mps2
    else:
        accel = 0.0
    return steer * config.steer_rad, accel
