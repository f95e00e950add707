"""How far ahead of the ego the features that plan its path can see, per model preset.

AgentRNN plans from FeatureNet's features at the cells it reads (the ego's first); a road user
outside those cells' receptive field cannot change the plan. For a preset this prints, for the
feature at the ego's cell, the farthest raster row ahead whose pixels change it (a nonzero input
gradient) and the distance ahead within which 95 % of its gradient mass lies, at random weights
and, with ``--checkpoint``, at trained ones.

    PYTHONPATH=. python experiments/diagnostics/receptive_field.py cpu cpu_far cpu:cpu_far \
        --checkpoint models/chauffeurnet.pt

A preset is a model and raster preset name, or MODEL:RASTER for a model on another raster.
"""

from __future__ import annotations

import argparse

import torch

from chauffeurnet.model import ChauffeurNet, model_preset
from chauffeurnet.model.chauffeurnet import config_channels
from chauffeurnet.training.loop import load_inference_model
from rasterizer.frame import RasterConfig


def ego_cell_reach_m(model: ChauffeurNet, raster: RasterConfig) -> tuple[float, float]:
    """(farthest, 95 %-mass) distance ahead of the ego, in metres, of the input pixels that
    change the feature at the ego's cell."""
    net = model.feature_net.float().eval()
    height_px, width_px = raster.height_px, raster.width_px
    generator = torch.Generator().manual_seed(0)
    x = torch.randn(1, model.in_channels, height_px, width_px, generator=generator,
                    requires_grad=True)
    column_px, row_px = raster.ego_pixel
    net(x)[0, :, row_px // model.stride, column_px // model.stride].sum().backward()
    by_row = x.grad.abs().sum(dim=(0, 1, 3))  # [H]
    reached = torch.nonzero(by_row > 1e-9 * by_row.sum()).flatten()
    farthest_m = (row_px - int(reached.min())) * raster.pixel_size_m
    share_from_top = by_row.cumsum(0) / by_row.sum()
    first_row_of_95 = int((share_from_top < 0.05).sum())
    return farthest_m, (row_px - first_row_of_95) * raster.pixel_size_m


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("presets", nargs="+", help="preset names, or MODEL:RASTER")
    parser.add_argument("--checkpoint", help="also measure this trained model (its own raster)")
    args = parser.parse_args()
    print("| model | ahead in the raster (m) | reached (m) | 95 % of the gradient within (m) |")
    print("|---|---|---|---|")
    rows: list[tuple[str, ChauffeurNet, RasterConfig]] = []
    for name in args.presets:
        model_name, _, raster_name = name.partition(":")
        raster = RasterConfig.preset(raster_name or model_name)
        keywords = {**model_preset(model_name), "image_size_px": raster.image_size_px[::-1]}
        torch.manual_seed(0)
        model = ChauffeurNet(**keywords, **config_channels(raster),
                             with_perception=False, with_road_mask=False)
        rows.append((f"{name} (random weights)", model, raster))
    if args.checkpoint:
        model, state = load_inference_model(args.checkpoint)
        rows.append((args.checkpoint, model, RasterConfig(**state["raster"])))
    for label, model, raster in rows:
        ahead_m = raster.ego_pixel[1] * raster.pixel_size_m
        farthest_m, mass_m = ego_cell_reach_m(model, raster)
        print(f"| {label} | {ahead_m:.0f} | {farthest_m:.0f} | {mass_m:.0f} |")


if __name__ == "__main__":
    main()
