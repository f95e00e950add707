"""Warm-start a model that sees further from a trained one, for ``train init_from=``.

    python -m chauffeurnet.training.widen runs/m5_lights/last.pt runs/far_init.pt --preset cpu_far

The target preset renders more raster at the same pixel size and stride (``cpu`` -> ``cpu_far``:
200 x 200 -> 200 x 320 px, the ego 16 m from the bottom either way) and may add FeatureNet levels
on top of the source's. Every weight of the source is kept. The added levels are freshly
initialised (seeded) with a zero lateral, so the decoder adds nothing from them until training
moves it; AgentRNN's regression head reads its cell's coordinates from the grid centre, which
moves against the ego on a taller grid, and its bias is shifted by that move so a cell at a given
offset from the ego reads as before. What changes at the start is only what the source could
not see (the raster's new rows, and its top border no longer 64 m ahead).
"""

from __future__ import annotations

import argparse
import os
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from chauffeurnet.training.checkpoint import load_checkpoint, save_checkpoint
from chauffeurnet.training.loop import build_model
from rasterizer.frame import RasterConfig

_META_BIAS = "agent_rnn.meta_conv.bias"
_META_WEIGHT = "agent_rnn.meta_conv.weight"


def _ego_cell_from_centre(raster: RasterConfig) -> np.ndarray:
    """The ego's heatmap cell (col, row) from the grid centre, as AgentRNN's head reads it."""
    grid_w, grid_h = raster.target_size_px
    ego = np.array(raster.ego_pixel, dtype=np.float64) // raster.target_stride
    return ego - np.array([(grid_w - 1) / 2, (grid_h - 1) / 2])


def _check_view(source: RasterConfig, raster: RasterConfig, source_weights: dict[str, Any],
                what: str) -> None:
    """Raise unless ``raster`` is ``source`` with rows added above, as many as keep every
    stride-2 grid of the source's FeatureNet on the same pixels (a multiple of its coarsest
    stride): otherwise each level would pool other pixels than it learnt on."""
    levels = sum(1 for name in source_weights
                 if name.startswith("feature_net.laterals.") and name.endswith(".weight"))
    coarsest_px = source.target_stride * 2 ** (levels - 1)
    added_rows_px = raster.height_px - source.height_px
    below_px = (source.height_px - source.ego_pixel[1], raster.height_px - raster.ego_pixel[1])
    if (raster.width_px != source.width_px or raster.ego_pixel[0] != source.ego_pixel[0]
            or below_px[0] != below_px[1] or added_rows_px < 0 or added_rows_px % coarsest_px):
        raise ValueError(
            f"the {what} (ego at {raster.ego_pixel}) is not the "
            f"source's raster ({source.image_size_px} px, ego at {source.ego_pixel}) with rows "
            f"added above in multiples of {coarsest_px} px")


def widen_state(source: dict[str, Any], model_cfg: dict[str, Any], raster: RasterConfig,
                seed: int = 0) -> dict[str, Any]:
    """A checkpoint state of the model ``model_cfg`` builds, on ``raster``, holding ``source``'s
    weights as the module docstring says. Raises ValueError naming what does not carry over."""
    torch.manual_seed(seed)
    target = build_model(model_cfg, training_heads=True)
    raster = replace(raster, target_stride=target.stride)
    source_raster = RasterConfig(**source["raster"])
    what = f"model preset {model_cfg['preset']!r} on a {raster.image_size_px} px raster"
    for field in ("pixel_size_m", "target_stride", "dt_s", "future_steps", "t_scene_s",
                  "t_pose_s"):
        if getattr(raster, field) != getattr(source_raster, field):
            raise ValueError(f"{what} has {field}={getattr(raster, field)} but the source's "
                             f"raster has {getattr(source_raster, field)}: only the view's "
                             "extent can change")
    if (raster.height_px, raster.width_px) != tuple(target.image_size_px):
        raise ValueError(f"{what}: the model expects {target.image_size_px} px (H, W)")
    _check_view(source_raster, raster, source["model"], what)
    weights = target.state_dict()
    for name, value in source["model"].items():
        if name not in weights:
            raise ValueError(f"the source's weight {name} has no place in the {what}")
        if weights[name].shape != value.shape:
            raise ValueError(f"weight {name} is {tuple(value.shape)} in the source but "
                             f"{tuple(weights[name].shape)} in the {what}")
        weights[name] = value.clone()
    added = [name for name in weights if name not in source["model"]]
    for name in added:
        if name.startswith("feature_net.laterals."):
            weights[name] = torch.zeros_like(weights[name])
    if _META_BIAS in source["model"]:
        shift = _ego_cell_from_centre(raster) - _ego_cell_from_centre(source_raster)  # [2]
        coordinate_weight = weights[_META_WEIGHT][:, -2:].double()  # [meta, 2] (col, row)
        moved = weights[_META_BIAS].double() - coordinate_weight @ torch.from_numpy(shift)
        weights[_META_BIAS] = moved.to(weights[_META_BIAS].dtype)
    config = {**source["config"], "model": model_cfg}
    return {"model": weights, "config": config, "raster": raster.__dict__,
            "step": source["step"], "widened_from": {"added": added}}


def widen_to_preset(source: dict[str, Any], preset: str, seed: int = 0) -> dict[str, Any]:
    """``widen_state`` to the model and raster presets named ``preset`` (``cpu_far``), the
    source's other model options kept."""
    model_cfg = {**source["config"]["model"], "preset": preset}
    state = widen_state(source, model_cfg, RasterConfig.preset(preset), seed)
    state["config"]["raster"] = {**state["config"].get("raster", {}), "preset": preset}
    return state


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="a training checkpoint or a planning export")
    parser.add_argument("target", type=Path)
    parser.add_argument("--preset", required=True, help="the model and raster preset to widen to")
    parser.add_argument("--seed", type=int, default=0, help="seed of the added levels' weights")
    args = parser.parse_args()
    state = widen_to_preset(load_checkpoint(args.source), args.preset, args.seed)
    state["widened_from"]["source"] = os.fspath(args.source)
    out = save_checkpoint(args.target, state)
    print(f"{out}: preset {args.preset}, {len(state['widened_from']['added'])} weights added")


if __name__ == "__main__":
    main()
