"""How a checkpoint's waypoints err, open loop: signed errors, and the sub-cell offset's shrinkage.

    python experiments/diagnostics/waypoint_bias.py CHECKPOINT [--split val] [--samples 600]
        [--scenarios recovery curvy-road] [--min-speed-mps 5] [--small-perturbations]
        [--out bias.txt]

Runs the model on clean (unperturbed, unrotated) samples of its own training data, split by
episode exactly as training split it, and prints two things that the mean L2 error hides:
- the mean *signed* error of each waypoint (prediction minus the expert's), along (x, forward)
  and across (y, left) the agent frame, and of its heading (degrees, positive: turned left),
  for samples whose expert path ends over 1 m left, within 1 m, or over 1 m right: a plan that
  sits to one side of the expert's, cuts its curves, or turns too far;
- the decoded sub-cell offset against its target (in cell units, for the steps whose arg-max is
  the waypoint's own cell): a least-squares line (slope 1, intercept 0 is unbiased; a slope
  below 1 pulls every waypoint towards the centre of its heatmap cell) and the mean error per
  fifth of the cell. The ego's own position lies at a fixed place in its cell (an eighth of a
  cell from its left and top edges at both presets), so such a pull becomes a constant error
  of the waypoints of plans that drive straight on.

``--small-perturbations`` measures instead on samples each set off its path by a small
perturbation (a lateral offset alone of up to 1 m, a heading of up to 5 degrees;
``chauffeurnet.data.perturb``), the states a planner drifts into in closed loop, and adds per
waypoint the least-squares slope of the predicted lateral position on the expert's: 1 corrects
the offset as the expert's path does, below 1 holds part of it.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from chauffeurnet.atomic import write_text_atomic
from chauffeurnet.data.collection import training_episodes
from chauffeurnet.data.dataset import EpisodeDataset, split_episodes
from chauffeurnet.losses import wrap_angle_rad
from chauffeurnet.model.heatmap import cell_coordinates
from chauffeurnet.planning.chauffeurnet_planner import pixel_to_agent_m
from chauffeurnet.training.loop import load_inference_model, sample_config
from rasterizer.frame import RasterConfig

BENDS = ("left", "straight", "right")
BEND_M = 1.0  # the expert's last waypoint this far to a side makes a sample a bend
OFFSET_BINS = 5


def bend_of(targets_m: np.ndarray) -> np.ndarray:
    """Which way each expert path [S, N, 2] (agent frame) bends, by its last waypoint: [S] str."""
    end_y = targets_m[:, -1, 1]
    return np.where(end_y > BEND_M, "left", np.where(end_y < -BEND_M, "right", "straight"))


def mean_by_bend(errors: np.ndarray, targets_m: np.ndarray) -> dict[str, np.ndarray]:
    """Mean of per-sample errors [S, ...] over the samples whose expert path [S, N, 2] bends
    each way; bends with no sample are left out."""
    bends = bend_of(targets_m)
    return {bend: errors[bends == bend].mean(0) for bend in BENDS if (bends == bend).any()}


def line_fit(predicted: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """Least-squares ``predicted = slope * target + intercept`` over values [M]."""
    design = np.stack([target, np.ones_like(target)], 1)
    slope, intercept = np.linalg.lstsq(design, predicted, rcond=None)[0]
    return float(slope), float(intercept)


def offset_calibration(
    predicted: np.ndarray, target: np.ndarray
) -> tuple[float, float, np.ndarray]:
    """``line_fit`` over offsets [M] (cell units, targets in [0, 1)), and the mean
    ``predicted - target`` per fifth of the cell [5] (NaN where a fifth holds no target)."""
    slope, intercept = line_fit(predicted, target)
    fifth = np.clip((target * OFFSET_BINS).astype(int), 0, OFFSET_BINS - 1)
    errors = np.array([(predicted - target)[fifth == b].mean() if (fifth == b).any() else np.nan
                       for b in range(OFFSET_BINS)])
    return slope, intercept, errors


@torch.inference_mode()
def measure(checkpoint: str, split: str, scenarios: list[str], samples: int,
            min_speed_mps: float, small_perturbations: bool = False,
            batch_size: int = 32) -> str:
    model, state = load_inference_model(checkpoint)
    config = state["config"]
    raster = RasterConfig(**state["raster"])  # what the model was trained and plans with
    train_files, val_files = split_episodes(training_episodes(config["data"]),
                                            config["data"]["val_fraction"], config["seed"])
    files = [f for f in (val_files if split == "val" else train_files)
             if Path(f).name.rsplit("_", 1)[0] in scenarios]
    if not files:
        raise ValueError(f"no {split} episodes of scenarios {scenarios} in "
                         f"data.dir={config['data']['dir']!r} (the checkpoint's)")
    sampling = sample_config(config["data"], perturb_prob=float(small_perturbations),
                             past_dropout_prob=0.0, rotation_max_deg=0.0)
    if small_perturbations:
        sampling = replace(sampling, perturbation=replace(sampling.perturbation, small_share=1.0))
    dataset = EpisodeDataset(files, raster, sampling, int(config["seed"]) + 1)
    chosen = np.random.default_rng(0).permutation(len(dataset))[:samples]
    stride = raster.target_stride
    grid_hw = (raster.target_size_px[1], raster.target_size_px[0])
    predicted, targets, offsets, offset_targets, heading_errors = [], [], [], [], []
    for start in range(0, len(chosen), batch_size):
        batch = [dataset[int(i)] for i in chosen[start:start + batch_size]]
        batch = [b for b in batch if float(b["speed_now_mps"]) >= min_speed_mps
                 and bool(b["valid"].all()) and bool(b["perturbed"]) == small_perturbations]
        if not batch:
            continue
        out = model(torch.stack([b["inputs"] for b in batch]))
        target_px = torch.stack([b["waypoints_px"] for b in batch]).float()  # [B, N, 2]
        predicted.append(pixel_to_agent_m(raster, out.waypoints_px.float().numpy()))
        targets.append(pixel_to_agent_m(raster, target_px.numpy()))
        target_rad = torch.stack([b["headings_rad"] for b in batch]).float()  # [B, N]
        heading_errors.append(np.degrees(wrap_angle_rad(out.heading_rad.float() - target_rad)
                                         .numpy()))
        readout = cell_coordinates(out.readout_cells, grid_hw)  # [B, N, 2] (col, row)
        own = (readout == torch.floor(target_px / stride)).all(-1)  # [B, N]
        offsets.append(out.subpixel.float()[own].numpy())
        offset_targets.append((target_px / stride - readout)[own].numpy())
    if not predicted:
        raise ValueError(f"no sample of {files[0].parent} at {min_speed_mps} m/s or more")
    predicted_m, targets_m = np.concatenate(predicted), np.concatenate(targets)
    heading_error_deg = np.concatenate(heading_errors)
    kind = "small-perturbed" if small_perturbations else "clean"
    lines = [f"# {checkpoint}: {len(predicted_m)} {kind} {split} samples of "
             f"{', '.join(scenarios)} at >= {min_speed_mps} m/s ({raster.pixel_size_m} m/px, "
             f"cells of {raster.pixel_size_m * stride} m)",
             "mean signed error per waypoint, prediction - expert (x forward and y left, m; "
             "heading h, deg, positive left):"]
    bends = bend_of(targets_m)
    headings = mean_by_bend(heading_error_deg, targets_m)
    for bend, error in mean_by_bend(predicted_m - targets_m, targets_m).items():
        lines.append(f"  {bend:8s} n={int((bends == bend).sum()):4d} "
                     f"x: {' '.join(f'{v:+.2f}' for v in error[:, 0])}")
        lines.append(f"  {'':8s} {'':6s} y: {' '.join(f'{v:+.2f}' for v in error[:, 1])}")
        lines.append(f"  {'':8s} {'':6s} h: {' '.join(f'{v:+.2f}' for v in headings[bend])}")
    if small_perturbations:
        slopes = [line_fit(predicted_m[:, k, 1], targets_m[:, k, 1])[0]
                  for k in range(targets_m.shape[1])]
        lines.append("lateral correction, slope of predicted y on the expert's per waypoint "
                     "(1: as the expert): " + " ".join(f"{v:.2f}" for v in slopes))
        lines.append("the expert's mean |y| per waypoint (m): "
                     + " ".join(f"{v:.2f}" for v in np.abs(targets_m[:, :, 1]).mean(0)))
    lines.append("sub-cell offset, own-cell read-outs (cell units; slope 1 / intercept 0 is "
                 "unbiased), mean error per fifth of the cell:")
    offset, offset_target = np.concatenate(offsets), np.concatenate(offset_targets)
    for axis, name in ((0, "column (across)"), (1, "row (along)")):
        slope, intercept, per_fifth = offset_calibration(offset[:, axis], offset_target[:, axis])
        lines.append(f"  {name:15s} n={len(offset)} slope {slope:.3f} intercept "
                     f"{intercept:+.3f} | {' '.join(f'{v:+.3f}' for v in per_fifth)}")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("--split", choices=("val", "train"), default="val")
    parser.add_argument("--samples", type=int, default=600, help="drawn before the speed filter")
    parser.add_argument("--scenarios", nargs="+", default=["recovery", "curvy-road"])
    parser.add_argument("--min-speed-mps", type=float, default=5.0)
    parser.add_argument("--small-perturbations", action="store_true",
                        help="samples set off their path by a small perturbation (see above)")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    torch.set_num_threads(1)
    text = measure(args.checkpoint, args.split, args.scenarios, args.samples, args.min_speed_mps,
                   args.small_perturbations)
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)


if __name__ == "__main__":
    main()
