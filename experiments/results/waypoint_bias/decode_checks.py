"""The closed-loop checks of this folder's README: plans moved sideways, offsets recalibrated,
plans averaged over rotated rasters, or smoothed.

    python experiments/results/waypoint_bias/decode_checks.py CHECKPOINT SCENARIO FIRST_SEED
        END_SEED [--lookahead-s 0.6] [--shift-left-m 0.15]
        [--calibrate COL_SLOPE COL_INTERCEPT ROW_SLOPE ROW_INTERCEPT] [--rotations-deg -6 0 6]
        [--smooth-degree 3 [--smooth-headings]]

Prints one outcome per seed and their counts. ``--shift-left-m`` moves every waypoint of every
plan that far to the left; ``--calibrate`` inverts a measured offset line
(``offset = slope * target + intercept``, from experiments/waypoint_bias.py) before the
waypoints are decoded; ``--rotations-deg`` plans from the raster turned by each angle (as the
training augmentation turns it), turns each plan back and averages them; ``--smooth-degree``
replaces x(t) and y(t) (and with ``--smooth-headings`` the headings) by their least-squares
polynomial of that degree through the planning pose. None is a planner option: none was
measured to drive better.
"""

from __future__ import annotations

import argparse
from collections import Counter

import numpy as np
import torch

from chauffeurnet.evaluation.outcomes import outcome
from chauffeurnet.evaluation.rollout import RolloutConfig, run_rollout
from chauffeurnet.model.heatmap import decode_waypoints
from chauffeurnet.planning.chauffeurnet_planner import ChauffeurNetPlanner, pixel_to_agent_m
from chauffeurnet.planning.controller import ControllerConfig
from chauffeurnet.planning.plan import Plan


class AdjustedPlanner(ChauffeurNetPlanner):
    def __init__(self, checkpoint: str, shift_left_m: float,
                 calibration: tuple[float, float, float, float],
                 rotations_rad: np.ndarray, smooth_degree: int, smooth_headings: bool) -> None:
        super().__init__(checkpoint)
        self.smooth_degree = smooth_degree
        self.smooth_headings = smooth_headings
        self.shift_left_m = shift_left_m
        self.calibration = calibration
        self.rotations_rad = rotations_rad

    @torch.inference_mode()
    def plan(self, scene) -> Plan:
        rasters = np.stack([self.rasterizer.render(scene, rotation_rad=float(a))
                            for a in self.rotations_rad])  # [R, C, H, W]
        out = self.model(torch.from_numpy(rasters))
        col_slope, col_intercept, row_slope, row_intercept = self.calibration
        offset = out.subpixel.float().clone()  # [R, N, 2] cell units
        offset[..., 0] = (offset[..., 0] - col_intercept) / col_slope
        offset[..., 1] = (offset[..., 1] - row_intercept) / row_slope
        grid_hw = (self.raster.target_size_px[1], self.raster.target_size_px[0])
        waypoints_px = decode_waypoints(out.readout_cells, offset, self.raster.target_stride,
                                        grid_hw).numpy()  # [R, N, 2]
        # A raster turned by +a is the view from a frame turned by -a: turn its plan back.
        c, s = np.cos(self.rotations_rad), np.sin(self.rotations_rad)
        turn_back = np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], -2)  # R(-a) [R, 2, 2]
        turned = pixel_to_agent_m(self.raster, waypoints_px)  # [R, N, 2]
        waypoints_m = np.einsum("rij,rnj->rni", turn_back, turned).mean(0)
        waypoints_m += np.array([0.0, self.shift_left_m])  # agent frame: y is to the left
        headings = out.heading_rad.float().numpy() - self.rotations_rad[:, None]
        headings = headings.mean(0).astype(np.float64)
        if self.smooth_degree:
            waypoints_m = np.stack([self.smoothed(waypoints_m[:, 0]),
                                    self.smoothed(waypoints_m[:, 1])], axis=1)
            if self.smooth_headings:
                headings = self.smoothed(headings)
        speeds = out.speed_mps.float().numpy().mean(0)
        return Plan(waypoints_m, headings,
                    np.maximum(speeds.astype(np.float64), 0.0), self.raster.dt_s)

    def smoothed(self, values: np.ndarray) -> np.ndarray:
        """Least-squares polynomial sum_d a_d t^d, d = 1..degree, of values [N] at t = k dt:
        zero at the planning pose."""
        t = self.raster.dt_s * np.arange(1, len(values) + 1)
        powers = np.stack([t**d for d in range(1, self.smooth_degree + 1)], axis=1)
        return powers @ np.linalg.lstsq(powers, values, rcond=None)[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("scenario")
    parser.add_argument("first_seed", type=int)
    parser.add_argument("end_seed", type=int)
    parser.add_argument("--lookahead-s", type=float, default=0.6)
    parser.add_argument("--shift-left-m", type=float, default=0.0)
    parser.add_argument("--calibrate", type=float, nargs=4, default=(1.0, 0.0, 1.0, 0.0))
    parser.add_argument("--rotations-deg", type=float, nargs="+", default=[0.0])
    parser.add_argument("--smooth-degree", type=int, default=0)
    parser.add_argument("--smooth-headings", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    planner = AdjustedPlanner(args.checkpoint, args.shift_left_m, tuple(args.calibrate),
                              np.deg2rad(args.rotations_deg), args.smooth_degree,
                              args.smooth_headings)
    config = RolloutConfig(controller=ControllerConfig(lookahead_time_s=args.lookahead_s))
    outcomes = []
    for seed in range(args.first_seed, args.end_seed):
        outcomes.append(outcome(run_rollout(args.scenario, seed, planner, config).trace))
        print(seed, outcomes[-1], flush=True)
    print(dict(Counter(outcomes)))


if __name__ == "__main__":
    main()
